#version 330 core
// otmorph car paint: positions, normals and flake texture coordinates to the fragment stage.
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;

uniform mat4 u_view_projection;
uniform float u_uv_scale;

out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;

void main() {
    v_position = position;
    v_normal = normal;
    v_uv = uv * u_uv_scale;
    gl_Position = u_view_projection * vec4(position, 1.0);
}
