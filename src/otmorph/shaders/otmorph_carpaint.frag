#version 330 core
// otmorph car paint (thesis eq. 3.7): chi(theta_h, theta_i) (a / pi + sum_k CT_k) + flakes,
// under a clear coat that refracts both directions and reflects the environment. The
// flakes are rebuilt from colour-cluster statistics exactly as the CPU reference
// otmorph.paints.reconstruct does with lookup="inverse_cdf" (thesis 2.4.2, 3.3.2).
in vec3 v_position;
in vec3 v_normal;
in vec2 v_uv;
out vec4 fragment;

const float PI = 3.14159265358979;
const int MAX_LOBES = 8;
const int MAX_ROWS = 64;

uniform vec3 u_camera;
uniform vec3 u_light_direction;   // towards the light
uniform vec3 u_light_color;
uniform vec3 u_sky;
uniform vec3 u_ground;

uniform float u_diffuse;
uniform int u_lobes;
uniform float u_specular[MAX_LOBES];
uniform float u_spread[MAX_LOBES];
uniform float u_f0[MAX_LOBES];
uniform float u_ior;

uniform sampler2D u_color_table;  // linear filtering, clamped
uniform sampler2D u_inverse_cdf;  // the rest: nearest texel reads
uniform sampler2D u_box_corners;
uniform sampler2D u_random;
uniform vec2 u_offsets[3];
uniform int u_slices;
uniform int u_levels;
uniform int u_level0_size;
uniform int u_num_theta_f;
uniform int u_num_theta_i;
uniform int u_max_theta_i;
uniform int u_slice_lut[MAX_ROWS + 1];

uniform mat3 u_xyz_to_rgb;        // otmorph.paints.color's matrices, so that both sides agree
uniform vec3 u_white;

uniform int u_mode;               // 0: shaded; 1: flakes only at u_fixed_angles, level u_fixed_level
uniform vec2 u_fixed_angles;      // (theta_F, theta_I), radians
uniform int u_fixed_level;

float random_at(vec2 uv) {
    ivec2 size = textureSize(u_random, 0);
    // nudged by 1/1000 texel as the CPU reference: lower mip levels sample on texel edges
    ivec2 texel = ivec2(floor(fract(uv) * vec2(size) + 1e-3)) % size;
    return texelFetch(u_random, texel, 0).r;
}

vec3 lab_to_linear_rgb(vec3 lab) {
    const float delta = 6.0 / 29.0;
    float fy = (lab.x + 16.0) / 116.0;
    vec3 f = vec3(fy + lab.y / 500.0, fy, fy - lab.z / 200.0);
    vec3 cubed = f * f * f;
    vec3 linear_part = 3.0 * delta * delta * (f - 4.0 / 29.0);
    vec3 xyz = mix(linear_part, cubed, greaterThan(abs(f), vec3(delta)));
    return u_xyz_to_rgb * (xyz * u_white);
}

vec3 slice_color(int slice_index, int level, vec2 uv) {
    int row = level * u_slices + slice_index;
    int steps = textureSize(u_inverse_cdf, 0).x;
    int step = min(int(floor(random_at(uv) * float(steps))), steps - 1);
    int cluster = int(texelFetch(u_inverse_cdf, ivec2(step, row), 0).r + 0.5);
    vec3 low = texelFetch(u_box_corners, ivec2(2 * cluster, row), 0).rgb;
    vec3 high = texelFetch(u_box_corners, ivec2(2 * cluster + 1, row), 0).rgb;
    vec3 inside = vec3(random_at(uv + u_offsets[0]), random_at(uv + u_offsets[1]),
                       random_at(uv + u_offsets[2]));
    return lab_to_linear_rgb(low + (high - low) * inside);
}

// The bilinear blend of the four slices around (theta_F, theta_I); angles past the stored
// steps clamp to the last slice of their row.
vec3 flakes(float theta_f, float theta_i, int level, vec2 uv) {
    float step_f = 0.5 * PI / float(u_num_theta_f);
    float step_i = 0.5 * PI / float(u_num_theta_i);
    float position_i = clamp(theta_i / step_i, 0.0, float(u_max_theta_i - 1));
    int row_low = int(floor(position_i));
    int row_high = min(row_low + 1, u_max_theta_i - 1);
    float weight_i = position_i - float(row_low);
    vec3 blended = vec3(0.0);
    for (int r = 0; r < 2; ++r) {
        int row = r == 0 ? row_low : row_high;
        float row_weight = r == 0 ? 1.0 - weight_i : weight_i;
        if (row_weight == 0.0) continue;
        int first = u_slice_lut[row];
        int count = u_slice_lut[row + 1] - first;
        float position_f = clamp(theta_f / step_f, 0.0, float(count - 1));
        int column_low = int(floor(position_f));
        int column_high = min(column_low + 1, count - 1);
        float weight_f = position_f - float(column_low);
        if (1.0 - weight_f > 0.0)
            blended += row_weight * (1.0 - weight_f) * slice_color(first + column_low, level, uv);
        if (weight_f > 0.0)
            blended += row_weight * weight_f * slice_color(first + column_high, level, uv);
    }
    return blended;
}

float schlick(float cosine, float f0) {
    return f0 + (1.0 - f0) * pow(1.0 - clamp(cosine, 0.0, 1.0), 5.0);
}

// One Cook-Torrance lobe (thesis eq. 3.1-3.5) for unit directions inside the coat.
float cook_torrance(vec3 n, vec3 i, vec3 o, float specular, float spread, float f0) {
    vec3 h = normalize(i + o);
    float hz = max(dot(h, n), 1e-4), iz = max(dot(i, n), 1e-4), oz = max(dot(o, n), 1e-4);
    float ho = max(dot(h, o), 1e-4);
    float a2 = spread * spread;
    float distribution = exp((hz * hz - 1.0) / (hz * hz * a2)) / (a2 * hz * hz * hz * hz);
    float fresnel = f0 + (1.0 - f0) * pow(1.0 - ho, 5.0);
    float geometry = min(1.0, min(2.0 * hz * oz / ho, 2.0 * hz * iz / ho));
    return specular / PI * distribution * fresnel * geometry / (iz * oz);
}

// The viewer page (OTMORPH_DISPLAY defined) draws to an 8-bit canvas: x / (1 + x) and the
// sRGB curve, as otmorph.render.car_paint_renderer.display; offscreen renders stay linear.
vec3 shown(vec3 linear) {
#ifdef OTMORPH_DISPLAY
    vec3 mapped = clamp(linear / (1.0 + linear), 0.0, 1.0);
    vec3 curved = 1.055 * pow(max(mapped, vec3(0.0)), vec3(1.0 / 2.4)) - 0.055;
    return clamp(mix(12.92 * mapped, curved, greaterThan(mapped, vec3(0.0031308))), 0.0, 1.0);
#else
    return linear;
#endif
}

void main() {
    if (u_mode == 1) {
        fragment = vec4(shown(flakes(u_fixed_angles.x, u_fixed_angles.y, u_fixed_level, v_uv)), 1.0);
        return;
    }
    vec3 n = normalize(v_normal);
    vec3 o = normalize(u_camera - v_position);
    vec3 i = normalize(u_light_direction);
    float coat_f0 = pow((u_ior - 1.0) / (u_ior + 1.0), 2.0);
    // directions inside the clear coat (pointing away from the surface)
    vec3 o_in = -refract(-o, n, 1.0 / u_ior);
    vec3 i_in = -refract(-i, n, 1.0 / u_ior);
    vec3 h = normalize(i_in + o_in);
    float theta_h = acos(clamp(dot(h, n), -1.0, 1.0));
    float theta_i = acos(clamp(dot(h, i_in), -1.0, 1.0));
    vec3 chi = texture(u_color_table, vec2(theta_h, theta_i) / (0.5 * PI)).rgb;
    float lobes = 0.0;
    for (int k = 0; k < u_lobes; ++k)
        lobes += cook_torrance(n, i_in, o_in, u_specular[k], u_spread[k], u_f0[k]);
    // mip level from the screen footprint of the flake texture (nearest level)
    vec2 footprint = max(abs(dFdx(v_uv)), abs(dFdy(v_uv))) * float(u_level0_size);
    int level = clamp(int(floor(log2(max(max(footprint.x, footprint.y), 1.0)))), 0, u_levels - 1);
    // a box corner is no measured colour: colours drawn near it can leave the RGB gamut
    vec3 flake = max(flakes(theta_h, theta_i, level, v_uv), vec3(0.0));
    vec3 brdf = chi * (u_diffuse / PI + lobes) + flake;
    float transmitted = (1.0 - schlick(dot(n, i), coat_f0)) * (1.0 - schlick(dot(n, o), coat_f0));
    float lit = max(dot(n, i), 0.0);
    vec3 environment = mix(u_ground, u_sky, 0.5 + 0.5 * reflect(-o, n).z);
    vec3 ambient = chi * u_diffuse * mix(u_ground, u_sky, 0.5 + 0.5 * n.z);
    vec3 color = transmitted * (brdf * lit * u_light_color + ambient)
               + schlick(dot(n, o), coat_f0) * environment;
    fragment = vec4(shown(color), 1.0);
}
