// otmorph viewer pages: what the paint and the plant viewer share. No library, no network:
// the page's data are packed into it by otmorph.io.viewer_pages.
"use strict";

const ARRAY_TYPES = {
  float32: Float32Array,
  float64: Float64Array,
  uint8: Uint8Array,
  uint16: Uint16Array,
  int32: Int32Array,
};

// The page's document: a JSON object whose packed arrays are {dtype, shape, data (base64)}.
function readDocument() {
  return JSON.parse(document.getElementById("otmorph-data").textContent);
}

function unpack(entry) {
  const text = atob(entry.data);
  const bytes = new Uint8Array(text.length);
  for (let index = 0; index < text.length; ++index) bytes[index] = text.charCodeAt(index);
  return new ARRAY_TYPES[entry.dtype](bytes.buffer);
}

function compile(gl, vertexSource, fragmentSource) {
  const program = gl.createProgram();
  for (const [kind, source, name] of [
    [gl.VERTEX_SHADER, vertexSource, "vertex"],
    [gl.FRAGMENT_SHADER, fragmentSource, "fragment"],
  ]) {
    const shader = gl.createShader(kind);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) {
      throw new Error(`the ${name} shader does not compile: ${gl.getShaderInfoLog(shader)}`);
    }
    gl.attachShader(program, shader);
  }
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS)) {
    throw new Error(`the program does not link: ${gl.getProgramInfoLog(program)}`);
  }
  return program;
}

// What WebGL reports it draws with (the browser may hide the GPU's name).
function rendererName(gl) {
  const extension = gl.getExtension("WEBGL_debug_renderer_info");
  return extension
    ? gl.getParameter(extension.UNMASKED_RENDERER_WEBGL)
    : gl.getParameter(gl.RENDERER);
}

// Column-major 4 × 4 matrices as WebGL takes them; the same maths as the Python renderer.
function perspective(fovDegrees, aspect, near, far) {
  const f = 1.0 / Math.tan((fovDegrees * Math.PI) / 360.0);
  return [
    f / aspect, 0, 0, 0,
    0, f, 0, 0,
    0, 0, (far + near) / (near - far), -1,
    0, 0, (2 * far * near) / (near - far), 0,
  ];
}

function normalize(vector) {
  const length = Math.hypot(vector[0], vector[1], vector[2]);
  return [vector[0] / length, vector[1] / length, vector[2] / length];
}

function cross(a, b) {
  return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
}

function dot(a, b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

function lookAt(eye, target, up) {
  const forward = normalize([target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]]);
  const side = normalize(cross(forward, up));
  const trueUp = cross(side, forward);
  return [
    side[0], trueUp[0], -forward[0], 0,
    side[1], trueUp[1], -forward[1], 0,
    side[2], trueUp[2], -forward[2], 0,
    -dot(side, eye), -dot(trueUp, eye), dot(forward, eye), 1,
  ];
}

function multiply(a, b) {
  const out = new Array(16).fill(0);
  for (let column = 0; column < 4; ++column) {
    for (let row = 0; row < 4; ++row) {
      let sum = 0;
      for (let k = 0; k < 4; ++k) sum += a[k * 4 + row] * b[column * 4 + k];
      out[column * 4 + row] = sum;
    }
  }
  return out;
}

// A direction from azimuth and elevation (radians) about the up axis.
function direction(azimuth, elevation, up) {
  const c = Math.cos(elevation);
  const planar = [c * Math.cos(azimuth), c * Math.sin(azimuth), Math.sin(elevation)];
  // up = z: as is; up = y: (x, z, y); up = x: (z, x, y)
  if (up === "y") return [planar[0], planar[2], planar[1]];
  if (up === "x") return [planar[2], planar[0], planar[1]];
  return planar;
}

function upVector(up) {
  return up === "x" ? [1, 0, 0] : up === "y" ? [0, 1, 0] : [0, 0, 1];
}

// Dragging on the canvas: onDrag(dx, dy, withShift) in pixels; the wheel: onWheel(sign).
function attachPointer(canvas, onDrag, onWheel) {
  let last = null;
  canvas.addEventListener("pointerdown", (event) => {
    last = [event.clientX, event.clientY];
    canvas.setPointerCapture(event.pointerId);
  });
  canvas.addEventListener("pointermove", (event) => {
    if (last === null) return;
    const dx = event.clientX - last[0];
    const dy = event.clientY - last[1];
    last = [event.clientX, event.clientY];
    onDrag(dx, dy, event.shiftKey || (event.buttons & 2) !== 0);
  });
  const release = () => {
    last = null;
  };
  canvas.addEventListener("pointerup", release);
  canvas.addEventListener("pointercancel", release);
  canvas.addEventListener("contextmenu", (event) => event.preventDefault());
  if (onWheel) {
    canvas.addEventListener(
      "wheel",
      (event) => {
        event.preventDefault();
        onWheel(Math.sign(event.deltaY));
      },
      { passive: false },
    );
  }
}

// Frames drawn per second over the last half second, written into an element.
class FrameRate {
  constructor(element) {
    this.element = element;
    this.frames = 0;
    this.since = performance.now();
    this.value = 0;
  }

  tick() {
    this.frames += 1;
    const now = performance.now();
    if (now - this.since >= 500) {
      this.value = (1000 * this.frames) / (now - this.since);
      this.element.textContent = `${this.value.toFixed(1)} fps`;
      this.frames = 0;
      this.since = now;
    }
  }
}

// Waits for the GPU to finish what was drawn (a one-pixel read back blocks until then).
function finish(gl) {
  const pixel = new Uint8Array(4);
  gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
}

// GLSL 3.30 source as GLSL ES 3.00 (WebGL2): the version line and default precisions.
function webShader(source, defines) {
  const header = [
    "#version 300 es",
    ...defines.map((name) => `#define ${name}`),
    "precision highp float;",
    "precision highp int;",
    "precision highp sampler2D;",
  ].join("\n");
  return source.replace(/^#version 330 core/, header);
}
