// teflow view — the page. Reads manifest.json and the per-frame binaries of a folder written by
// `teflow view` (framework/include/teflow/run/view_export.hpp has the layout), draws one view per
// flow (ground truth, then each prediction) side by side with one shared camera, and colours the
// points by flow (the Middlebury wheel of the BEV images), speed, end-point error, labels or height.
// Hover a point for its values; click a clustered point for its TeFlow candidates and votes.
// window.teflowViewer is the page's API for the browser test (viewer/test/browser_test.mjs).
import * as THREE from 'three';
import { OrbitControls } from './three/OrbitControls.js';

THREE.ColorManagement.enabled = false;  // colours are written as they are drawn (pixel = colour)

const $ = (id) => document.getElementById(id);
const state = {
  manifest: null, frame: 0, color: 'flow', maxFlow: 1, maxError: 0.5, pointSize: 2,
  vectors: false, world: false, playing: false, selected: null, shown: [],
};
const cache = new Map();  // frame position -> Promise of its arrays

// ---------------------------------------------------------------- colours
let wheel = [];
// The flow wheel of teflow/viz/flow_colors.cpp: hue from the direction of (u, v), white at zero,
// full colour at `radius`, darkened (x 0.75) beyond it. Returns [r, g, b] in 0..255 (integers, as
// the C++ uint8 cast truncates).
function flowColorInto(u, v, radius, out, o) {
  const n = wheel.length;
  const r = Math.hypot(u, v) / Math.max(radius, 1e-9);
  const angle = Math.atan2(-v, -u) / Math.PI;
  const fk = (angle + 1) / 2 * (n - 1);
  const k0 = Math.floor(fk) % n, k1 = (k0 + 1) % n, f = fk - Math.floor(fk);
  const a = wheel[k0], b = wheel[k1];
  for (let c = 0; c < 3; ++c) {
    let col = ((1 - f) * a[c] + f * b[c]) / 255;
    col = r <= 1 ? 1 - r * (1 - col) : col * 0.75;
    out[o + c] = Math.trunc(Math.min(1, Math.max(0, col)) * 255);
  }
}
function flowColor(u, v, radius) {
  const out = [0, 0, 0];
  flowColorInto(u, v, radius, out, 0);
  return out;
}
// A dark-to-bright ramp (black, purple, red, orange, yellow, white) for speed and error, x in 0..1.
const HOT = [[0, 0, 0], [87, 16, 110], [188, 55, 84], [249, 142, 9], [252, 255, 164]];
function hotInto(x, out, o) {
  const t = Math.min(1, Math.max(0, x)) * (HOT.length - 1);
  const i = Math.min(HOT.length - 2, Math.floor(t)), f = t - i;
  for (let c = 0; c < 3; ++c) out[o + c] = Math.round(HOT[i][c] * (1 - f) + HOT[i + 1][c] * f);
}
function hot(x) {
  const out = [0, 0, 0];
  hotInto(x, out, 0);
  return out;
}
function idColor(id) {  // a stable colour per label id; 0 = none
  if (id <= 0) return [90, 90, 90];
  let h = (id * 2654435761) >>> 0;
  return [80 + (h & 127), 80 + ((h >>> 8) & 127), 80 + ((h >>> 16) & 127)];
}
const CLASS_COLORS = [[120, 120, 120], [230, 60, 60], [240, 170, 40], [60, 160, 255], [170, 90, 240]];
const CLASS_IGNORED = [70, 70, 70];
const GREY = [110, 110, 110];
const GROUND = [150, 110, 70], NOT_GROUND = [90, 160, 230], DYNAMIC = [240, 60, 50], STATIC = [100, 100, 100];

// ---------------------------------------------------------------- data
async function fetchArray(url, Type) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: HTTP ${response.status}`);
  return new Type(await response.arrayBuffer());
}
const TYPES = { points: Float32Array, flow: Float32Array, ground: Uint8Array, valid: Uint8Array,
  dynamic: Uint8Array, cluster: Int16Array, instance: Int16Array, class: Uint8Array };
function loadFrame(position) {
  if (cache.has(position)) return cache.get(position);
  const entry = state.manifest.frames[position];
  const promise = (async () => {
    const data = { entry };
    await Promise.all(Object.entries(entry.files).map(async ([what, file]) => {
      if (what === 'votes') {
        const response = await fetch(file);
        if (!response.ok) throw new Error(`${file}: HTTP ${response.status}`);
        data.votes = await response.json();
      } else {
        data[what] = await fetchArray(file, TYPES[what] || Float32Array);
      }
    }));
    return data;
  })();
  cache.set(position, promise);
  if (cache.size > 12) {  // keep the neighbourhood of the current frame
    for (const key of cache.keys()) if (Math.abs(key - position) > 4) cache.delete(key);
  }
  return promise;
}

// ---------------------------------------------------------------- scene
const canvas = $('canvas');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setScissorTest(true);
const camera = new THREE.PerspectiveCamera(55, 1, 0.1, 2000);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, canvas);
controls.addEventListener('change', () => requestRender());
let views = [];  // {name, flowKey, scene, points, lines, geometry}
let current = null;  // the current frame's data

function makeViews() {
  views = state.manifest.views.map((v) => {
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0x15171a);
    const geometry = new THREE.BufferGeometry();
    const points = new THREE.Points(geometry, new THREE.PointsMaterial({
      size: state.pointSize, sizeAttenuation: false, vertexColors: true }));
    points.matrixAutoUpdate = false;
    const lineGeometry = new THREE.BufferGeometry();
    const lines = new THREE.LineSegments(lineGeometry, new THREE.LineBasicMaterial({ vertexColors: true }));
    lines.matrixAutoUpdate = false;
    const votes = new THREE.Group();
    votes.matrixAutoUpdate = false;
    scene.add(points, lines, votes);
    return { name: v.name, flowKey: v.flow, scene, points, geometry, lines, lineGeometry, votes };
  });
  state.shown = views.map(() => true);
  const toggles = $('view-toggles');
  toggles.innerHTML = '';
  views.forEach((v, i) => {
    const label = document.createElement('label');
    label.innerHTML = `<input type="checkbox" checked> ${v.name}`;
    label.querySelector('input').addEventListener('change', (e) => {
      state.shown[i] = e.target.checked; layoutTitles(); requestRender();
    });
    toggles.appendChild(label);
  });
}

function shownViews() { return views.filter((_, i) => state.shown[i]); }

// The viewport of the k-th shown view in CSS pixels of the canvas: {x, y (from the top), w, h}.
function viewport(k) {
  const n = Math.max(1, shownViews().length);
  const w = canvas.clientWidth / n;
  return { x: Math.round(k * w), y: 0, w: Math.round((k + 1) * w) - Math.round(k * w), h: canvas.clientHeight };
}

function layoutTitles() {
  const titles = $('view-titles');
  titles.innerHTML = '';
  for (const v of shownViews()) {
    const div = document.createElement('div');
    const has = current && current[v.flowKey];
    div.textContent = v.name + (has ? '' : ' (no flow for this frame)');
    titles.appendChild(div);
  }
}

// Per-point colours of one view for the current frame and colour mode, [N * 3] uint8.
function colorsOf(view, data) {
  const n = data.entry.points;
  const out = new Uint8Array(n * 3);
  const flow = data[view.flowKey], truth = data.flow;
  const set = (o, c) => { out[o] = c[0]; out[o + 1] = c[1]; out[o + 2] = c[2]; };
  let mode = state.color;
  if (mode === 'error' && view.flowKey === 'flow') mode = 'flow';  // the truth's view keeps its flow colours
  const labels = { ground: data.ground, dynamic: data.dynamic, cluster: data.cluster, instance: data.instance, class: data.class }[mode];
  const needs = mode === 'flow' || mode === 'speed' ? flow : mode === 'error' ? flow && truth : mode === 'height' ? data.points : labels;
  if (!needs) { for (let i = 0; i < n; ++i) set(3 * i, GREY); return out; }
  for (let i = 0, o = 0; i < n; ++i, o += 3) {
    switch (mode) {
      case 'flow': flowColorInto(flow[o], flow[o + 1], state.maxFlow, out, o); break;
      case 'speed': hotInto(Math.hypot(flow[o], flow[o + 1], flow[o + 2]) / state.maxFlow, out, o); break;
      case 'error':
        if (data.valid && !data.valid[i]) set(o, GREY);
        else hotInto(Math.hypot(flow[o] - truth[o], flow[o + 1] - truth[o + 1], flow[o + 2] - truth[o + 2]) / state.maxError, out, o);
        break;
      case 'ground': set(o, labels[i] ? GROUND : NOT_GROUND); break;
      case 'dynamic': set(o, labels[i] ? DYNAMIC : STATIC); break;
      case 'cluster': case 'instance': set(o, idColor(labels[i])); break;
      case 'class': set(o, labels[i] === 255 ? CLASS_IGNORED : CLASS_COLORS[labels[i]] || GREY); break;
      case 'height': hotInto((data.points[o + 2] + 2) / 6, out, o); break;
    }
  }
  return out;
}

// Flow vectors of the moving points (at most ~4000, evenly subsampled).
function vectorsOf(view, data) {
  const flow = data[view.flowKey];
  if (!state.vectors || !flow) return null;
  const n = data.entry.points, moving = [];
  for (let i = 0; i < n; ++i) {
    if (Math.hypot(flow[3 * i], flow[3 * i + 1], flow[3 * i + 2]) > 0.05 && !(data.ground && data.ground[i])) moving.push(i);
  }
  const step = Math.max(1, Math.ceil(moving.length / 4000));
  const chosen = moving.filter((_, k) => k % step === 0);
  const positions = new Float32Array(chosen.length * 6), colors = new Uint8Array(chosen.length * 6);
  chosen.forEach((i, k) => {
    for (let c = 0; c < 3; ++c) {
      positions[6 * k + c] = data.points[3 * i + c];
      positions[6 * k + 3 + c] = data.points[3 * i + c] + flow[3 * i + c];
    }
    const col = flowColor(flow[3 * i], flow[3 * i + 1], state.maxFlow);
    colors.set(col, 6 * k); colors.set(col, 6 * k + 3);
  });
  return { positions, colors };
}

function poseMatrix(entry) {
  const m = new THREE.Matrix4();
  if (state.world) m.set(...entry.pose); else m.identity();
  return m;
}

function applyFrame() {
  const data = current;
  const position = new THREE.BufferAttribute(data.points, 3);
  const matrix = poseMatrix(data.entry);
  let sphere = null;  // one bounding sphere for the views' shared positions
  for (const v of views) {
    v.geometry.setAttribute('position', position);
    v.geometry.setAttribute('color', new THREE.BufferAttribute(colorsOf(v, data), 3, true));
    v.geometry.setDrawRange(0, data.entry.points);
    if (!sphere) { v.geometry.computeBoundingSphere(); sphere = v.geometry.boundingSphere; } else v.geometry.boundingSphere = sphere;
    v.points.material.size = state.pointSize;
    v.points.matrix.copy(matrix);
    v.lines.matrix.copy(matrix);
    v.votes.matrix.copy(matrix);
    const vec = vectorsOf(v, data);
    v.lines.visible = !!vec;
    if (vec) {
      v.lineGeometry.setAttribute('position', new THREE.BufferAttribute(vec.positions, 3));
      v.lineGeometry.setAttribute('color', new THREE.BufferAttribute(vec.colors, 3, true));
      v.lineGeometry.computeBoundingSphere();
    }
  }
  drawVotes();
  drawLegend();
  layoutTitles();
  const e = data.entry;
  $('frame-label').textContent = `frame ${e.index} (${e.key}) · ${e.points} points` +
    (data.votes ? ' · votes' : '');
  requestRender();
}

async function setFrame(position) {
  const frames = state.manifest.frames;
  position = Math.max(0, Math.min(frames.length - 1, position));
  state.frame = position;
  $('frame').value = position;
  current = await loadFrame(position);
  if (state.frame !== position) return;  // a later request won
  if (state.selected && state.selected.frame !== frames[position].index) clearSelection();
  applyFrame();
  for (const d of [1, -1, 2]) if (position + d >= 0 && position + d < frames.length) loadFrame(position + d);
}

// ---------------------------------------------------------------- drawing
let renderQueued = false, dirty = false;  // a draw asked for; the drawing is out of date
function requestRender() {
  dirty = true;
  if (renderQueued) return;
  renderQueued = true;
  requestAnimationFrame(() => { renderQueued = false; if (dirty) render(); });
}
function render() {
  dirty = false;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (canvas.width !== Math.floor(w * renderer.getPixelRatio()) || canvas.height !== Math.floor(h * renderer.getPixelRatio())) {
    renderer.setSize(w, h, false);
  }
  const shown = shownViews();
  shown.forEach((v, k) => {
    const vp = viewport(k);
    const y = h - vp.y - vp.h;  // WebGL's origin is bottom-left
    renderer.setViewport(vp.x, y, vp.w, vp.h);
    renderer.setScissor(vp.x, y, vp.w, vp.h);
    camera.aspect = vp.w / Math.max(1, vp.h);
    camera.updateProjectionMatrix();
    renderer.render(v.scene, camera);
  });
}

function drawLegend() {
  const ctx = $('legend-canvas').getContext('2d');
  ctx.clearRect(0, 0, 180, 120);
  const text = $('legend-text');
  const mode = state.color;
  if (mode === 'flow' || (mode === 'error' && views.length === 1)) {
    const r = 50, image = ctx.createImageData(2 * r + 1, 2 * r + 1);
    for (let dy = -r; dy <= r; ++dy) for (let dx = -r; dx <= r; ++dx) {
      if (dx * dx + dy * dy > r * r) continue;
      const c = flowColor(state.maxFlow * dx / r, -state.maxFlow * dy / r, state.maxFlow);
      const o = 4 * ((dy + r) * (2 * r + 1) + dx + r);
      image.data.set([c[0], c[1], c[2], 255], o);
    }
    ctx.putImageData(image, 4, 4);
    text.textContent = `flow direction and length, radius ${state.maxFlow} m/frame (x right, y up; residual flow: ego motion removed)`;
  } else if (mode === 'speed' || mode === 'error' || mode === 'height') {
    for (let x = 0; x < 170; ++x) {
      const c = hot(x / 169);
      ctx.fillStyle = `rgb(${c[0]},${c[1]},${c[2]})`;
      ctx.fillRect(5 + x, 10, 1, 24);
    }
    const top = mode === 'speed' ? `${state.maxFlow} m/frame` : mode === 'error' ? `${state.maxError} m` : '4 m';
    const bottom = mode === 'height' ? '−2 m' : '0';
    ctx.fillStyle = '#ddd'; ctx.font = '12px sans-serif';
    ctx.fillText(bottom, 5, 50); ctx.fillText(top, 175 - ctx.measureText(top).width, 50);
    text.textContent = mode === 'speed' ? '|residual flow|' : mode === 'error'
      ? 'end-point error against the ground truth (grey: no valid truth; the truth\'s view shows its flow)'
      : 'height above the sensor';
  } else if (mode === 'class' || mode === 'ground' || mode === 'dynamic') {
    const items = mode === 'class'
      ? state.manifest.classes.map((name, k) => [name, CLASS_COLORS[k]]).concat([['ignored', CLASS_IGNORED]])
      : mode === 'ground' ? [['ground', GROUND], ['not ground', NOT_GROUND]]
        : [['dynamic', DYNAMIC], ['static', STATIC]];
    items.forEach(([name, c], k) => {
      ctx.fillStyle = `rgb(${c[0]},${c[1]},${c[2]})`; ctx.fillRect(5, 6 + 17 * k, 12, 12);
      ctx.fillStyle = '#ddd'; ctx.font = '12px sans-serif'; ctx.fillText(name, 22, 16 + 17 * k);
    });
    text.textContent = '';
  } else {
    text.textContent = mode === 'cluster' ? 'one colour per cluster (grey: none); click one for its votes'
      : 'one colour per ground-truth object (grey: none)';
  }
}

// ---------------------------------------------------------------- picking
const raycaster = new THREE.Raycaster();
raycaster.params.Points.threshold = 0.25;
// The view under CSS pixel (x, y) of the canvas and the nearest point there: {view, k, index} or null.
function pick(x, y) {
  const shown = shownViews();
  for (let k = 0; k < shown.length; ++k) {
    const vp = viewport(k);
    if (x < vp.x || x >= vp.x + vp.w) continue;
    camera.aspect = vp.w / Math.max(1, vp.h);
    camera.updateProjectionMatrix();
    raycaster.setFromCamera(new THREE.Vector2((x - vp.x) / vp.w * 2 - 1, -(y - vp.y) / vp.h * 2 + 1), camera);
    const hits = raycaster.intersectObject(shown[k].points);
    if (!hits.length) return null;
    hits.sort((a, b) => a.distanceToRay - b.distanceToRay || a.distance - b.distance);
    return { view: shown[k], k, index: hits[0].index };
  }
  return null;
}
const fmt = (x) => (Math.abs(x) < 5e-4 ? 0 : x).toFixed(3);
const vec3 = (a, i) => `(${fmt(a[3 * i])}, ${fmt(a[3 * i + 1])}, ${fmt(a[3 * i + 2])})`;
function describe(view, i) {
  const d = current, lines = [`point ${i}   at ${vec3(d.points, i)} m`];
  if (d.flow) lines.push(`truth flow ${vec3(d.flow, i)}  |${fmt(Math.hypot(d.flow[3 * i], d.flow[3 * i + 1], d.flow[3 * i + 2]))}|`);
  views.slice(1).forEach((v) => {
    const f = d[v.flowKey];
    if (!f) return;
    let line = `${v.name} ${vec3(f, i)}`;
    if (d.flow) line += `  error ${fmt(Math.hypot(f[3 * i] - d.flow[3 * i], f[3 * i + 1] - d.flow[3 * i + 1], f[3 * i + 2] - d.flow[3 * i + 2]))}`;
    lines.push(line);
  });
  const labels = [];
  if (d.ground) labels.push(d.ground[i] ? 'ground' : 'not ground');
  if (d.valid) labels.push(d.valid[i] ? 'valid' : 'not valid');
  if (d.dynamic) labels.push(d.dynamic[i] ? 'dynamic' : 'static');
  if (d.cluster) labels.push(`cluster ${d.cluster[i]}`);
  if (d.instance) labels.push(`instance ${d.instance[i]}`);
  if (d.class) labels.push(d.class[i] === 255 ? 'class ignored' : `class ${state.manifest.classes[d.class[i]]}`);
  lines.push(labels.join(' · '));
  return lines.join('\n');
}
canvas.addEventListener('pointermove', (e) => {
  const tip = $('tooltip');
  if (!current || e.buttons) { tip.hidden = true; return; }
  const hit = pick(e.offsetX, e.offsetY);
  if (!hit) { tip.hidden = true; return; }
  tip.textContent = describe(hit.view, hit.index);
  tip.style.left = `${e.offsetX + 14}px`; tip.style.top = `${e.offsetY + 14}px`;
  tip.hidden = false;
});
canvas.addEventListener('pointerleave', () => { $('tooltip').hidden = true; });
let downAt = null;
canvas.addEventListener('pointerdown', (e) => { downAt = [e.offsetX, e.offsetY]; });
canvas.addEventListener('pointerup', (e) => {
  if (!downAt || Math.hypot(e.offsetX - downAt[0], e.offsetY - downAt[1]) > 3) return;  // a drag
  const hit = pick(e.offsetX, e.offsetY);
  if (hit) selectPoint(hit.index);
});

// ---------------------------------------------------------------- votes
function clearSelection() { state.selected = null; $('panel').hidden = true; drawVotes(); requestRender(); }
function selectPoint(i) {
  const d = current;
  const cluster = d.cluster ? d.cluster[i] : 0;
  const panel = $('panel');
  if (cluster <= 0) { clearSelection(); return; }
  const record = d.votes ? d.votes.clusters.find((c) => c.cluster === cluster && c.window === 0) : null;
  let centroid = [0, 0, 0], count = 0;
  for (let j = 0; j < d.entry.points; ++j) {
    if (d.cluster[j] !== cluster) continue;
    for (let c = 0; c < 3; ++c) centroid[c] += d.points[3 * j + c];
    ++count;
  }
  centroid = centroid.map((x) => x / count);
  state.selected = { frame: d.entry.index, cluster, record, centroid, points: count };
  const rows = [];
  let html = `<b>cluster ${cluster}</b> · frame ${d.entry.index} · ${count} points in the frame` +
    ` <button id="close-panel">close</button><br>`;
  if (!d.votes) {
    html += 'no votes for this frame (written with teflow view --votes, for frames with a window)';
  } else if (!record) {
    html += `the supervisor kept no record of this cluster (${d.votes.supervisor}: too few points in the window, or not dynamic)`;
  } else {
    html += `supervisor ${d.votes.supervisor} · ${record.points} points in the window · prediction: ${d.votes.prediction}<br>`;
    html += `mean prediction (${record.mean_prediction.map(fmt).join(', ')})<br>`;
    if (record.winner >= 0) {
      html += `<b>target (${record.target.map(fmt).join(', ')})</b> |${fmt(Math.hypot(...record.target))}| · winner #${record.winner}` +
        ` · mean error ${fmt(record.mean_error)} m<br>`;
    }
    if (record.note) html += `note: ${record.note}<br>`;
    html += '<table><tr><th>#</th><th>source</th><th>flow (m/frame)</th><th>weight</th><th>score</th><th>agrees</th></tr>';
    record.candidates.forEach((c, k) => {
      const source = c.source === 0 ? 'internal' : (c.source > 0 ? `t+${c.source}` : `t${c.source}`);
      const cls = (k === record.winner ? 'winner ' : '') + (c.agrees_with_winner ? 'agree' : '');
      html += `<tr class="${cls}"><td>${k}</td><td>${source}</td><td>(${c.flow.map(fmt).join(', ')})</td>` +
        `<td>${fmt(c.weight)}</td><td>${fmt(c.score)}</td><td>${c.agrees_with_winner ? 'yes' : ''}</td></tr>`;
      rows.push(c);
    });
    html += '</table><small>candidates drawn from the cluster centre: winner white, agreeing green, others red</small>';
  }
  panel.innerHTML = html;
  panel.hidden = false;
  $('close-panel').addEventListener('click', clearSelection);
  drawVotes();
  requestRender();
}
function drawVotes() {
  for (const v of views) {
    v.votes.clear();
    const s = state.selected;
    if (!s || !s.record) continue;
    const positions = [], colors = [];
    s.record.candidates.forEach((c, k) => {
      positions.push(...s.centroid, s.centroid[0] + c.flow[0], s.centroid[1] + c.flow[1], s.centroid[2] + c.flow[2]);
      const col = k === s.record.winner ? [1, 1, 1] : c.agrees_with_winner ? [0.3, 1, 0.3] : [1, 0.3, 0.3];
      colors.push(...col, ...col);
    });
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(positions, 3));
    g.setAttribute('color', new THREE.Float32BufferAttribute(colors, 3));
    v.votes.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors: true })));
  }
}

// ---------------------------------------------------------------- controls
let sceneRadius = 40;  // m: what the view from above frames (set from the first frame's points)
function fitRadius(points) {
  const radii = [];
  for (let i = 0; i < points.length; i += 3 * 17) radii.push(Math.hypot(points[i], points[i + 1]));
  radii.sort((a, b) => a - b);
  sceneRadius = Math.max(5, radii[Math.floor(0.9 * (radii.length - 1))] || 40);
}
function topDown() {
  const h = sceneRadius / Math.tan(THREE.MathUtils.degToRad(camera.fov / 2));
  camera.position.set(0, -0.01, h);
  controls.target.set(0, 0, 0);
  controls.update();
  requestRender();
}
function bindControls() {
  const frames = state.manifest.frames;
  $('frame').max = frames.length - 1;
  $('frame').addEventListener('input', (e) => setFrame(Number(e.target.value)));
  $('prev').addEventListener('click', () => setFrame(state.frame - 1));
  $('next').addEventListener('click', () => setFrame(state.frame + 1));
  $('play').addEventListener('click', () => setPlaying(!state.playing));
  $('color').addEventListener('change', (e) => { state.color = e.target.value; applyFrame(); });
  $('max-flow').value = state.maxFlow;
  $('max-error').value = state.maxError;
  const number = (id, key) => $(id).addEventListener('change', (e) => {
    const x = Number(e.target.value);
    if (x > 0) { state[key] = x; applyFrame(); }
  });
  number('max-flow', 'maxFlow'); number('max-error', 'maxError'); number('point-size', 'pointSize');
  $('vectors').addEventListener('change', (e) => { state.vectors = e.target.checked; applyFrame(); });
  $('world').addEventListener('change', (e) => { state.world = e.target.checked; applyFrame(); });
  $('top').addEventListener('click', topDown);
  $('shot').addEventListener('click', screenshot);
  window.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'INPUT' && e.target.type !== 'range' && e.target.type !== 'checkbox') return;
    if (e.key === 'ArrowRight') setFrame(state.frame + 1);
    else if (e.key === 'ArrowLeft') setFrame(state.frame - 1);
    else if (e.key === ' ') { setPlaying(!state.playing); e.preventDefault(); }
    else if (e.key === 't') topDown();
    else if (e.key === 'Escape') clearSelection();
  });
  window.addEventListener('resize', () => { layoutTitles(); requestRender(); });
}
let playTimer = null;
function setPlaying(on) {
  state.playing = on;
  $('play').textContent = on ? '❚❚' : '▶';
  clearInterval(playTimer);
  if (on) playTimer = setInterval(() => setFrame((state.frame + 1) % state.manifest.frames.length), 100);
}
function screenshot() {
  render();
  canvas.toBlob((blob) => {
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = `teflow-${state.manifest.scene}-frame${state.manifest.frames[state.frame].index}-${state.color}.png`;
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  });
}

// ---------------------------------------------------------------- start, and the test API
async function start() {
  const response = await fetch('manifest.json');
  if (!response.ok) throw new Error(`manifest.json: HTTP ${response.status}`);
  state.manifest = await response.json();
  wheel = state.manifest.wheel;
  state.maxFlow = state.manifest.max_flow;
  state.maxError = state.manifest.max_error;
  $('title').textContent = `teflow view · ${state.manifest.scene}`;
  document.title = `teflow view · ${state.manifest.scene}`;
  makeViews();
  bindControls();
  await setFrame(0);
  fitRadius(current.points);
  topDown();
  $('status').textContent = `${state.manifest.source} · labels: ${state.manifest.labels}`;
}

const ready = start();
ready.catch((e) => { $('status').textContent = `error: ${e.message}`; console.error(e); });
window.teflowViewer = {
  ready,
  state,
  flowColor: (u, v, r) => flowColor(u, v, r),
  setFrame: (position) => setFrame(position),
  setColor: (mode) => { state.color = mode; $('color').value = mode; applyFrame(); },
  setPointSize: (px) => { state.pointSize = px; applyFrame(); },
  topDown,
  // Points drawn in each shown view: [{name, count, visible}].
  drawn: () => shownViews().map((v) => ({ name: v.name, count: v.geometry.drawRange.count === Infinity
    ? v.geometry.getAttribute('position').count : Math.min(v.geometry.drawRange.count, v.geometry.getAttribute('position').count),
  visible: v.points.visible })),
  // A checksum of the current frame's positions (to see that scrubbing changed them).
  positionsSum: () => { let s = 0; for (let i = 0; i < current.points.length; i += 7) s += current.points[i]; return s; },
  // CSS pixel of point `index` of the k-th shown view, relative to the canvas.
  project: (k, index) => {
    const v = shownViews()[k], vp = viewport(k), p = new THREE.Vector3().fromArray(current.points, 3 * index);
    p.applyMatrix4(v.points.matrix);
    camera.aspect = vp.w / Math.max(1, vp.h); camera.updateProjectionMatrix();
    p.project(camera);
    return { x: vp.x + (p.x + 1) / 2 * vp.w, y: vp.y + (1 - p.y) / 2 * vp.h };
  },
  // RGBA of the canvas at CSS pixel (x, y) after a render.
  pixel: (x, y) => {
    render();
    const gl = renderer.getContext(), ratio = renderer.getPixelRatio(), out = new Uint8Array(4);
    gl.readPixels(Math.floor(x * ratio), Math.floor(canvas.height - 1 - y * ratio), 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, out);
    return Array.from(out);
  },
  // Renders `n` frames back to back; frames per second.
  measureFps: async (n) => {
    const gl = renderer.getContext(), px = new Uint8Array(4);
    const t0 = performance.now();
    for (let i = 0; i < n; ++i) { render(); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px); }
    return n / ((performance.now() - t0) / 1000);
  },
  // The canvas as a PNG data URL (what the screenshot button saves).
  canvasPng: () => { render(); return canvas.toDataURL('image/png'); },
  selected: () => state.selected,
  panelText: () => $('panel').innerText,
  current: () => current,
};
