"""The car-paint GLSL shader (``otmorph/shaders/otmorph_carpaint.{vert,frag}``) run offscreen.

pyrender supplies the offscreen OpenGL context (EGL); the shader needs its
own textures and uniforms, which pyrender's material model has no room
for, so this module drives OpenGL directly: float textures read texel by
texel (the bundle's layout), a float framebuffer read back as linear RGB.

Two uses: :meth:`CarPaintRenderer.sphere` renders a lit sphere (Lambert, K
Cook-Torrance lobes, colour table, clear-coat refraction and reflection of
a sky/ground environment, statistical flakes at the mip level of the
screen footprint); :meth:`CarPaintRenderer.flake_quad` renders only the
flake term at fixed angles on a screen-filling quad, pixel for pixel what
:func:`otmorph.paints.reconstruct.reconstruct_at_angles` computes with
``lookup="inverse_cdf"``.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from otmorph.paints.color import WHITE_D65, XYZ_TO_RGB
from otmorph.paints.slice_grid import SliceGrid
from otmorph.paints.statistics import FlakeTextures
from otmorph.render.offscreen import offscreen_renderer

SHADERS = Path(__file__).resolve().parents[1] / "shaders"
MAX_LOBES = 8
MAX_ROWS = 64
LIGHT_DIRECTION = np.array([-0.45, -0.6, 0.66])  # towards the light: upper left, in front
LIGHT_COLOR = np.array([3.0, 3.0, 3.0])
SKY = np.array([0.55, 0.65, 0.8])
GROUND = np.array([0.18, 0.16, 0.14])


@dataclass(frozen=True)
class PaintForRendering:
    """A paint as the shader reads it."""

    textures: FlakeTextures
    color_table: np.ndarray  # (rows, columns, 3) linear RGB
    diffuse: float
    lobes: np.ndarray  # (K, 3): specular, spread, F0
    clearcoat_ior: float
    grid: SliceGrid


class CarPaintRenderer:
    """An offscreen float framebuffer and the compiled car-paint program."""

    def __init__(self, width: int, height: int):
        from OpenGL import GL

        self.width, self.height = width, height
        self._context = offscreen_renderer(width, height)  # makes its GL context current
        self._gl = GL
        self._program = self._compile()
        self._framebuffer, self._renderbuffers = self._create_framebuffer()
        self._textures: dict[str, int] = {}
        self._geometry: dict[str, tuple] = {}

    def close(self) -> None:
        self._context.delete()

    # set-up ---------------------------------------------------------------------------

    def _compile(self) -> int:
        GL = self._gl
        program = GL.glCreateProgram()
        for kind, name in ((GL.GL_VERTEX_SHADER, "vert"), (GL.GL_FRAGMENT_SHADER, "frag")):
            shader = GL.glCreateShader(kind)
            GL.glShaderSource(shader, (SHADERS / f"otmorph_carpaint.{name}").read_text())
            GL.glCompileShader(shader)
            if not GL.glGetShaderiv(shader, GL.GL_COMPILE_STATUS):
                log = GL.glGetShaderInfoLog(shader).decode(errors="replace")
                raise RuntimeError(f"otmorph_carpaint.{name} does not compile: {log}")
            GL.glAttachShader(program, shader)
        GL.glLinkProgram(program)
        if not GL.glGetProgramiv(program, GL.GL_LINK_STATUS):
            log = GL.glGetProgramInfoLog(program).decode(errors="replace")
            raise RuntimeError(f"the car-paint program does not link: {log}")
        return program

    def _create_framebuffer(self):
        GL = self._gl
        framebuffer = GL.glGenFramebuffers(1)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, framebuffer)
        color, depth = GL.glGenRenderbuffers(2)
        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, color)
        GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_RGBA32F, self.width, self.height)
        GL.glFramebufferRenderbuffer(
            GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_RENDERBUFFER, color
        )
        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, depth)
        GL.glRenderbufferStorage(
            GL.GL_RENDERBUFFER, GL.GL_DEPTH_COMPONENT24, self.width, self.height
        )
        GL.glFramebufferRenderbuffer(
            GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, GL.GL_RENDERBUFFER, depth
        )
        if GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER) != GL.GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError("the float framebuffer is incomplete on this OpenGL")
        return framebuffer, (color, depth)

    def _texture(self, name: str, pixels: np.ndarray, linear: bool, repeat: bool) -> None:
        GL = self._gl
        pixels = np.ascontiguousarray(pixels, dtype=np.float32)
        if pixels.ndim == 2:
            pixels = pixels[:, :, None]
        formats = {1: (GL.GL_R32F, GL.GL_RED), 3: (GL.GL_RGB32F, GL.GL_RGB)}
        internal, layout = formats[pixels.shape[2]]
        texture = self._textures.get(name) or GL.glGenTextures(1)
        self._textures[name] = texture
        GL.glBindTexture(GL.GL_TEXTURE_2D, texture)
        GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
        GL.glTexImage2D(
            GL.GL_TEXTURE_2D, 0, internal, pixels.shape[1], pixels.shape[0], 0, layout,
            GL.GL_FLOAT, pixels,
        )  # fmt: skip
        filtering = GL.GL_LINEAR if linear else GL.GL_NEAREST
        wrap = GL.GL_REPEAT if repeat else GL.GL_CLAMP_TO_EDGE
        for parameter, value in (
            (GL.GL_TEXTURE_MIN_FILTER, filtering),
            (GL.GL_TEXTURE_MAG_FILTER, filtering),
            (GL.GL_TEXTURE_WRAP_S, wrap),
            (GL.GL_TEXTURE_WRAP_T, wrap),
        ):
            GL.glTexParameteri(GL.GL_TEXTURE_2D, parameter, value)

    def load(self, paint: PaintForRendering) -> None:
        """Upload a paint's textures and parameters (replacing the previous paint's)."""
        GL = self._gl
        textures, grid = paint.textures, paint.grid
        if len(paint.lobes) > MAX_LOBES or grid.max_thetaI > MAX_ROWS:
            raise ValueError(
                f"paint: expected ≤ {MAX_LOBES} lobes and ≤ {MAX_ROWS} θ_I rows, received "
                f"{len(paint.lobes)} and {grid.max_thetaI}"
            )
        self._texture("color_table", paint.color_table, linear=True, repeat=False)
        self._texture("inverse_cdf", textures.inverse_cdf.astype(np.float32), False, False)
        self._texture("box_corners", textures.box_corners, linear=False, repeat=False)
        self._texture("random", textures.random, linear=False, repeat=True)
        GL.glUseProgram(self._program)
        for unit, name in enumerate(("color_table", "inverse_cdf", "box_corners", "random")):
            GL.glActiveTexture(GL.GL_TEXTURE0 + unit)
            GL.glBindTexture(GL.GL_TEXTURE_2D, self._textures[name])
            GL.glUniform1i(self._uniform(f"u_{name}"), unit)
        lobes = np.zeros((MAX_LOBES, 3), dtype=np.float32)
        lobes[: len(paint.lobes)] = paint.lobes
        GL.glUniform1i(self._uniform("u_lobes"), len(paint.lobes))
        for column, name in enumerate(("u_specular", "u_spread", "u_f0")):
            GL.glUniform1fv(self._uniform(f"{name}[0]"), MAX_LOBES, lobes[:, column])
        GL.glUniform1f(self._uniform("u_diffuse"), paint.diffuse)
        GL.glUniform1f(self._uniform("u_ior"), paint.clearcoat_ior)
        offsets = np.asarray(textures.offsets, dtype=np.float32)
        GL.glUniform2fv(self._uniform("u_offsets[0]"), 3, offsets)
        GL.glUniform1i(self._uniform("u_slices"), textures.num_slices)
        GL.glUniform1i(self._uniform("u_levels"), len(textures.sizes))
        GL.glUniform1i(self._uniform("u_level0_size"), int(textures.sizes[0][1]))
        GL.glUniform1i(self._uniform("u_num_theta_f"), grid.num_thetaF)
        GL.glUniform1i(self._uniform("u_num_theta_i"), grid.num_thetaI)
        GL.glUniform1i(self._uniform("u_max_theta_i"), grid.max_thetaI)
        lut = np.zeros(MAX_ROWS + 1, dtype=np.int32)
        lut[: len(grid.thetaFI_sliceLUT)] = grid.thetaFI_sliceLUT
        GL.glUniform1iv(self._uniform("u_slice_lut[0]"), MAX_ROWS + 1, lut)
        # column-major upload of the CPU's own matrix, so both sides convert alike
        GL.glUniformMatrix3fv(
            self._uniform("u_xyz_to_rgb"), 1, GL.GL_TRUE, XYZ_TO_RGB.astype(np.float32)
        )
        GL.glUniform3fv(self._uniform("u_white"), 1, WHITE_D65.astype(np.float32))
        GL.glUniform3fv(self._uniform("u_light_direction"), 1, _unit(LIGHT_DIRECTION))
        GL.glUniform3fv(self._uniform("u_light_color"), 1, LIGHT_COLOR.astype(np.float32))
        GL.glUniform3fv(self._uniform("u_sky"), 1, SKY.astype(np.float32))
        GL.glUniform3fv(self._uniform("u_ground"), 1, GROUND.astype(np.float32))

    def _uniform(self, name: str) -> int:
        location = self._gl.glGetUniformLocation(self._program, name)
        if location < 0:
            raise RuntimeError(f"the car-paint shader has no uniform {name!r}")
        return location

    def _mesh(self, name: str, vertices: np.ndarray, indices: np.ndarray):
        """A vertex array of (position 3, normal 3, uv 2) rows, made once per name."""
        if name in self._geometry:
            return self._geometry[name]
        GL = self._gl
        array = GL.glGenVertexArrays(1)
        GL.glBindVertexArray(array)
        vertex_buffer, index_buffer = GL.glGenBuffers(2)
        data = np.ascontiguousarray(vertices, dtype=np.float32)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vertex_buffer)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, data.nbytes, data, GL.GL_STATIC_DRAW)
        stride = 8 * 4
        for location, (size, offset) in enumerate(((3, 0), (3, 12), (2, 24))):
            GL.glEnableVertexAttribArray(location)
            GL.glVertexAttribPointer(
                location, size, GL.GL_FLOAT, GL.GL_FALSE, stride, ctypes.c_void_p(offset)
            )
        elements = np.ascontiguousarray(indices, dtype=np.uint32)
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, index_buffer)
        GL.glBufferData(GL.GL_ELEMENT_ARRAY_BUFFER, elements.nbytes, elements, GL.GL_STATIC_DRAW)
        self._geometry[name] = (array, len(elements))
        return self._geometry[name]

    # drawing --------------------------------------------------------------------------

    def _draw(self, mesh, view_projection: np.ndarray, camera: np.ndarray, uv_scale: float):
        GL = self._gl
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self._framebuffer)
        GL.glViewport(0, 0, self.width, self.height)
        GL.glClearColor(0.0, 0.0, 0.0, 0.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glUseProgram(self._program)
        GL.glUniformMatrix4fv(
            self._uniform("u_view_projection"), 1, GL.GL_TRUE, view_projection.astype(np.float32)
        )
        GL.glUniform3fv(self._uniform("u_camera"), 1, np.asarray(camera, dtype=np.float32))
        GL.glUniform1f(self._uniform("u_uv_scale"), uv_scale)
        array, count = mesh
        GL.glBindVertexArray(array)
        GL.glDrawElements(GL.GL_TRIANGLES, count, GL.GL_UNSIGNED_INT, None)
        GL.glFinish()
        data = GL.glReadPixels(0, 0, self.width, self.height, GL.GL_RGBA, GL.GL_FLOAT)
        pixels = np.frombuffer(data, dtype=np.float32).reshape(self.height, self.width, 4)
        return pixels.copy()

    def flake_quad(self, theta_f: float, theta_i: float, level: int = 0) -> np.ndarray:
        """(height, width, 3) linear RGB: only the flakes at fixed angles, uv = pixel centres.

        Row r of the result has v = (r + ½) / height, as the CPU reference's row r.
        """
        GL = self._gl
        quad = np.array(
            [[-1, -1, 0, 0, 0, 1, 0, 0], [1, -1, 0, 0, 0, 1, 1, 0],
             [1, 1, 0, 0, 0, 1, 1, 1], [-1, 1, 0, 0, 0, 1, 0, 1]],
            dtype=np.float32,
        )  # fmt: skip
        mesh = self._mesh("quad", quad, np.array([0, 1, 2, 0, 2, 3]))
        GL.glUseProgram(self._program)
        GL.glUniform1i(self._uniform("u_mode"), 1)
        GL.glUniform2f(self._uniform("u_fixed_angles"), theta_f, theta_i)
        GL.glUniform1i(self._uniform("u_fixed_level"), level)
        pixels = self._draw(mesh, np.eye(4), np.array([0.0, 0.0, 1.0]), 1.0)
        return pixels[:, :, :3].astype(np.float64)

    def sphere(self, uv_scale: float = 1.0) -> np.ndarray:
        """(height, width, 4) linear RGB and coverage: a lit sphere of radius 1 at the origin."""
        GL = self._gl
        vertices, indices = uv_sphere()
        mesh = self._mesh("sphere", vertices, indices)
        GL.glUseProgram(self._program)
        GL.glUniform1i(self._uniform("u_mode"), 0)
        camera = np.array([0.0, -4.4, 0.8])
        view_projection = _perspective(30.0, self.width / self.height, 0.1, 10.0) @ _look_at(
            camera, np.zeros(3), np.array([0.0, 0.0, 1.0])
        )
        return self._draw(mesh, view_projection, camera, uv_scale)


def display(pixels: np.ndarray, background=(0.5, 0.5, 0.5)) -> np.ndarray:
    """(h, w, 3) sRGB in [0, 1] from a render (linear RGB + coverage), top row first.

    Tone mapping x / (1 + x) keeps the sparkles and the highlight from clipping.
    """
    from otmorph.paints.color import linear_to_srgb

    color, coverage = pixels[::-1, :, :3], pixels[::-1, :, 3:4]
    mapped = np.clip(linear_to_srgb(np.clip(color / (1.0 + color), 0.0, 1.0)), 0.0, 1.0)
    return coverage * mapped + (1.0 - coverage) * np.asarray(background)


def uv_sphere(rings: int = 96, segments: int = 192):
    """Vertices (position, normal, uv) and triangle indices of a unit sphere, Z up."""
    theta = np.linspace(0.0, math.pi, rings + 1)
    phi = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    tt, pp = np.meshgrid(theta, phi, indexing="ij")
    normals = np.stack([np.sin(tt) * np.cos(pp), np.sin(tt) * np.sin(pp), np.cos(tt)], axis=-1)
    # uv in arc length: 1 unit of uv per 2π of longitude on the equator, alike along latitude
    uv = np.stack([pp / (2.0 * math.pi), tt / (2.0 * math.pi)], axis=-1)
    vertices = np.concatenate([normals, normals, uv], axis=-1).reshape(-1, 8)
    index = np.arange((rings + 1) * (segments + 1)).reshape(rings + 1, segments + 1)
    a, b = index[:-1, :-1].ravel(), index[:-1, 1:].ravel()
    c, d = index[1:, :-1].ravel(), index[1:, 1:].ravel()
    triangles = np.stack([np.stack([a, c, b], axis=1), np.stack([b, c, d], axis=1)], axis=1)
    return vertices, triangles.reshape(-1)


def _unit(vector) -> np.ndarray:
    vector = np.asarray(vector, dtype=np.float64)
    return (vector / np.linalg.norm(vector)).astype(np.float32)


def _look_at(eye, target, up) -> np.ndarray:
    forward = _unit(np.asarray(target) - np.asarray(eye)).astype(np.float64)
    side = np.cross(forward, up)
    side /= np.linalg.norm(side)
    true_up = np.cross(side, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = side, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ np.asarray(eye, dtype=np.float64)
    return view


def _perspective(fov_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / math.tan(math.radians(fov_degrees) / 2.0)
    return np.array(
        [
            [f / aspect, 0, 0, 0],
            [0, f, 0, 0],
            [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
            [0, 0, -1, 0],
        ]
    )
