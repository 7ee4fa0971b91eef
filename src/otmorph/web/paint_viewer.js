// otmorph paint viewer: a sphere or a flat panel shaded by otmorph's car-paint shader (the same
// GLSL as the offscreen renders), the paints' weights on sliders. A realisation of the weights
// is computed here exactly as otmorph.paints.mixing.FlakeRealiser.box_corners and
// otmorph.paints.analytic.mix_analytic do: box corners sum_p w_p g_p in float32, the corners
// swapped per channel and L* clamped at 0 when a weight is negative, a*, b* zeroed in no_hue.
"use strict";

const MAX_LOBES = 8;
const MAX_ROWS = 64;
const MINIMUM_SPREAD = 1e-3;
const LOBE_BOUNDS = [
  [0.0, Infinity],
  [MINIMUM_SPREAD, Infinity],
  [0.0, 1.0],
];
const LOBE_FIELDS = ["specular", "spread", "f0"];
const DELTA = 6.0 / 29.0;

const data = readDocument();
const canvas = document.getElementById("view");
const status = document.getElementById("status");
const gl = canvas.getContext("webgl2", {
  antialias: false,
  alpha: false,
  preserveDrawingBuffer: true,
});
if (!gl) {
  status.textContent = "This browser has no WebGL2: the viewer cannot draw.";
  throw new Error("no WebGL2");
}

const paints = data.paints;
const rows = data.rows;
const width = data.width;
const corners = unpack(data.arrays.corners); // (P, rows, 2 width, 3) CIELAB, float32
const perPaint = rows * 2 * width * 3;
const realised = new Float32Array(perPaint);
const labTables = unpack(data.arrays.lab_tables); // (P, table rows, columns, 3) float64
const rgbTables = unpack(data.arrays.rgb_tables);
const tableShape = data.arrays.rgb_tables.shape.slice(1);
const tableSize = tableShape[0] * tableShape[1] * 3;

// ---------------------------------------------------------------- realisation of weights

function modeWeights(weights, mode) {
  const first = weights.map((_, index) => (index === 0 ? 1.0 : 0.0));
  const flake = weights.map((weight) => [weight, weight, weight]);
  let parameters = weights.slice();
  if (mode === "lightness") {
    flake.forEach((channels, paint) => {
      channels[1] = first[paint];
      channels[2] = first[paint];
    });
    parameters = first;
  } else if (mode === "hue") {
    flake.forEach((channels, paint) => {
      channels[0] = first[paint];
    });
  }
  return { flake, parameters };
}

function realiseCorners(weights, mode) {
  const { flake } = modeWeights(weights, mode);
  const single = flake.map((channels) => channels.map(Math.fround));
  const count = weights.length;
  for (let index = 0; index < perPaint; index += 3) {
    for (let channel = 0; channel < 3; ++channel) {
      let sum = Math.fround(corners[index + channel] * single[0][channel]);
      for (let paint = 1; paint < count; ++paint) {
        const term = Math.fround(corners[paint * perPaint + index + channel] * single[paint][channel]);
        sum = Math.fround(sum + term);
      }
      realised[index + channel] = sum;
    }
  }
  if (weights.some((weight) => weight < 0)) {
    // the corners may cross: the box is the one they span, and L* stays >= 0
    for (let low = 0; low < perPaint; low += 6) {
      for (let channel = 0; channel < 3; ++channel) {
        const a = realised[low + channel];
        const b = realised[low + 3 + channel];
        realised[low + channel] = Math.min(a, b);
        realised[low + 3 + channel] = Math.max(a, b);
      }
      realised[low] = Math.max(realised[low], 0.0);
      realised[low + 3] = Math.max(realised[low + 3], 0.0);
    }
  }
  if (mode === "no_hue") {
    for (let index = 0; index < perPaint; index += 3) {
      realised[index + 1] = 0.0;
      realised[index + 2] = 0.0;
    }
  }
  return realised;
}

function labToLinearRgb(lab, out, offset) {
  const fy = (lab[0] + 16.0) / 116.0;
  const f = [fy + lab[1] / 500.0, fy, fy - lab[2] / 200.0];
  const xyz = f.map((value, channel) => {
    const cubed = Math.abs(value) > DELTA ? value ** 3 : 3 * DELTA ** 2 * (value - 4.0 / 29.0);
    return cubed * data.white[channel];
  });
  for (let row = 0; row < 3; ++row) {
    const m = data.xyz_to_rgb;
    out[offset + row] = xyz[0] * m[3 * row] + xyz[1] * m[3 * row + 1] + xyz[2] * m[3 * row + 2];
  }
}

function mixAnalytic(weights) {
  const clamped = [];
  const weighted = (values) => {
    let total = values[0] * weights[0];
    for (let paint = 1; paint < values.length; ++paint) total = total + values[paint] * weights[paint];
    return total;
  };
  let diffuse = weighted(data.diffuse);
  if (diffuse < 0) {
    clamped.push("diffuse");
    diffuse = 0.0;
  }
  let ior = weighted(data.clearcoat_ior);
  if (ior < 1) {
    clamped.push("clearcoat_ior");
    ior = 1.0;
  }
  const lobes = data.lobes[0].map((lobe, k) =>
    lobe.map((_, column) => {
      const value = weighted(data.lobes.map((paint) => paint[k][column]));
      const [lower, upper] = LOBE_BOUNDS[column];
      if (!(lower <= value && value <= upper)) {
        clamped.push(`lobes[${k}].${LOBE_FIELDS[column]}`);
        return Math.min(Math.max(value, lower), upper);
      }
      return value;
    }),
  );
  const table = new Float32Array(tableSize);
  const unit = weights.findIndex((weight) => weight === 1.0);
  if (unit >= 0 && weights.filter((weight) => weight !== 0).length === 1) {
    table.set(rgbTables.subarray(unit * tableSize, (unit + 1) * tableSize));
  } else {
    let dark = 0;
    let outside = 0;
    const lab = [0, 0, 0];
    const rgb = [0, 0, 0];
    for (let index = 0; index < tableSize; index += 3) {
      for (let channel = 0; channel < 3; ++channel) {
        let sum = labTables[index + channel] * weights[0];
        for (let paint = 1; paint < weights.length; ++paint) {
          sum += labTables[paint * tableSize + index + channel] * weights[paint];
        }
        lab[channel] = sum;
      }
      if (lab[0] < 0) {
        dark += 1;
        lab[0] = 0.0;
      }
      labToLinearRgb(lab, rgb, 0);
      if (rgb.some((value) => value < 0)) outside += 1;
      for (let channel = 0; channel < 3; ++channel) table[index + channel] = Math.max(rgb[channel], 0.0);
    }
    if (dark) clamped.push(`color_table L*: ${dark} texels`);
    if (outside) clamped.push(`color_table RGB: ${outside} texels`);
  }
  return { diffuse, lobes, clearcoat_ior: ior, colorTable: table, clamped };
}

// ---------------------------------------------------------------- WebGL set-up

const floatLinear = gl.getExtension("OES_texture_float_linear");
const program = compile(
  gl,
  webShader(data.shaders.vertex, []),
  webShader(data.shaders.fragment, ["OTMORPH_DISPLAY"]),
);
gl.useProgram(program);
const uniform = (name) => gl.getUniformLocation(program, name);
gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);

function makeTexture(unit, name, internal, layout, columns, height, pixels, linear) {
  const texture = gl.createTexture();
  gl.activeTexture(gl.TEXTURE0 + unit);
  gl.bindTexture(gl.TEXTURE_2D, texture);
  gl.texImage2D(gl.TEXTURE_2D, 0, internal, columns, height, 0, layout, gl.FLOAT, pixels);
  const filter = linear ? gl.LINEAR : gl.NEAREST;
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, filter);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, filter);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  gl.uniform1i(uniform(name), unit);
  return texture;
}

// 32-bit float filtering is an extension; half floats filter everywhere
const tableFormat = floatLinear ? gl.RGB32F : gl.RGB16F;
const colorTableTexture = makeTexture(
  0, "u_color_table", tableFormat, gl.RGB, tableShape[1], tableShape[0], rgbTables.subarray(0, tableSize), true,
);
const inverseShape = data.arrays.inverse_cdf.shape;
makeTexture(
  1, "u_inverse_cdf", gl.R32F, gl.RED, inverseShape[1], inverseShape[0],
  Float32Array.from(unpack(data.arrays.inverse_cdf)), false,
);
const cornersTexture = makeTexture(
  2, "u_box_corners", gl.RGB32F, gl.RGB, 2 * width, rows, corners.subarray(0, perPaint), false,
);
const randomShape = data.arrays.random.shape;
makeTexture(3, "u_random", gl.R32F, gl.RED, randomShape[1], randomShape[0], unpack(data.arrays.random), false);

gl.uniform2fv(uniform("u_offsets[0]"), new Float32Array(data.offsets.flat()));
gl.uniform1i(uniform("u_slices"), data.num_slices);
gl.uniform1i(uniform("u_levels"), data.sizes.length);
gl.uniform1i(uniform("u_level0_size"), data.sizes[0][1]);
gl.uniform1i(uniform("u_num_theta_f"), data.grid.num_thetaF);
gl.uniform1i(uniform("u_num_theta_i"), data.grid.num_thetaI);
gl.uniform1i(uniform("u_max_theta_i"), data.grid.max_thetaI);
const lut = new Int32Array(MAX_ROWS + 1);
lut.set(data.grid.thetaFI_sliceLUT);
gl.uniform1iv(uniform("u_slice_lut[0]"), lut);
gl.uniformMatrix3fv(uniform("u_xyz_to_rgb"), true, new Float32Array(data.xyz_to_rgb));
gl.uniform3fv(uniform("u_white"), new Float32Array(data.white));
gl.uniform3fv(uniform("u_light_color"), new Float32Array(data.light_color));
gl.uniform3fv(uniform("u_sky"), new Float32Array(data.sky));
gl.uniform3fv(uniform("u_ground"), new Float32Array(data.ground));

function mesh(vertices, indices) {
  const array = gl.createVertexArray();
  gl.bindVertexArray(array);
  gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
  gl.bufferData(gl.ARRAY_BUFFER, vertices, gl.STATIC_DRAW);
  [[3, 0], [3, 12], [2, 24]].forEach(([size, offset], location) => {
    gl.enableVertexAttribArray(location);
    gl.vertexAttribPointer(location, size, gl.FLOAT, false, 32, offset);
  });
  gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, gl.createBuffer());
  gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, indices, gl.STATIC_DRAW);
  gl.bindVertexArray(null);
  return { array, count: indices.length };
}

// otmorph.render.car_paint_renderer.uv_sphere: uv in arc length, one unit per 2 pi
function uvSphere(rings, segments) {
  const vertices = new Float32Array((rings + 1) * (segments + 1) * 8);
  let at = 0;
  for (let ring = 0; ring <= rings; ++ring) {
    const theta = ring === rings ? Math.PI : (ring * Math.PI) / rings;
    for (let segment = 0; segment <= segments; ++segment) {
      const phi = segment === segments ? 2 * Math.PI : (segment * 2 * Math.PI) / segments;
      const normal = [Math.sin(theta) * Math.cos(phi), Math.sin(theta) * Math.sin(phi), Math.cos(theta)];
      vertices.set([...normal, ...normal, phi / (2 * Math.PI), theta / (2 * Math.PI)], at);
      at += 8;
    }
  }
  const indices = new Uint32Array(rings * segments * 6);
  at = 0;
  for (let ring = 0; ring < rings; ++ring) {
    for (let segment = 0; segment < segments; ++segment) {
      const a = ring * (segments + 1) + segment;
      const b = a + 1;
      const c = a + segments + 1;
      const d = c + 1;
      indices.set([a, c, b, b, c, d], at);
      at += 6;
    }
  }
  return mesh(vertices, indices);
}

// a 2 × 2 panel in the x-z plane facing -y, flakes as dense as on the sphere's equator
function panel() {
  const s = 1.0 / (2 * Math.PI);
  const vertices = new Float32Array([
    -1, 0, -1, 0, -1, 0, 0, 0,
    1, 0, -1, 0, -1, 0, 2 * s, 0,
    1, 0, 1, 0, -1, 0, 2 * s, 2 * s,
    -1, 0, 1, 0, -1, 0, 0, 2 * s,
  ]);
  return mesh(vertices, new Uint32Array([0, 2, 1, 0, 3, 2]));
}

// otmorph.render.car_paint_renderer.CarPaintRenderer.flake_quad: uv = pixel centres
function screenQuad() {
  const vertices = new Float32Array([
    -1, -1, 0, 0, 0, 1, 0, 0,
    1, -1, 0, 0, 0, 1, 1, 0,
    1, 1, 0, 0, 0, 1, 1, 1,
    -1, 1, 0, 0, 0, 1, 0, 1,
  ]);
  return mesh(vertices, new Uint32Array([0, 1, 2, 0, 2, 3]));
}

const meshes = { sphere: uvSphere(96, 192), panel: panel(), flakes: screenQuad() };

// ---------------------------------------------------------------- state and controls

const state = {
  weights: data.initial_weights.slice(),
  mode: data.mode,
  geometry: "sphere",
  level: 0,
  thetaF: 0.35,
  thetaI: 0.2,
  view: { azimuth: -Math.PI / 2, elevation: Math.asin(0.8 / Math.hypot(4.4, 0.8)), distance: Math.hypot(4.4, 0.8) },
  light: {
    azimuth: Math.atan2(data.light_direction[1], data.light_direction[0]),
    elevation: Math.asin(data.light_direction[2]),
  },
  dirty: true,
  lastRealiseMs: 0,
  clamped: [],
};

const controls = document.getElementById("weights");
const sliders = [];
const weightText = document.getElementById("weight-values");
paints.forEach((name, paint) => {
  if (paint === 0) return;
  const label = document.createElement("label");
  label.textContent = `${name} `;
  const slider = document.createElement("input");
  Object.assign(slider, { type: "range", min: "-0.5", max: "1.5", step: "0.01", id: `weight-${paint}` });
  slider.setAttribute("list", "unit-weights"); // ticks at 0 and 1: beyond them it extrapolates
  slider.value = String(state.weights[paint]);
  slider.addEventListener("input", () => {
    setWeightOf(paint, Number(slider.value));
  });
  label.appendChild(slider);
  controls.appendChild(label);
  sliders.push(slider);
});

function setWeightOf(paint, value) {
  state.weights[paint] = value;
  let others = 0;
  for (let index = 1; index < state.weights.length; ++index) others += state.weights[index];
  state.weights[0] = 1.0 - others; // the first paint takes what the others leave: sum 1
  state.dirty = true;
}

function setWeights(weights) {
  if (weights.length !== paints.length) {
    throw new Error(`weights: expected ${paints.length} values, received ${weights.length}`);
  }
  state.weights = weights.slice();
  sliders.forEach((slider, index) => {
    slider.value = String(weights[index + 1]);
  });
  state.dirty = true;
}

const modeSelect = document.getElementById("mode");
modeSelect.value = state.mode;
modeSelect.addEventListener("change", () => {
  state.mode = modeSelect.value;
  state.dirty = true;
});
const geometrySelect = document.getElementById("geometry");
const angleControls = document.getElementById("angles");
geometrySelect.addEventListener("change", () => {
  state.geometry = geometrySelect.value;
  angleControls.hidden = state.geometry !== "flakes";
  resize();
});
for (const [id, key] of [["theta-f", "thetaF"], ["theta-i", "thetaI"]]) {
  const input = document.getElementById(id);
  input.value = String(state[key]);
  input.addEventListener("input", () => {
    state[key] = Number(input.value);
  });
}
const levelSelect = document.getElementById("level");
data.sizes.forEach(([height, columns], level) => {
  const option = document.createElement("option");
  option.value = String(level);
  option.textContent = `${level} (${columns} × ${height})`;
  levelSelect.appendChild(option);
});
levelSelect.addEventListener("change", () => {
  state.level = Number(levelSelect.value);
  resize();
});

const viewSize = Number(canvas.getAttribute("width"));
function resize() {
  if (state.geometry === "flakes") {
    // one texel per pixel, shown enlarged without smoothing
    const [height, columns] = data.sizes[state.level];
    const zoom = Math.max(1, Math.floor(viewSize / Math.max(height, columns)));
    canvas.width = columns;
    canvas.height = height;
    canvas.style.width = `${columns * zoom}px`;
    canvas.style.height = `${height * zoom}px`;
    canvas.dataset.zoom = String(zoom);
  } else {
    canvas.width = viewSize;
    canvas.height = viewSize;
    canvas.style.width = `${viewSize}px`;
    canvas.style.height = `${viewSize}px`;
    canvas.dataset.zoom = "1";
  }
}

attachPointer(
  canvas,
  (dx, dy, light) => {
    const target = light ? state.light : state.view;
    target.azimuth -= dx * 0.01;
    target.elevation = Math.min(1.5, Math.max(-1.5, target.elevation + dy * 0.01));
  },
  (sign) => {
    state.view.distance = Math.min(12, Math.max(2.2, state.view.distance * (1 + 0.08 * sign)));
  },
);

// ---------------------------------------------------------------- drawing

function realiseNow() {
  const started = performance.now();
  realiseCorners(state.weights, state.mode);
  gl.activeTexture(gl.TEXTURE2);
  gl.bindTexture(gl.TEXTURE_2D, cornersTexture);
  gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, 2 * width, rows, gl.RGB, gl.FLOAT, realised);
  const { parameters } = modeWeights(state.weights, state.mode);
  const analytic = mixAnalytic(parameters);
  gl.activeTexture(gl.TEXTURE0);
  gl.bindTexture(gl.TEXTURE_2D, colorTableTexture);
  gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, tableShape[1], tableShape[0], gl.RGB, gl.FLOAT, analytic.colorTable);
  const lobes = new Float32Array(MAX_LOBES * 3);
  analytic.lobes.forEach((lobe, k) => lobes.set(lobe, 3 * k));
  gl.uniform1i(uniform("u_lobes"), analytic.lobes.length);
  for (const [column, name] of ["u_specular", "u_spread", "u_f0"].entries()) {
    const values = new Float32Array(MAX_LOBES);
    for (let k = 0; k < MAX_LOBES; ++k) values[k] = lobes[3 * k + column];
    gl.uniform1fv(uniform(`${name}[0]`), values);
  }
  gl.uniform1f(uniform("u_diffuse"), analytic.diffuse);
  gl.uniform1f(uniform("u_ior"), analytic.clearcoat_ior);
  state.clamped = analytic.clamped;
  state.lastRealiseMs = performance.now() - started;
  state.dirty = false;
  weightText.textContent = paints
    .map((name, paint) => `${name} ${state.weights[paint].toFixed(2)}`)
    .join(" · ");
  document.getElementById("clamped").textContent = analytic.clamped.length
    ? `clamped: ${analytic.clamped.join(", ")}`
    : "";
}

function viewProjection() {
  const eye = direction(state.view.azimuth, state.view.elevation, "z").map((v) => v * state.view.distance);
  const projection = perspective(30.0, canvas.width / canvas.height, 0.1, 20.0);
  return { eye, matrix: multiply(projection, lookAt(eye, [0, 0, 0], [0, 0, 1])) };
}

function draw() {
  if (state.dirty) realiseNow();
  gl.viewport(0, 0, canvas.width, canvas.height);
  gl.clearColor(0.5, 0.5, 0.5, 1.0);
  gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  gl.enable(gl.DEPTH_TEST);
  gl.useProgram(program);
  const flakesOnly = state.geometry === "flakes";
  gl.uniform1i(uniform("u_mode"), flakesOnly ? 1 : 0);
  gl.uniform2f(uniform("u_fixed_angles"), state.thetaF, state.thetaI);
  gl.uniform1i(uniform("u_fixed_level"), state.level);
  const light = direction(state.light.azimuth, state.light.elevation, "z");
  gl.uniform3fv(uniform("u_light_direction"), new Float32Array(light));
  if (flakesOnly) {
    gl.uniformMatrix4fv(uniform("u_view_projection"), false, new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]));
    gl.uniform3fv(uniform("u_camera"), new Float32Array([0, 0, 1]));
    gl.uniform1f(uniform("u_uv_scale"), 1.0);
  } else {
    const { eye, matrix } = viewProjection();
    gl.uniformMatrix4fv(uniform("u_view_projection"), false, new Float32Array(matrix));
    gl.uniform3fv(uniform("u_camera"), new Float32Array(eye));
    gl.uniform1f(uniform("u_uv_scale"), data.uv_scale);
  }
  const shape = meshes[state.geometry];
  gl.bindVertexArray(shape.array);
  gl.drawElements(gl.TRIANGLES, shape.count, gl.UNSIGNED_INT, 0);
  gl.bindVertexArray(null);
}

const frameRate = new FrameRate(document.getElementById("fps"));
document.getElementById("renderer").textContent = rendererName(gl);

function loop() {
  draw();
  frameRate.tick();
  document.getElementById("realise-time").textContent = `realisation ${state.lastRealiseMs.toFixed(2)} ms`;
  requestAnimationFrame(loop);
}

resize();
requestAnimationFrame(loop);

// What the tests and the benchmark drive (the page itself needs none of it).
window.otmorphViewer = {
  renderer: rendererName(gl),
  floatLinear: Boolean(floatLinear),
  paints,
  state,
  setWeights,
  realiseCorners: (weights, mode) => Array.from(realiseCorners(weights, mode)),
  parameters: (weights, mode) => {
    const result = mixAnalytic(modeWeights(weights, mode).parameters);
    return { ...result, colorTable: Array.from(result.colorTable) };
  },
  drawNow: () => {
    draw();
    finish(gl);
  },
  // Weights that change every frame (t from -0.25 to 1.25 between the first two paints):
  // each frame realises, uploads and draws, then waits for the GPU.
  benchmark: (frames) => {
    const times = [];
    const realiseTimes = [];
    for (let frame = 0; frame < frames; ++frame) {
      const t = -0.25 + (1.5 * frame) / Math.max(frames - 1, 1);
      const weights = paints.map((_, paint) => (paint === 0 ? 1 - t : paint === 1 ? t : 0));
      const started = performance.now();
      setWeights(weights);
      draw();
      finish(gl);
      times.push(performance.now() - started);
      realiseTimes.push(state.lastRealiseMs);
    }
    const median = (values) => values.slice().sort((a, b) => a - b)[Math.floor(values.length / 2)];
    return {
      frames,
      median_frame_ms: median(times),
      fps: 1000 / median(times),
      median_realise_ms: median(realiseTimes),
      width: canvas.width,
      height: canvas.height,
      renderer: rendererName(gl),
    };
  },
};
status.textContent = "";
