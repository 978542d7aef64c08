// SPDX-License-Identifier: MIT
// The replay page: a pose log in 3D (three.js), its controls and its timeline.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { LogError, frameIndex, readLog } from './log.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const LEG_NAMES = ['left fore', 'right fore', 'left hind', 'right hind'];
const SIGNAL_SHOWN_S = 1.2;  // a signal's banner stays this long after it
const BACKGROUND = 0xdde4ea;

// Touch code bits (docs/pose-log.md): the paw's colour says which sensor is touched.
function touchColour(code) {
  if (code & 4) return 0xd62728;  // fore on the obstacle
  if (code & 8) return 0x2ca02c;  // back on the obstacle
  if (code & 2) return 0xff7f0e;  // base on the obstacle
  if (code & 1) return 0x444444;  // base on the ground
  return 0xf4f4f4;
}

const state = {
  log: null, t: 0, playing: false, speed: 1, follow: params.get('follow') !== '0',
  lastTorso: null, bodies: [], paws: [], needsRender: true,
};

// ---- status: what a person reads, and what the browser test reads ---------
function setStatus(kind, text, data = {}) {
  const el = $('status');
  el.dataset.state = kind;
  for (const [k, v] of Object.entries(data)) el.dataset[k] = String(v);
  el.textContent = text;
  el.className = kind;
  const msg = $('message');
  if (kind === 'error' || data.warning) {
    msg.textContent = kind === 'error' ? text : data.warning;
    msg.className = kind === 'error' ? 'error' : 'warning';
    msg.hidden = false;
  } else {
    msg.hidden = true;
  }
}

// ---- three.js scene ---------------------------------------------------------
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setClearColor(BACKGROUND);
$('view').appendChild(renderer.domElement);
const scene = new THREE.Scene();
THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
const camera = new THREE.PerspectiveCamera(35, 1, 0.005, 50);
camera.up.set(0, 0, 1);
camera.position.set(0.12, -0.85, 0.26);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0.1, 0, 0.08);
controls.addEventListener('change', () => { state.needsRender = true; });
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(0.5, -1, 2);
scene.add(sun);

// The floor moves with the robot in whole metres, so its 5 cm grid stays put.
const floor = new THREE.Mesh(new THREE.PlaneGeometry(12, 12), new THREE.MeshLambertMaterial({ color: 0xc9c3b6 }));
floor.position.z = -0.0005;
scene.add(floor);
const grid = new THREE.GridHelper(12, 120, 0xb5afa2, 0xb5afa2);
grid.rotation.x = Math.PI / 2;
scene.add(grid);

const obstacle = new THREE.Mesh(new THREE.BoxGeometry(1, 1, 1), new THREE.MeshLambertMaterial({ color: 0x8b5a2b }));
scene.add(obstacle);
const rayGeometry = new THREE.BufferGeometry();
const rays = new THREE.LineSegments(rayGeometry, new THREE.LineBasicMaterial({ vertexColors: true }));
scene.add(rays);
const hitGeometry = new THREE.BufferGeometry();
const hits = new THREE.Points(hitGeometry, new THREE.PointsMaterial({ size: 5, sizeAttenuation: false, vertexColors: true }));
scene.add(hits);
let robot = new THREE.Group();
scene.add(robot);

function geomMesh(g, material) {
  let geometry;
  if (g.shape === 'box') geometry = new THREE.BoxGeometry(g.size[0], g.size[1], g.size[2]);
  else if (g.shape === 'sphere') geometry = new THREE.SphereGeometry(g.size[0], 16, 12);
  else {
    // three's capsule runs along y, ODE's along z.
    geometry = new THREE.CapsuleGeometry(g.size[0], g.size[1], 6, 14);
    geometry.rotateX(Math.PI / 2);
  }
  const mesh = new THREE.Mesh(geometry, material);
  mesh.position.set(g.position[0], g.position[1], g.position[2]);
  const q = g.quaternion;  // w, x, y, z
  mesh.quaternion.set(q[1], q[2], q[3], q[0]);
  return mesh;
}

function buildRobot(log) {
  scene.remove(robot);
  robot = new THREE.Group();
  state.bodies = [];
  state.paws = [];
  for (const body of log.header.bodies) {
    const group = new THREE.Group();
    const right = body.leg === 1 || body.leg === 3;
    const colour = body.part === 'torso' ? 0x3b6ea8 : right ? 0x2b2b2b : 0x8c8c8c;
    for (const g of body.geoms) {
      const material = new THREE.MeshLambertMaterial({ color: g.paw ? 0xf4f4f4 : colour });
      const mesh = geomMesh(g, material);
      group.add(mesh);
      if (g.paw) state.paws[body.leg] = material;
    }
    robot.add(group);
    state.bodies.push(group);
  }
  scene.add(robot);
  const ob = log.header.obstacle;
  obstacle.scale.set(ob.depth, ob.width, ob.height);
  const ns = log.ns;
  rayGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(ns * 6), 3));
  rayGeometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(ns * 6), 3));
  hitGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(ns * 3), 3));
  hitGeometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(ns * 3), 3));
}

const RAY_COLOURS = [[0.85, 0.7, 0.1], [0.9, 0.1, 0.1], [0.6, 0.6, 0.6]];  // floor, obstacle, nothing

function pose(k) {
  const { log } = state;
  const f = log.frames;
  const nb = log.nb;
  for (let b = 0; b < nb; ++b) {
    const o = 7 * (nb * k + b);
    const g = state.bodies[b];
    g.position.set(f.bodies[o], f.bodies[o + 1], f.bodies[o + 2]);
    g.quaternion.set(f.bodies[o + 4], f.bodies[o + 5], f.bodies[o + 6], f.bodies[o + 3]);
  }
  for (let leg = 0; leg < 4; ++leg) {
    if (state.paws[leg]) state.paws[leg].color.setHex(touchColour(f.touch[4 * k + leg]));
  }
  obstacle.visible = (f.flags[k] & 1) !== 0;
  const ob = log.header.obstacle;
  obstacle.position.set(f.obstacle[3 * k], f.obstacle[3 * k + 1], ob.height / 2);
  const ns = log.ns;
  const rp = rayGeometry.attributes.position.array;
  const rc = rayGeometry.attributes.color.array;
  const hp = hitGeometry.attributes.position.array;
  const hc = hitGeometry.attributes.color.array;
  for (let i = 0; i < ns; ++i) {
    const what = f.rayWhat[ns * k + i];
    const c = RAY_COLOURS[what] || RAY_COLOURS[2];
    for (let a = 0; a < 3; ++a) {
      rp[6 * i + a] = f.rayOrigin[3 * k + a];
      rp[6 * i + 3 + a] = f.rayHit[3 * (ns * k + i) + a];
      hp[3 * i + a] = f.rayHit[3 * (ns * k + i) + a];
      rc[6 * i + a] = c[a];
      rc[6 * i + 3 + a] = c[a];
      hc[3 * i + a] = c[a];
    }
  }
  rayGeometry.attributes.position.needsUpdate = true;
  rayGeometry.attributes.color.needsUpdate = true;
  hitGeometry.attributes.position.needsUpdate = true;
  hitGeometry.attributes.color.needsUpdate = true;
  rayGeometry.computeBoundingSphere();
  hitGeometry.computeBoundingSphere();

  const torso = state.bodies[0].position;
  floor.position.x = grid.position.x = Math.round(torso.x);
  floor.position.y = grid.position.y = Math.round(torso.y);
  if (state.follow) {
    if (state.lastTorso) {
      const dx = torso.x - state.lastTorso.x;
      const dy = torso.y - state.lastTorso.y;
      camera.position.x += dx;
      camera.position.y += dy;
      controls.target.x += dx;
      controls.target.y += dy;
    } else {
      const offset = camera.position.clone().sub(controls.target);
      controls.target.set(torso.x + 0.08, torso.y, 0.07);
      camera.position.copy(controls.target).add(offset);
    }
    controls.update();
  }
  state.lastTorso = torso.clone();
}

// ---- the run's events, looked up by time --------------------------------------
function trialAt(t) {
  const { trials } = state.log;
  for (let i = trials.length - 1; i >= 0; --i) {
    if (trials[i].start <= t) return trials[i].end && t > trials[i].end.t + 0.5 ? null : trials[i];
  }
  return null;
}

function hud() {
  const { log, t } = state;
  const k = frameIndex(log, t);
  const f = log.frames;
  const tr = trialAt(t);
  const total = log.trials.length;
  const lines = [`t = ${t.toFixed(2)} s / ${log.duration.toFixed(1)} s`];
  lines.push(tr ? `trial ${tr.index + 1} of ${total}, start ${(tr.distance * 100).toFixed(1)} cm` :
    `between trials (${total} in the run)`);
  lines.push(`bl ${f.bl[k].toFixed(3)}${f.flags[k] & 2 ? '   REFLEX SWING' : ''}`);
  const rf = f.touch[4 * k + 1];
  const touches = [];
  for (let leg = 0; leg < 4; ++leg) {
    const c = f.touch[4 * k + leg];
    if (c & 4) touches.push(`${LEG_NAMES[leg]}: fore on obstacle`);
    else if (c & 8) touches.push(`${LEG_NAMES[leg]}: back on obstacle`);
    else if (c & 2) touches.push(`${LEG_NAMES[leg]}: base on obstacle`);
  }
  if (touches.length) lines.push(touches.join(', '));
  else if (rf & 1) lines.push('right fore on the ground');
  $('hud').textContent = lines.join('\n');
  const sig = log.signals.find((s) => t >= s.t && t < s.t + SIGNAL_SHOWN_S);
  const banner = $('banner');
  if (sig) {
    banner.hidden = false;
    banner.textContent = `learning signal ${sig.delta > 0 ? '+1 (lengthen)' : '-1 (shorten)'}: ${sig.sensor} touch` +
      `${sig.applied ? '' : ' (not applied)'}, trial ${sig.trial + 1}`;
    banner.className = sig.delta > 0 ? 'plus' : 'minus';
  } else {
    banner.hidden = true;
  }
}

// ---- timeline -------------------------------------------------------------------
const timeline = $('timeline');
const tctx = timeline.getContext('2d');
const ROWS = { trials: 12, signals: 33, detections: 54, reflex: 74, bl: 94 };

function timelineRange() {
  const { log } = state;
  if ($('zoom').value === 'trial') {
    const tr = trialAt(state.t) || log.trials.find((x) => x.start > state.t);
    if (tr) return [tr.start - 1.5, (tr.end ? tr.end.t : tr.start + 10) + 1.5];
  }
  return [0, log.duration];
}

function drawTimeline() {
  const { log } = state;
  const w = timeline.clientWidth;
  const h = timeline.clientHeight;
  if (timeline.width !== w || timeline.height !== h) {
    timeline.width = w;
    timeline.height = h;
  }
  const left = 78;
  const [t0, t1] = timelineRange();
  const x = (t) => left + ((t - t0) / (t1 - t0)) * (w - left - 6);
  tctx.fillStyle = '#fafafa';
  tctx.fillRect(0, 0, w, h);
  tctx.font = '11px sans-serif';
  tctx.fillStyle = '#333';
  tctx.textBaseline = 'middle';
  tctx.fillText('trials', 4, ROWS.trials);
  tctx.fillText('signals', 4, ROWS.signals);
  tctx.fillText('detections', 4, ROWS.detections);
  tctx.fillText('reflex', 4, ROWS.reflex);
  tctx.fillText('bl', 4, ROWS.bl);
  for (const tr of log.trials) {
    const end = tr.end ? tr.end.t : log.duration;
    tctx.fillStyle = !tr.end ? '#bbb' : tr.end.signal !== 0 ? '#f2b36d' : tr.end.cleared ? '#8fd18f' : '#e88';
    tctx.fillRect(x(tr.start), ROWS.trials - 7, Math.max(1, x(end) - x(tr.start)), 14);
  }
  for (const s of log.signals) {
    const xs = x(s.t);
    tctx.fillStyle = s.delta > 0 ? '#1f77b4' : '#d62728';
    tctx.beginPath();
    const y = ROWS.signals;
    if (s.delta > 0) {
      tctx.moveTo(xs, y - 8); tctx.lineTo(xs - 5, y + 6); tctx.lineTo(xs + 5, y + 6);
    } else {
      tctx.moveTo(xs, y + 8); tctx.lineTo(xs - 5, y - 6); tctx.lineTo(xs + 5, y - 6);
    }
    tctx.fill();
  }
  const th = log.header.learner.threshold || 1;
  tctx.fillStyle = '#6a3d9a';
  for (const d of log.detections) {
    const hgt = Math.min(16, 4 + 12 * (d.peak / (4 * th)));
    tctx.fillRect(x(d.t), ROWS.detections + 8 - hgt, 1.5, hgt);
  }
  tctx.fillStyle = '#17becf';
  let on = null;
  for (const r of log.reflexes) {
    if (r.on) on = r.t;
    else if (on !== null) {
      tctx.fillRect(x(on), ROWS.reflex - 5, Math.max(1.5, x(r.t) - x(on)), 10);
      on = null;
    }
  }
  // bl, scaled to its largest magnitude in the run.
  const f = log.frames;
  let blMax = 1e-9;
  for (let k = 0; k < f.count; ++k) blMax = Math.max(blMax, Math.abs(f.bl[k]));
  tctx.strokeStyle = '#ccc';
  tctx.beginPath(); tctx.moveTo(left, ROWS.bl); tctx.lineTo(w, ROWS.bl); tctx.stroke();
  tctx.strokeStyle = '#444';
  tctx.beginPath();
  const k0 = frameIndex(log, t0);
  const k1 = frameIndex(log, t1);
  const step = Math.max(1, Math.floor((k1 - k0) / (w - left)));
  for (let k = k0; k <= k1; k += step) {
    const px = x(f.time[k]);
    const py = ROWS.bl - 10 * (f.bl[k] / blMax);
    if (k === k0) tctx.moveTo(px, py); else tctx.lineTo(px, py);
  }
  tctx.stroke();
  const cx = x(state.t);
  tctx.strokeStyle = '#000';
  tctx.lineWidth = 1.5;
  tctx.beginPath(); tctx.moveTo(cx, 0); tctx.lineTo(cx, h); tctx.stroke();
  tctx.lineWidth = 1;
  timeline.dataset.t0 = t0;
  timeline.dataset.t1 = t1;
  timeline.dataset.left = left;
}

function seekFromTimeline(ev) {
  if (!state.log) return;
  const r = timeline.getBoundingClientRect();
  const left = Number(timeline.dataset.left);
  const t0 = Number(timeline.dataset.t0);
  const t1 = Number(timeline.dataset.t1);
  seek(t0 + ((ev.clientX - r.left - left) / (r.width - left - 6)) * (t1 - t0));
}
let dragging = false;
timeline.addEventListener('pointerdown', (e) => { dragging = true; seekFromTimeline(e); });
window.addEventListener('pointerup', () => { dragging = false; });
timeline.addEventListener('pointermove', (e) => { if (dragging) seekFromTimeline(e); });

// ---- time, controls -------------------------------------------------------------------
function seek(t) {
  if (!state.log) return;
  state.t = Math.min(Math.max(t, 0), state.log.duration);
  state.needsRender = true;
}

function renderNow() {
  if (!state.log) return;
  pose(frameIndex(state.log, state.t));
  hud();
  drawTimeline();
  $('scrub').value = String(state.t);
  renderer.render(scene, camera);
  state.needsRender = false;
}

function resize() {
  const view = $('view');
  const w = view.clientWidth;
  const h = view.clientHeight;
  renderer.setSize(w, h, false);
  renderer.domElement.style.width = `${w}px`;
  renderer.domElement.style.height = `${h}px`;
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
  state.needsRender = true;
}
window.addEventListener('resize', resize);

let lastFrame = null;
function loop(now) {
  if (state.playing && state.log && lastFrame !== null) {
    seek(state.t + ((now - lastFrame) / 1000) * state.speed);
    if (state.t >= state.log.duration) setPlaying(false);
  }
  lastFrame = now;
  if (state.needsRender) renderNow();
  requestAnimationFrame(loop);
}

function setPlaying(on) {
  state.playing = on && state.log !== null;
  $('play').textContent = state.playing ? 'pause' : 'play';
}

function jumpToTrial(n) {
  const tr = state.log.trials.find((x) => x.index === n - 1);
  if (tr) seek(tr.start - 0.5);
}

function nextSignal() {
  const s = state.log.signals.find((x) => x.t > state.t + 0.6 + 1e-6);
  if (s) seek(s.t - 0.6);
}

$('play').addEventListener('click', () => setPlaying(!state.playing));
$('speed').addEventListener('change', (e) => { state.speed = Number(e.target.value); });
$('scrub').addEventListener('input', (e) => seek(Number(e.target.value)));
$('go').addEventListener('click', () => jumpToTrial(Number($('trial').value)));
$('trial').addEventListener('keydown', (e) => { if (e.key === 'Enter') jumpToTrial(Number($('trial').value)); });
$('next').addEventListener('click', () => nextSignal());
$('zoom').addEventListener('change', () => { state.needsRender = true; });
$('follow').checked = state.follow;
$('follow').addEventListener('change', (e) => {
  state.follow = e.target.checked;
  state.lastTorso = null;
  state.needsRender = true;
});
window.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'INPUT' && e.target.type !== 'range') return;
  if (e.key === ' ') { e.preventDefault(); setPlaying(!state.playing); }
  if (e.key === 'n') nextSignal();
});

// ---- loading ------------------------------------------------------------------
async function load(buffer, name) {
  setStatus('loading', `reading ${name} ...`);
  const started = performance.now();
  let log;
  try {
    log = await readLog(buffer, name);
  } catch (e) {
    state.log = null;
    const text = e instanceof LogError ? e.message : `${name} could not be read: ${e.message || e}`;
    setStatus('error', text, { trials: '', signals: '', frames: '' });
    return;
  }
  state.log = log;
  state.lastTorso = null;
  buildRobot(log);
  const scrub = $('scrub');
  scrub.max = String(log.duration);
  scrub.step = String(1 / log.header.rate_hz);
  $('trial').max = String(Math.max(1, log.trials.length));
  const trials = log.trials.filter((x) => x.end).length;
  const applied = log.signals.filter((s) => s.applied).length;
  const text = `${name}: ${log.header.scenario}, ${log.header.robot.name}, seed ${log.header.seed}, ` +
    `${trials} trials, ${log.signals.length} learning signals (${applied} applied), ${log.detections.length} detections, ` +
    `${log.frames.count} frames at ${log.header.rate_hz} Hz, ${log.duration.toFixed(1)} s`;
  const ms = performance.now() - started;
  setStatus('ready', text, {
    trials, signals: log.signals.length, frames: log.frames.count, detections: log.detections.length,
    loadMs: ms.toFixed(0), complete: log.complete,
    warning: log.problem ? `${name} is truncated: ${log.problem}; showing the first ${log.duration.toFixed(1)} s` : '',
  });
  document.title = `hurdle replay: ${name}`;
  if (params.has('t')) seek(Number(params.get('t')));
  else if (params.has('trial')) jumpToTrial(Number(params.get('trial')));
  else seek(log.trials.length ? log.trials[0].start - 0.5 : 0);
  if (params.has('speed')) state.speed = Number(params.get('speed'));
  $('speed').value = String(state.speed);
  renderNow();
  setPlaying(params.get('play') === '1');
}

$('file').addEventListener('change', async (e) => {
  const file = e.target.files[0];
  if (file) load(await file.arrayBuffer(), file.name);
});

async function loadUrl(url) {
  const name = decodeURIComponent(url.split('/').pop() || url);
  setStatus('loading', `fetching ${url} ...`);
  let response;
  try {
    response = await fetch(url);
  } catch (e) {
    const hint = location.protocol === 'file:' ? ' (a page opened as a file cannot fetch: use the file picker, or serve.mjs)' : '';
    setStatus('error', `cannot fetch ${url}: ${e.message}${hint}`);
    return;
  }
  if (!response.ok) {
    setStatus('error', `cannot fetch ${url}: HTTP ${response.status} ${response.statusText}`);
    return;
  }
  load(await response.arrayBuffer(), name);
}

// For the browser test and the MP4 export.
window.hurdleReplay = {
  seek(t) { seek(t); renderNow(); },
  play(on = true) { setPlaying(on); },
  info() {
    const { log } = state;
    if (!log) return null;
    return {
      duration: log.duration, frames: log.frames.count, rate: log.header.rate_hz,
      trials: log.trials.map((x) => ({ index: x.index, start: x.start, end: x.end })),
      signals: log.signals.map((s) => ({ t: s.t, trial: s.trial, delta: s.delta, sensor: s.sensor })),
    };
  },
  /// When the right fore paw's body passes over the obstacle in trial n (1-based), s; null if it never does.
  stepOverTime(n) {
    const { log } = state;
    const tr = log.trials.find((x) => x.index === n - 1);
    const b = log.header.bodies.findIndex((x) => x.leg === 1 && x.geoms.some((g) => g.paw));
    if (!tr || b < 0) return null;
    const f = log.frames;
    for (let k = frameIndex(log, tr.start); k < f.count && (!tr.end || f.time[k] <= tr.end.t); ++k) {
      if ((f.flags[k] & 1) && f.bodies[7 * (log.nb * k + b)] >= f.obstacle[3 * k]) return f.time[k];
    }
    return null;
  },
  /// The robot's box on the screen, in CSS pixels of the page.
  robotScreenBox() {
    const box = new THREE.Box3().setFromObject(robot);
    const r = renderer.domElement.getBoundingClientRect();
    let x0 = Infinity; let y0 = Infinity; let x1 = -Infinity; let y1 = -Infinity;
    for (let i = 0; i < 8; ++i) {
      const p = new THREE.Vector3(i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y,
        i & 4 ? box.max.z : box.min.z).project(camera);
      const sx = r.left + ((p.x + 1) / 2) * r.width;
      const sy = r.top + ((1 - p.y) / 2) * r.height;
      x0 = Math.min(x0, sx); x1 = Math.max(x1, sx); y0 = Math.min(y0, sy); y1 = Math.max(y1, sy);
    }
    return { x: x0, y: y0, width: x1 - x0, height: y1 - y0, background: BACKGROUND };
  },
};

if (params.get('view') === 'video') document.body.classList.add('video');
if (params.get('timeline') === 'trial') $('zoom').value = 'trial';
resize();
setStatus('empty', 'pick a pose log (a .poses.gz from hurdle_quadruped --poses FILE), or open this page with ?run=URL');
if (params.has('run')) loadUrl(params.get('run'));
requestAnimationFrame(loop);
