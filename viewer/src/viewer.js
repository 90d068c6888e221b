// The anisoterrain 3D terrain viewer: reads the page's JSON data block, draws the DEM as a lit
// three.js surface in meters (z up), with a height legend, an exaggeration slider, an optional
// drape and an optional polar plot of H(theta). All text from the data goes through textContent.
import {
  AmbientLight,
  BufferAttribute,
  BufferGeometry,
  CanvasTexture,
  Color,
  DataTexture,
  DirectionalLight,
  Group,
  LinearFilter,
  LineBasicMaterial,
  LineSegments,
  Mesh,
  MeshLambertMaterial,
  PerspectiveCamera,
  RGBAFormat,
  Scene,
  SRGBColorSpace,
  Sprite,
  SpriteMaterial,
  Vector3,
  WebGLRenderer,
} from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";

const NODATA = 65535;

function el(tag, className, text) {
  const node = document.createElement(tag);
  if (className) node.className = className;
  if (text !== undefined && text !== null) node.textContent = String(text);
  return node;
}

function decodeBase64(text) {
  if (typeof Uint8Array.fromBase64 === "function") return Uint8Array.fromBase64(text);
  const binary = atob(text);
  const out = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; i++) out[i] = binary.charCodeAt(i);
  return out;
}

// Labels of evenly spaced ticks, with as many decimals as their step needs.
function tickLabel(value, values, unit) {
  const step = values.length > 1 ? Math.abs(values[1] - values[0]) : Math.abs(value) || 1;
  const digits = Math.max(0, Math.min(6, Math.ceil(-Math.log10(step) - 1e-9)));
  return `${value === 0 ? "0" : value.toFixed(digits)} ${unit}`;
}

function fmt(value, digits) {
  if (!Number.isFinite(value)) return "-";
  if (value === 0) return "0";
  const a = Math.abs(value);
  if (a !== 0 && (a >= 1e5 || a < 1e-3)) return value.toExponential(2);
  return value.toFixed(digits === undefined ? (a >= 100 ? 0 : a >= 10 ? 1 : 2) : digits);
}

// "Nice" tick values (1, 2, 5 times a power of ten) covering [lo, hi] with about n ticks.
function ticks(lo, hi, n) {
  const span = hi - lo;
  if (!(span > 0)) return [lo];
  const raw = span / n;
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

function textSprite(text, worldHeight) {
  const canvas = document.createElement("canvas");
  const ctx = canvas.getContext("2d");
  const px = 48;
  ctx.font = `${px}px sans-serif`;
  const w = Math.ceil(ctx.measureText(text).width) + 16;
  canvas.width = w;
  canvas.height = px + 16;
  ctx.font = `${px}px sans-serif`;
  ctx.fillStyle = "#e8e8e8";
  ctx.textBaseline = "middle";
  ctx.fillText(text, 8, canvas.height / 2);
  const texture = new CanvasTexture(canvas);
  texture.colorSpace = SRGBColorSpace;
  const sprite = new Sprite(new SpriteMaterial({ map: texture, depthTest: false, transparent: true }));
  sprite.scale.set((worldHeight * canvas.width) / canvas.height, worldHeight, 1);
  sprite.renderOrder = 10;
  return sprite;
}

function heightsOf(data) {
  const g = data.grid;
  const bytes = decodeBase64(data.heights.data);
  const q = new Uint16Array(bytes.buffer, bytes.byteOffset, g.cols * g.rows);
  return q;
}

function buildGeometry(data, q) {
  const g = data.grid;
  const { cols, rows } = g;
  const xs = g.x;
  const ys = g.y;
  const n = cols * rows;
  const scale = data.heights.scale;
  const cx = xs[cols - 1] / 2;
  const cy = ys[rows - 1] / 2;
  const position = new Float32Array(3 * n);
  const normal = new Float32Array(3 * n);
  const z = new Float32Array(n); // height above the DEM's minimum, in meters
  for (let i = 0; i < n; i++) z[i] = q[i] === NODATA ? 0 : q[i] * scale;
  for (let r = 0; r < rows; r++) {
    const y = ys[r] - cy;
    for (let c = 0; c < cols; c++) {
      const i = r * cols + c;
      position[3 * i] = xs[c] - cx;
      position[3 * i + 1] = y;
      position[3 * i + 2] = z[i];
    }
  }
  // Normals by central differences on the grid: n = (-dz/dx, -dz/dy, 1), normalised.
  const valid = (i) => q[i] !== NODATA;
  for (let r = 0; r < rows; r++) {
    for (let c = 0; c < cols; c++) {
      const i = r * cols + c;
      const c0 = c > 0 && valid(i - 1) ? c - 1 : c;
      const c1 = c < cols - 1 && valid(i + 1) ? c + 1 : c;
      const r0 = r > 0 && valid(i - cols) ? r - 1 : r;
      const r1 = r < rows - 1 && valid(i + cols) ? r + 1 : r;
      const gx = c1 > c0 ? (z[r * cols + c1] - z[r * cols + c0]) / (xs[c1] - xs[c0]) : 0;
      const gy = r1 > r0 ? (z[r1 * cols + c] - z[r0 * cols + c]) / (ys[r1] - ys[r0]) : 0;
      const len = Math.hypot(gx, gy, 1);
      normal[3 * i] = -gx / len;
      normal[3 * i + 1] = -gy / len;
      normal[3 * i + 2] = 1 / len;
    }
  }
  // Two triangles per grid cell, counter-clockwise seen from above; none touches a missing height.
  const cells = (cols - 1) * (rows - 1);
  const index = n > 65535 ? new Uint32Array(6 * cells) : new Uint16Array(6 * cells);
  let k = 0;
  for (let r = 0; r < rows - 1; r++) {
    for (let c = 0; c < cols - 1; c++) {
      const a = r * cols + c;
      const b = a + 1;
      const d = a + cols;
      const e = d + 1;
      if (valid(a) && valid(b) && valid(e)) {
        index[k++] = a;
        index[k++] = b;
        index[k++] = e;
      }
      if (valid(a) && valid(e) && valid(d)) {
        index[k++] = a;
        index[k++] = e;
        index[k++] = d;
      }
    }
  }
  const geometry = new BufferGeometry();
  geometry.setAttribute("position", new BufferAttribute(position, 3));
  geometry.setAttribute("normal", new BufferAttribute(normal, 3));
  geometry.setIndex(new BufferAttribute(index.subarray(0, k), 1));
  return { geometry, extent: { width: xs[cols - 1], depth: ys[rows - 1] } };
}

function colormapLUT(data) {
  const bytes = decodeBase64(data.colormap.colors);
  const count = bytes.length / 3;
  const linear = new Float32Array(bytes.length);
  const color = new Color();
  for (let i = 0; i < count; i++) {
    color.setRGB(bytes[3 * i] / 255, bytes[3 * i + 1] / 255, bytes[3 * i + 2] / 255, SRGBColorSpace);
    linear[3 * i] = color.r;
    linear[3 * i + 1] = color.g;
    linear[3 * i + 2] = color.b;
  }
  return { bytes, linear, count };
}

function heightColors(q, lut) {
  const n = q.length;
  const out = new Float32Array(3 * n);
  const top = lut.count - 1;
  for (let i = 0; i < n; i++) {
    const j = q[i] === NODATA ? 0 : Math.min(top, Math.round((q[i] / (NODATA - 1)) * top));
    out[3 * i] = lut.linear[3 * j];
    out[3 * i + 1] = lut.linear[3 * j + 1];
    out[3 * i + 2] = lut.linear[3 * j + 2];
  }
  return out;
}

function drapeTexture(data) {
  const g = data.grid;
  const d = data.drape;
  const src = decodeBase64(d.data);
  const n = g.cols * g.rows;
  const rgba = new Uint8Array(4 * n);
  for (let i = 0; i < n; i++) {
    for (let ch = 0; ch < 3; ch++) rgba[4 * i + ch] = d.channels === 1 ? src[i] : src[3 * i + ch];
    rgba[4 * i + 3] = 255;
  }
  const texture = new DataTexture(rgba, g.cols, g.rows, RGBAFormat);
  texture.colorSpace = SRGBColorSpace;
  texture.magFilter = LinearFilter;
  texture.minFilter = LinearFilter;
  texture.generateMipmaps = false;
  texture.needsUpdate = true;
  return texture;
}

function gridUV(g) {
  const uv = new Float32Array(2 * g.cols * g.rows);
  for (let r = 0; r < g.rows; r++) {
    for (let c = 0; c < g.cols; c++) {
      const i = r * g.cols + c;
      uv[2 * i] = (c + 0.5) / g.cols; // texel centres on the nodes
      uv[2 * i + 1] = (r + 0.5) / g.rows;
    }
  }
  return uv;
}

function rampCanvas(bytes, count, vertical) {
  const canvas = document.createElement("canvas");
  canvas.width = vertical ? 1 : count;
  canvas.height = vertical ? count : 1;
  const ctx = canvas.getContext("2d");
  const img = ctx.createImageData(canvas.width, canvas.height);
  for (let i = 0; i < count; i++) {
    const j = vertical ? count - 1 - i : i; // vertical ramps run upwards
    img.data[4 * i] = bytes[3 * j];
    img.data[4 * i + 1] = bytes[3 * j + 1];
    img.data[4 * i + 2] = bytes[3 * j + 2];
    img.data[4 * i + 3] = 255;
  }
  ctx.putImageData(img, 0, 0);
  return canvas;
}

function legendRamp(title, bytes, count, low, high, unit) {
  const box = el("div", "legend");
  box.appendChild(el("div", "legend-title", title));
  const row = el("div", "legend-row");
  const bar = rampCanvas(bytes, count, true);
  bar.className = "legend-bar";
  row.appendChild(bar);
  const labels = el("div", "legend-labels");
  const values = ticks(low, high, 5);
  for (const v of values.slice().reverse()) {
    const label = el("div", "legend-label", tickLabel(v, values, unit));
    label.style.top = `${high > low ? (100 * (high - v)) / (high - low) : 50}%`;
    labels.appendChild(label);
  }
  row.appendChild(labels);
  box.appendChild(row);
  return box;
}

function legendClasses(title, classes) {
  const box = el("div", "legend");
  box.appendChild(el("div", "legend-title", title));
  for (const item of classes) {
    const row = el("div", "legend-class");
    const swatch = el("span", "swatch");
    swatch.style.background = `rgb(${item.color.map((v) => Math.round(v)).join(",")})`;
    row.appendChild(swatch);
    row.appendChild(el("span", null, item.label));
    box.appendChild(row);
  }
  return box;
}

function polarPlot(series, label, V) {
  const size = 290;
  const box = el("div", "polar");
  box.appendChild(el("div", "legend-title", label));
  const canvas = document.createElement("canvas");
  const dpr = Math.min(2, window.devicePixelRatio || 1);
  canvas.width = size * dpr;
  canvas.height = size * dpr;
  canvas.style.width = `${size}px`;
  canvas.style.height = `${size}px`;
  const ctx = canvas.getContext("2d");
  ctx.scale(dpr, dpr);
  const cx = size / 2;
  const cy = size / 2;
  const R = size / 2 - 30;
  let vmax = 0;
  for (const s of series) for (const v of s.values) if (Number.isFinite(v)) vmax = Math.max(vmax, v);
  const rTicks = ticks(0, vmax > 0 ? vmax : 1, 4).filter((v) => v > 0);
  const rmax = Math.max(vmax, rTicks[rTicks.length - 1] || 1);
  ctx.strokeStyle = "#555";
  ctx.fillStyle = "#bbb";
  ctx.font = "11px sans-serif";
  ctx.lineWidth = 1;
  for (const t of rTicks) {
    ctx.beginPath();
    ctx.arc(cx, cy, (R * t) / rmax, 0, 2 * Math.PI);
    ctx.stroke();
    ctx.fillText(fmt(t), cx + 3, cy - (R * t) / rmax - 2);
  }
  for (let a = 0; a < 360; a += 30) {
    const t = (a * Math.PI) / 180;
    ctx.beginPath();
    ctx.moveTo(cx, cy);
    ctx.lineTo(cx + R * Math.cos(t), cy - R * Math.sin(t));
    ctx.stroke();
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    ctx.fillText(`${a}\u00b0`, cx + (R + 16) * Math.cos(t), cy - (R + 16) * Math.sin(t));
  }
  ctx.textAlign = "left";
  ctx.textBaseline = "alphabetic";
  for (const s of series) {
    ctx.strokeStyle = s.color;
    ctx.lineWidth = 2;
    ctx.beginPath();
    let started = false;
    const n = s.azimuth.length;
    for (let k = 0; k <= n; k++) {
      const v = s.values[k % n];
      const t = (s.azimuth[k % n] * Math.PI) / 180;
      if (!Number.isFinite(v)) {
        started = false;
        continue;
      }
      const x = cx + ((R * v) / rmax) * Math.cos(t);
      const y = cy - ((R * v) / rmax) * Math.sin(t);
      if (started) ctx.lineTo(x, y);
      else ctx.moveTo(x, y);
      started = true;
    }
    ctx.stroke();
  }
  box.appendChild(canvas);
  const keys = el("div", "polar-keys");
  for (const s of series) {
    const row = el("div", "legend-class");
    const swatch = el("span", "swatch");
    swatch.style.background = s.color;
    row.appendChild(swatch);
    row.appendChild(el("span", null, s.label));
    keys.appendChild(row);
  }
  if (Number.isFinite(V)) keys.appendChild(el("div", null, `V = ${V.toFixed(3)} (eq 18)`));
  box.appendChild(keys);
  return box;
}

const SVG = "http://www.w3.org/2000/svg";

function compass() {
  // A north arrow over the terrain that turns with the camera (render() sets its angle).
  const box = el("div", "compass");
  box.title = "north";
  const svg = document.createElementNS(SVG, "svg");
  svg.setAttribute("viewBox", "-24 -24 48 48");
  const needle = document.createElementNS(SVG, "g");
  const arrow = document.createElementNS(SVG, "polygon");
  arrow.setAttribute("points", "0,-19 7,2 0,-3 -7,2");
  arrow.setAttribute("fill", "#ffffff");
  arrow.setAttribute("stroke", "#000000");
  const label = document.createElementNS(SVG, "text");
  label.setAttribute("x", "0");
  label.setAttribute("y", "16");
  label.setAttribute("text-anchor", "middle");
  label.setAttribute("fill", "#ffffff");
  label.setAttribute("font-size", "13");
  label.setAttribute("font-weight", "bold");
  label.textContent = "N";
  needle.appendChild(arrow);
  needle.appendChild(label);
  svg.appendChild(needle);
  box.appendChild(svg);
  return { box, needle };
}

function showError(root, message) {
  const box = el("div", "error", message);
  root.appendChild(box);
}

export function start(root, data) {
  const t0 = performance.now();
  const state = { startMs: t0, builtMs: null, frames: 0, firstFrameMs: null, exaggeration: data.exaggeration, drape: false };
  window.anisoterrainViewer = state;
  document.title = data.title;

  const panel = el("div", "panel");
  const view = el("div", "view");
  root.appendChild(panel);
  root.appendChild(view);
  panel.appendChild(el("h1", "title", data.title));
  for (const line of data.lines) panel.appendChild(el("div", "line", line));

  const q = heightsOf(data);
  const lut = colormapLUT(data);
  const h = data.heights;
  panel.appendChild(legendRamp(`height (${data.colormap.name})`, lut.bytes, lut.count, h.min, h.max, "m"));

  const controlsBox = el("div", "controls");
  const exLabel = el("label", null, "vertical exaggeration ");
  const slider = document.createElement("input");
  slider.type = "range";
  slider.min = "0.1";
  slider.max = String(Math.max(10, data.exaggeration));
  slider.step = "0.1";
  slider.value = String(data.exaggeration);
  slider.id = "exaggeration";
  const exValue = el("span", "value", `${data.exaggeration.toFixed(1)}\u00d7`);
  exLabel.appendChild(slider);
  exLabel.appendChild(exValue);
  controlsBox.appendChild(exLabel);
  let drapeBox = null;
  if (data.drape) {
    const label = el("label", null, "");
    drapeBox = document.createElement("input");
    drapeBox.type = "checkbox";
    drapeBox.id = "drape";
    drapeBox.checked = true;
    label.appendChild(drapeBox);
    label.appendChild(el("span", null, ` drape: ${data.drape.label}`));
    controlsBox.appendChild(label);
  }
  const reset = el("button", null, "reset view");
  reset.type = "button";
  controlsBox.appendChild(reset);
  panel.appendChild(controlsBox);
  if (data.drape && data.drape.legend) {
    const lg = data.drape.legend;
    if (lg.kind === "classes") panel.appendChild(legendClasses(data.drape.label, lg.classes));
    else if (lg.kind === "ramp") {
      const grey = new Uint8Array(3 * 256);
      for (let i = 0; i < 256; i++) grey[3 * i] = grey[3 * i + 1] = grey[3 * i + 2] = i;
      panel.appendChild(legendRamp(data.drape.label, grey, 256, lg.low, lg.high, lg.unit));
    }
  }
  panel.appendChild(el("div", "note", data.resolution));
  panel.appendChild(el("div", "note", "drag: orbit \u00b7 right-drag or shift-drag: pan \u00b7 wheel or pinch: zoom"));

  if (data.analysis) {
    const a = data.analysis;
    const series = [{ azimuth: a.azimuth, values: a.hurst, label: "H(\u03b8) measured", color: "#ffb000" }];
    panel.appendChild(polarPlot(series, a.label, a.V));
    if (a.beta) {
      panel.appendChild(polarPlot([{ azimuth: a.azimuth, values: a.beta, label: "\u03b2(\u03b8)", color: "#4fc3f7" }], "\u03b2(\u03b8)", NaN));
    }
  }

  let renderer;
  try {
    renderer = new WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  } catch (err) {
    showError(view, `This page needs WebGL to draw the terrain: ${err.message}`);
    state.error = String(err.message);
    return state;
  }
  renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
  renderer.setClearColor(0x1b1e23, 1);
  view.appendChild(renderer.domElement);
  const north = compass();
  view.appendChild(north.box);

  const { geometry, extent } = buildGeometry(data, q);
  const colors = heightColors(q, lut);
  geometry.setAttribute("color", new BufferAttribute(colors, 3));
  const heightMaterial = new MeshLambertMaterial({ vertexColors: true });
  let drapeMaterial = null;
  if (data.drape) {
    geometry.setAttribute("uv", new BufferAttribute(gridUV(data.grid), 2));
    drapeMaterial = new MeshLambertMaterial({ map: drapeTexture(data) });
  }
  const mesh = new Mesh(geometry, drapeMaterial || heightMaterial);
  state.drape = Boolean(drapeMaterial);
  mesh.scale.z = data.exaggeration;

  const scene = new Scene();
  scene.add(mesh);
  scene.add(new AmbientLight(0xffffff, 0.6));
  const sun = new DirectionalLight(0xffffff, 3.0);
  // Light from azimuth 135 degrees (north-west of the scene), 40 degrees above the horizon.
  const sunUp = (40 * Math.PI) / 180;
  sun.position.set(-Math.SQRT1_2 * Math.cos(sunUp), Math.SQRT1_2 * Math.cos(sunUp), Math.sin(sunUp));
  scene.add(sun);

  const span = Math.max(extent.width, extent.depth, 1e-9);
  const relief = h.max - h.min;
  const axes = new Group();
  scene.add(axes);

  function buildAxes() {
    axes.clear();
    const ex = state.exaggeration;
    const w2 = extent.width / 2;
    const d2 = extent.depth / 2;
    const top = relief * ex;
    const label = span / 28;
    const tick = span / 60;
    const pts = [];
    const seg = (a, b) => pts.push(a[0], a[1], a[2], b[0], b[1], b[2]);
    seg([-w2, -d2, 0], [w2, -d2, 0]);
    seg([w2, -d2, 0], [w2, d2, 0]);
    seg([w2, d2, 0], [-w2, d2, 0]);
    seg([-w2, d2, 0], [-w2, -d2, 0]);
    const xt = ticks(0, extent.width, 5);
    for (const v of xt) {
      const x = v - w2;
      seg([x, -d2, 0], [x, -d2 - tick, 0]);
      const s = textSprite(tickLabel(v, xt, "m"), label);
      s.position.set(x, -d2 - 3 * tick, 0);
      axes.add(s);
    }
    const yt = ticks(0, extent.depth, 5);
    for (const v of yt) {
      const y = v - d2;
      seg([w2, y, 0], [w2 + tick, y, 0]);
      const s = textSprite(tickLabel(v, yt, "m"), label);
      s.center.set(0, 0.5);
      s.position.set(w2 + 2 * tick, y, 0);
      axes.add(s);
    }
    if (relief > 0) {
      seg([-w2, -d2, 0], [-w2, -d2, top]);
      const zt = ticks(h.min, h.max, 4);
      for (const v of zt) {
        const zz = (v - h.min) * ex;
        seg([-w2, -d2, zz], [-w2 - tick, -d2, zz]);
        const s = textSprite(tickLabel(v, zt, "m"), label);
        s.center.set(1, 0.5);
        s.position.set(-w2 - 2 * tick, -d2, zz);
        axes.add(s);
      }
    }
    const geo = new BufferGeometry();
    geo.setAttribute("position", new BufferAttribute(new Float32Array(pts), 3));
    axes.add(new LineSegments(geo, new LineBasicMaterial({ color: 0x9aa0a6 })));
  }
  buildAxes();

  const camera = new PerspectiveCamera(40, 1, span / 1000, span * 20);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.screenSpacePanning = true;
  controls.maxPolarAngle = Math.PI * 0.495;

  function homeView() {
    // Frame the bounding sphere of the terrain (at the current exaggeration) in the field of view.
    const top = relief * state.exaggeration;
    const radius = 0.5 * Math.hypot(extent.width, extent.depth, top);
    const target = new Vector3(0, 0, top / 2);
    const half = (Math.min(camera.fov, camera.fov * camera.aspect) * Math.PI) / 360;
    const dist = (1.12 * radius) / Math.sin(half); // a margin for the axis labels
    const elev = (35 * Math.PI) / 180;
    const az = (-70 * Math.PI) / 180; // from the south-south-east, looking north-north-west
    camera.position.set(
      dist * Math.cos(elev) * Math.cos(az),
      dist * Math.cos(elev) * Math.sin(az),
      target.z + dist * Math.sin(elev),
    );
    camera.far = dist * 10;
    camera.updateProjectionMatrix();
    controls.target.copy(target);
    controls.update();
  }
  let pending = false;
  function turnCompass() {
    // Where the ground's north (+y) points on the screen at the orbit target, in degrees
    // clockwise from the screen's up: project a short northward step and measure it in pixels.
    camera.updateMatrixWorld(); // the camera may have moved since the last frame
    const a = controls.target.clone().project(camera);
    const b = controls.target.clone().add(new Vector3(0, span / 20, 0)).project(camera);
    const dx = (b.x - a.x) * view.clientWidth;
    const dy = (b.y - a.y) * view.clientHeight;
    state.northDeg = (Math.atan2(dx, dy) * 180) / Math.PI;
    north.needle.setAttribute("transform", `rotate(${state.northDeg.toFixed(2)})`);
  }
  function render() {
    pending = false;
    turnCompass();
    renderer.render(scene, camera);
    state.frames += 1;
    if (state.firstFrameMs === null) {
      // Reading one pixel waits until the frame is really drawn (WebGL queues its commands).
      const gl = renderer.getContext();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
      state.firstFrameMs = performance.now();
      document.documentElement.dataset.frame = "drawn";
    }
  }
  function requestRender() {
    if (!pending) {
      pending = true;
      requestAnimationFrame(render);
    }
  }
  function resize() {
    const w = Math.max(1, view.clientWidth);
    const hgt = Math.max(1, view.clientHeight);
    renderer.setSize(w, hgt);
    camera.aspect = w / hgt;
    camera.updateProjectionMatrix();
    requestRender();
  }
  window.addEventListener("resize", resize);
  controls.addEventListener("change", requestRender);
  slider.addEventListener("input", () => {
    state.exaggeration = Number(slider.value);
    exValue.textContent = `${state.exaggeration.toFixed(1)}\u00d7`;
    mesh.scale.z = state.exaggeration;
    buildAxes();
    requestRender();
  });
  if (drapeBox) {
    drapeBox.addEventListener("change", () => {
      state.drape = drapeBox.checked;
      mesh.material = drapeBox.checked ? drapeMaterial : heightMaterial;
      requestRender();
    });
  }
  reset.addEventListener("click", () => {
    homeView();
    requestRender();
  });
  resize();
  homeView();
  state.builtMs = performance.now();
  return state;
}

function main() {
  const root = document.getElementById("anisoterrain-root");
  const source = document.getElementById("anisoterrain-data");
  if (!root || !source) return;
  start(root, JSON.parse(source.textContent));
}

main();
