// otmorph plant viewer: the growth animation as points, scrubbed with a time slider. Each scan
// interval holds its point pairs' ends; a point at the interval's t is (1 - t) start + t end,
// its colour blends alike and a fading pair's opacity is 1 - t: the frames stage's formulas,
// evaluated at any t rather than at the frames' alone.
"use strict";

const VERTEX_SHADER = `#version 300 es
precision highp float;
layout(location = 0) in vec3 a_start;
layout(location = 1) in vec3 a_end;
layout(location = 2) in vec3 a_start_color;
layout(location = 3) in vec3 a_end_color;
layout(location = 4) in float a_fade;
layout(location = 5) in float a_label;
uniform mat4 u_view_projection;
uniform float u_t;
uniform float u_point_size;
uniform int u_color_mode;  // 0: the frames' colours; 1: one colour per segment match
uniform sampler2D u_palette;
out vec4 v_color;
void main() {
    gl_Position = u_view_projection * vec4(mix(a_start, a_end, u_t), 1.0);
    gl_PointSize = u_point_size;
    vec3 color = u_color_mode == 0
        ? mix(a_start_color, a_end_color, u_t)
        : texelFetch(u_palette, ivec2(int(a_label + 0.5), 0), 0).rgb;
    v_color = vec4(color, a_fade > 0.5 ? 1.0 - u_t : 1.0);
}`;

const FRAGMENT_SHADER = `#version 300 es
precision highp float;
in vec4 v_color;
out vec4 fragment;
void main() {
    fragment = vec4(v_color.rgb * v_color.a, v_color.a);
}`;

const BACKGROUND = [0.13, 0.13, 0.14];
const PLAY_SECONDS = 8.0; // the whole sequence, once

const data = readDocument();
const canvas = document.getElementById("view");
const status = document.getElementById("status");
const gl = canvas.getContext("webgl2", { antialias: false, alpha: false, preserveDrawingBuffer: true });
if (!gl) {
  status.textContent = "This browser has no WebGL2: the viewer cannot draw.";
  throw new Error("no WebGL2");
}
const program = compile(gl, VERTEX_SHADER, FRAGMENT_SHADER);
const uniform = (name) => gl.getUniformLocation(program, name);
gl.useProgram(program);

const palette = unpack(data.palette);
gl.activeTexture(gl.TEXTURE0);
gl.bindTexture(gl.TEXTURE_2D, gl.createTexture());
gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGB8, Math.max(palette.length / 3, 1), 1, 0, gl.RGB, gl.UNSIGNED_BYTE,
  palette.length ? palette : new Uint8Array(3));
gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
gl.uniform1i(uniform("u_palette"), 0);

function attribute(location, values, size, type, normalized) {
  gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
  gl.bufferData(gl.ARRAY_BUFFER, values, gl.STATIC_DRAW);
  gl.enableVertexAttribArray(location);
  gl.vertexAttribPointer(location, size, type, normalized, 0, 0);
}

const intervals = data.intervals.map((interval, index) => {
  const array = gl.createVertexArray();
  gl.bindVertexArray(array);
  const field = (name) => unpack(data.arrays[`${name}_${index}`]);
  attribute(0, field("start"), 3, gl.FLOAT, false);
  attribute(1, field("end"), 3, gl.FLOAT, false);
  attribute(2, field("start_color"), 3, gl.UNSIGNED_BYTE, true);
  attribute(3, field("end_color"), 3, gl.UNSIGNED_BYTE, true);
  attribute(4, field("fade"), 1, gl.UNSIGNED_BYTE, false);
  attribute(5, Float32Array.from(field("label")), 1, gl.FLOAT, false);
  gl.bindVertexArray(null);
  return { array, count: interval.shown };
});

const times = data.times;
const first = times[0];
const last = times[times.length - 1];
const state = {
  time: first,
  playing: false,
  colorMode: 0,
  pointSize: 2,
  view: { azimuth: -Math.PI / 2, elevation: 0.25, distance: (1.15 * data.radius) / Math.sin(Math.PI / 12) },
};

// The interval and its t at a time: [t_i, t_i+1) belongs to interval i, the last time to the last.
function locate(time) {
  let interval = 0;
  while (interval < times.length - 2 && time >= times[interval + 1]) interval += 1;
  const span = times[interval + 1] - times[interval];
  const t = Math.min(Math.max((time - times[interval]) / span, 0.0), 1.0);
  return { interval, t };
}

// ---------------------------------------------------------------- controls

const slider = document.getElementById("time");
Object.assign(slider, { min: String(first), max: String(last), step: String((last - first) / 1000) });
slider.value = String(first);
slider.addEventListener("input", () => {
  state.time = Number(slider.value);
});
const ticks = document.getElementById("ticks");
times.forEach((time, index) => {
  const mark = document.createElement("span");
  mark.style.left = `${(100 * (time - first)) / (last - first)}%`;
  mark.textContent = `scan ${index} · t ${time}`;
  mark.title = data.scans[index];
  ticks.appendChild(mark);
});
const playButton = document.getElementById("play");
playButton.addEventListener("click", () => {
  state.playing = !state.playing;
  if (state.playing && state.time >= last) state.time = first;
  playButton.textContent = state.playing ? "Pause" : "Play";
});
document.getElementById("colors").addEventListener("change", (event) => {
  state.colorMode = event.target.value === "segments" ? 1 : 0;
});
const sizeInput = document.getElementById("point-size");
sizeInput.value = String(state.pointSize);
sizeInput.addEventListener("input", () => {
  state.pointSize = Number(sizeInput.value);
});
attachPointer(
  canvas,
  (dx, dy) => {
    state.view.azimuth -= dx * 0.01;
    state.view.elevation = Math.min(1.5, Math.max(-1.5, state.view.elevation + dy * 0.01));
  },
  (sign) => {
    state.view.distance *= 1 + 0.08 * sign;
  },
);

const subsampled = data.intervals.filter((interval) => interval.shown < interval.points);
document.getElementById("points").textContent = data.intervals
  .map((interval, index) => `${index}: ${interval.shown.toLocaleString("en")}` +
    (interval.shown < interval.points ? ` of ${interval.points.toLocaleString("en")}` : ""))
  .join(" · ");
if (subsampled.length) {
  document.getElementById("subsampled").textContent =
    "Some intervals show a random subset of their paths (export.viewer_points).";
}

// ---------------------------------------------------------------- drawing

function viewProjection() {
  const up = data.up_axis;
  const eye = direction(state.view.azimuth, state.view.elevation, up).map((v) => v * state.view.distance);
  const projection = perspective(30.0, canvas.width / canvas.height, 0.01 * state.view.distance,
    10.0 * state.view.distance);
  return multiply(projection, lookAt(eye, [0, 0, 0], upVector(up)));
}

function draw() {
  const { interval, t } = locate(state.time);
  gl.viewport(0, 0, canvas.width, canvas.height);
  gl.clearColor(...BACKGROUND, 1.0);
  gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  gl.enable(gl.DEPTH_TEST);
  gl.enable(gl.BLEND);
  gl.blendFunc(gl.ONE, gl.ONE_MINUS_SRC_ALPHA);
  gl.useProgram(program);
  gl.uniformMatrix4fv(uniform("u_view_projection"), false, new Float32Array(viewProjection()));
  gl.uniform1f(uniform("u_t"), t);
  gl.uniform1f(uniform("u_point_size"), state.pointSize);
  gl.uniform1i(uniform("u_color_mode"), state.colorMode);
  const shape = intervals[interval];
  gl.bindVertexArray(shape.array);
  gl.drawArrays(gl.POINTS, 0, shape.count);
  gl.bindVertexArray(null);
  const scan = times.findIndex((time) => Math.abs(time - state.time) <= 1e-9 * Math.max(1, Math.abs(time)));
  document.getElementById("now").textContent =
    `time ${state.time.toFixed(3)} · interval ${interval}, t ${t.toFixed(3)}` +
    (scan >= 0 ? ` · scan ${scan} (${data.scans[scan]})` : "");
}

const frameRate = new FrameRate(document.getElementById("fps"));
document.getElementById("renderer").textContent = rendererName(gl);
let previous = performance.now();

function loop(now) {
  if (state.playing) {
    state.time += ((now - previous) / 1000) * ((last - first) / PLAY_SECONDS);
    if (state.time >= last) {
      state.time = last;
      state.playing = false;
      playButton.textContent = "Play";
    }
    slider.value = String(state.time);
  }
  previous = now;
  draw();
  frameRate.tick();
  requestAnimationFrame(loop);
}
requestAnimationFrame(loop);

// What the tests drive (the page itself needs none of it).
window.otmorphViewer = {
  renderer: rendererName(gl),
  state,
  center: data.center,
  locate,
  viewProjection,
  setTime: (time) => {
    state.time = time;
    slider.value = String(time);
  },
  drawNow: () => {
    draw();
    finish(gl);
  },
};
status.textContent = "";
