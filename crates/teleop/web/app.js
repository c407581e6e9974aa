// The teleoperation page: a 3-D view of the arm (three.js + urdf-loader), a draggable Cartesian
// target, pressure from a key, a pad (pen/touch pressure where the device has it), a slider or
// a gamepad trigger, reset / save / load of the weights, a tone that follows a joint's network
// output, live plots (uPlot) and the timed beam task. Everything the server says arrives on one
// WebSocket; everything the operator does leaves on it.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import URDFLoader from '/vendor/urdf-loader/URDFLoader.js';

const params = new URLSearchParams(location.search);
const token = params.get('token');
const withToken = (url) => token ? `${url}${url.includes('?') ? '&' : '?'}token=${encodeURIComponent(token)}` : url;
const $ = (id) => document.getElementById(id);

// What tests and curious users can read.
const state = { ready: false, frame: null, role: null, arm: null, audio: null, sent: 0, errors: [] };
window.neuromotor = state;

const arm = await (await fetch(withToken('/api/arm'))).json();
state.arm = arm;
$('arm-name').textContent = `${arm.name}, ${arm.dof} joints`;

// ---------- the 3-D view ----------
const view = $('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xdde3ea);
const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 100);
const controls = new OrbitControls(camera, renderer.domElement);
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.0));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(2, 4, 3);
scene.add(sun);
// URDF is z-up; three.js is y-up: everything of the arm lives in `world`.
const world = new THREE.Group();
world.rotation.x = -Math.PI / 2;
scene.add(world);
const grid = new THREE.GridHelper(4, 40, 0x99a3b0, 0xc3cad3);
scene.add(grid);

const reach = arm.reach;
const home = new THREE.Vector3(...arm.beam.marks[1]);
// From the front right, the beam and the arm in view (three.js coordinates: y up, z = −y).
camera.position.set(home.x + 0.9 * reach, 0.75 * reach, 1.0 * reach);
controls.target.copy(new THREE.Vector3(home.x * 0.55, 0.25 * reach, 0));
controls.update();

// The URDF model (primitive visuals; meshes are not served, so they stay empty).
let robot = null;
try {
  const loader = new URDFLoader();
  loader.loadMeshCb = (path, manager, done) => done(new THREE.Object3D());
  robot = loader.parse(arm.urdf);
  world.add(robot);
} catch (e) {
  console.warn('urdf-loader could not read the URDF:', e);
}

// Stick figures of the measured (solid) and reference (ghost) postures.
function skeleton(color, opacity) {
  const group = new THREE.Group();
  const mat = new THREE.MeshStandardMaterial({ color, transparent: opacity < 1, opacity });
  const rods = [], joints = [];
  for (let i = 0; i < arm.dof; i++) {
    const rod = new THREE.Mesh(new THREE.CylinderGeometry(0.025, 0.025, 1, 12), mat);
    group.add(rod);
    rods.push(rod);
  }
  for (let i = 0; i <= arm.dof; i++) {
    const j = new THREE.Mesh(new THREE.SphereGeometry(i === arm.dof ? 0.03 : 0.04, 16, 12), mat);
    group.add(j);
    joints.push(j);
  }
  world.add(group);
  const up = new THREE.Vector3(0, 1, 0);
  return (points) => {
    for (let i = 0; i <= arm.dof; i++) joints[i].position.set(...points[i]);
    for (let i = 0; i < arm.dof; i++) {
      const a = new THREE.Vector3(...points[i]), b = new THREE.Vector3(...points[i + 1]);
      const d = b.clone().sub(a), len = d.length();
      rods[i].visible = len > 1e-4;
      if (!rods[i].visible) continue;
      rods[i].position.copy(a.clone().add(b).multiplyScalar(0.5));
      rods[i].scale.set(1, len, 1);
      rods[i].quaternion.setFromUnitVectors(up, d.normalize());
    }
  };
}
const measured = skeleton(0x2d6cdf, 1.0);
const referenced = skeleton(0x22aa66, 0.35);

// The beam and its marks.
const marks = arm.beam.marks.map((m, k) => {
  const box = new THREE.Mesh(
    new THREE.BoxGeometry(arm.beam.size, arm.beam.size, 0.01),
    new THREE.MeshStandardMaterial({ color: 0x888888 }));
  box.position.set(m[0], m[1], m[2] - 0.03);
  world.add(box);
  return box;
});
{
  const a = new THREE.Vector3(...arm.beam.marks[0]), b = new THREE.Vector3(...arm.beam.marks[3]);
  const len = a.distanceTo(b) + 0.2;
  const beam = new THREE.Mesh(new THREE.BoxGeometry(len, 0.08, 0.03), new THREE.MeshStandardMaterial({ color: 0xb08850 }));
  beam.position.copy(a.clone().add(b).multiplyScalar(0.5)).add(new THREE.Vector3(0, 0, -0.05));
  beam.rotation.z = Math.atan2(b.y - a.y, b.x - a.x);
  world.add(beam);
}

// The operator's target.
const targetMat = new THREE.MeshStandardMaterial({ color: 0xffcc00, emissive: 0x332200 });
const target = new THREE.Mesh(new THREE.SphereGeometry(0.045, 24, 16), targetMat);
world.add(target);
let targetPos = null;          // robot frame, what the operator wants
let dragging = false;

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h, false);
  renderer.domElement.style.width = w + 'px';
  renderer.domElement.style.height = h + 'px';
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();

// Screen position of the target (for tests and for the gamepad's screen-plane moves).
state.targetScreen = () => {
  const p = target.getWorldPosition(new THREE.Vector3()).project(camera);
  const r = renderer.domElement.getBoundingClientRect();
  return { x: r.left + (p.x + 1) / 2 * r.width, y: r.top + (1 - p.y) / 2 * r.height };
};

// ---------- the connection ----------
let socket = null;
function send(msg) {
  if (socket && socket.readyState === WebSocket.OPEN) {
    socket.send(JSON.stringify(msg));
    state.sent++;
  }
}
function connect() {
  const proto = location.protocol === 'https:' ? 'wss' : 'ws';
  socket = new WebSocket(withToken(`${proto}://${location.host}/ws`));
  socket.onopen = () => { $('connection').textContent = 'online'; $('connection').className = 'badge'; };
  socket.onclose = () => {
    $('connection').textContent = 'offline'; $('connection').className = 'badge off';
    setTimeout(connect, 1000);
  };
  socket.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === 'telemetry') onFrame(m);
    else if (m.type === 'hello' || m.type === 'role') setRole(m.role);
    else if (m.type === 'error') { state.errors.push(m.message); note(m.message, true); }
    else if (m.type === 'saved') { note(`saved ${m.what}`); refreshWeights(); }
    else if (m.type === 'loaded') note(`loaded ${m.what}`);
    else if (m.type === 'recording_saved') note(`recording written to ${m.what}`);
  };
}
function setRole(role) {
  state.role = role;
  $('role').textContent = role;
  $('role').className = 'badge' + (role === 'operator' ? '' : ' viewer');
}
function note(text, error = false) {
  const el = $('message');
  el.textContent = text;
  el.style.color = error ? '#c33' : '#555';
}

// ---------- moving the target ----------
const raycaster = new THREE.Raycaster();
const dragPlane = new THREE.Plane();
let lastTargetSent = 0;
function pointerRay(ev) {
  const r = renderer.domElement.getBoundingClientRect();
  const ndc = new THREE.Vector2(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  return raycaster.ray;
}
function setTarget(p, force = false) {
  targetPos = p.clone();
  target.position.copy(p);
  const now = performance.now();
  if (force || now - lastTargetSent > 30) {
    lastTargetSent = now;
    send({ type: 'target', x: p.x, y: p.y, z: p.z });
  }
}
renderer.domElement.addEventListener('pointerdown', (ev) => {
  if (ev.button !== 0) return;
  pointerRay(ev);
  if (raycaster.intersectObject(target).length === 0) return;
  dragging = true;
  controls.enabled = false;
  renderer.domElement.setPointerCapture(ev.pointerId);
  const normal = camera.getWorldDirection(new THREE.Vector3());
  dragPlane.setFromNormalAndCoplanarPoint(normal, target.getWorldPosition(new THREE.Vector3()));
  ev.preventDefault();
});
renderer.domElement.addEventListener('pointermove', (ev) => {
  if (!dragging) return;
  const hit = new THREE.Vector3();
  if (pointerRay(ev).intersectPlane(dragPlane, hit)) setTarget(world.worldToLocal(hit));
});
renderer.domElement.addEventListener('pointerup', (ev) => {
  if (!dragging) return;
  dragging = false;
  controls.enabled = true;
  if (targetPos) setTarget(targetPos, true);
});
function moveDepth(metres) {
  if (!targetPos) return;
  const dir = camera.getWorldDirection(new THREE.Vector3());
  const w = target.getWorldPosition(new THREE.Vector3()).add(dir.multiplyScalar(metres));
  setTarget(world.worldToLocal(w), true);
}
renderer.domElement.addEventListener('wheel', (ev) => {
  pointerRay(ev);
  if (!dragging && raycaster.intersectObject(target).length === 0) return;
  ev.preventDefault();
  ev.stopPropagation();
  moveDepth(ev.deltaY > 0 ? 0.01 : -0.01);
}, { passive: false, capture: true });
function nudge(dx, dy) {
  if (!targetPos) return;
  const right = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 0).multiplyScalar(dx);
  const up = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 1).multiplyScalar(dy);
  const w = target.getWorldPosition(new THREE.Vector3()).add(right).add(up);
  setTarget(world.worldToLocal(w), true);
}

// ---------- pressure ----------
const pressure = { key: 0, pad: 0, slider: 0, gamepad: 0 };
let pressureSent = -1;
function sendPressure() {
  const p = Math.min(1, Math.max(pressure.key, pressure.pad, pressure.slider, pressure.gamepad));
  const v = Math.round(p * 100) / 100;
  if (v !== pressureSent) {
    pressureSent = v;
    send({ type: 'pressure', value: v });
  }
}
window.addEventListener('keydown', (ev) => {
  if (ev.target instanceof HTMLInputElement || ev.target instanceof HTMLSelectElement) return;
  const step = ev.shiftKey ? 0.05 : 0.01;
  if (ev.code === 'Space') { pressure.key = 1; sendPressure(); ev.preventDefault(); }
  else if (ev.code === 'PageUp') { moveDepth(-step); ev.preventDefault(); }
  else if (ev.code === 'PageDown') { moveDepth(step); ev.preventDefault(); }
  else if (ev.code === 'ArrowLeft') { nudge(-step, 0); ev.preventDefault(); }
  else if (ev.code === 'ArrowRight') { nudge(step, 0); ev.preventDefault(); }
  else if (ev.code === 'ArrowUp') { nudge(0, step); ev.preventDefault(); }
  else if (ev.code === 'ArrowDown') { nudge(0, -step); ev.preventDefault(); }
});
window.addEventListener('keyup', (ev) => {
  if (ev.code === 'Space') { pressure.key = 0; sendPressure(); }
});
window.addEventListener('blur', () => { pressure.key = 0; pressure.pad = 0; sendPressure(); });
const pad = $('pressure-pad');
function padPressure(ev) {
  // A pen or touch that reports pressure gives it; a mouse button held is full pressure.
  return ev.pointerType !== 'mouse' && ev.pressure > 0 ? ev.pressure : 1;
}
pad.addEventListener('pointerdown', (ev) => {
  pad.setPointerCapture(ev.pointerId);
  pad.classList.add('pressed');
  pressure.pad = padPressure(ev);
  sendPressure();
});
pad.addEventListener('pointermove', (ev) => {
  if (pressure.pad > 0) { pressure.pad = padPressure(ev); sendPressure(); }
});
for (const end of ['pointerup', 'pointercancel']) {
  pad.addEventListener(end, () => { pad.classList.remove('pressed'); pressure.pad = 0; sendPressure(); });
}
$('pressure-slider').addEventListener('input', (ev) => { pressure.slider = Number(ev.target.value); sendPressure(); });

// ---------- gamepad ----------
let lastPad = performance.now();
function pollGamepad() {
  const now = performance.now(), dt = (now - lastPad) / 1000;
  lastPad = now;
  const gp = navigator.getGamepads ? [...navigator.getGamepads()].find((g) => g) : null;
  if (!gp) return;
  const dead = (v) => Math.abs(v) < 0.12 ? 0 : v;
  const speed = 0.3 * dt;
  const [ax, ay] = [dead(gp.axes[0] || 0), dead(gp.axes[1] || 0)];
  const az = dead(gp.axes[3] || 0);
  if (ax || ay) nudge(ax * speed, -ay * speed);
  if (az) moveDepth(az * speed);
  const trigger = gp.buttons[7] ? gp.buttons[7].value : 0;
  if (Math.abs(trigger - pressure.gamepad) > 0.01) { pressure.gamepad = trigger; sendPressure(); }
}

// ---------- buttons ----------
$('reset').onclick = () => send({ type: 'reset' });
$('network').onchange = (ev) => send({ type: 'network', on: ev.target.checked });
$('save').onclick = () => send({ type: 'save', name: $('save-name').value });
$('load').onclick = () => { const n = $('load-select').value; if (n) send({ type: 'load', name: n }); };
$('save-recording').onclick = () => send({ type: 'save_recording' });
$('drive').onclick = () => send({ type: 'drive' });
$('task-pid').onclick = () => send({ type: 'start_task', mode: 'pid' });
$('task-nn').onclick = () => send({ type: 'start_task', mode: 'pid_nn' });
$('task-stop').onclick = () => send({ type: 'stop_task' });
async function refreshWeights() {
  const names = await (await fetch(withToken('/api/weights'))).json();
  const sel = $('load-select');
  sel.innerHTML = '';
  for (const n of names) sel.add(new Option(n, n));
}
refreshWeights();

// ---------- audio ----------
for (let j = 0; j < arm.dof; j++) {
  $('audio-joint').add(new Option(`${j + 1}: ${arm.joints[j]}`, String(j)));
  $('plot-joint').add(new Option(`${j + 1}`, String(j)));
}
$('audio-joint').onchange = (ev) => {
  const j = Number(ev.target.value);
  if (j < 0) {
    if (state.audio) { state.audio.gain.gain.value = 0; }
    state.audioJoint = -1;
    return;
  }
  if (!state.audio) {
    const context = new AudioContext();
    const oscillator = context.createOscillator();
    const gain = context.createGain();
    oscillator.type = 'sine';
    oscillator.connect(gain).connect(context.destination);
    gain.gain.value = 0;
    oscillator.start();
    state.audio = { context, oscillator, gain };
  }
  state.audio.context.resume();
  state.audio.gain.gain.value = 0.08;
  state.audioJoint = j;
};
// Pitch: 440 Hz at zero network torque, one octave per quarter of the joint's torque limit.
function pitch(tau, j) {
  const scale = 0.25 * arm.torque_limit[j];
  return Math.min(1760, Math.max(110, 440 * Math.pow(2, tau / scale)));
}

// ---------- plots ----------
const N = 500;
const series = { t: [], err: [...Array(arm.dof)].map(() => []), net: [], fb: [], lr: [] };
const colours = ['#2d6cdf', '#e0572b', '#22aa66', '#aa33aa', '#888800', '#008888', '#884400', '#444444'];
const plotWidth = () => Math.max(240, $('plots').clientWidth / 3 - 24);
const fmt = (u, vals) => vals.map((v) => v == null ? '' : Number(v.toPrecision(3)).toString());
const mk = (el, labels, range) => new uPlot({
  width: plotWidth(), height: 170, legend: { show: true },
  scales: { x: { time: false }, y: range ? { range } : {} },
  axes: [{}, { values: fmt, size: 60 }],
  series: [{ label: 't s' }, ...labels.map((l, k) => ({ label: l, stroke: colours[k % colours.length], width: 1.5, points: { show: false } }))],
}, [[], ...labels.map(() => [])], $(el));
const plotErr = mk('plot-error', [...Array(arm.dof)].map((_, j) => `joint ${j + 1}`));
const plotTorque = mk('plot-torque', ['network', 'feedback']);
const plotLr = mk('plot-lr', ['learning rate'], [0, Math.max(1e-9, arm.max_learning_rate) * 1.05]);
let lastPlot = 0;
function drawPlots() {
  const j = Number($('plot-joint').value || 0);
  plotErr.setData([series.t, ...series.err]);
  plotTorque.setData([series.t, series.net.map((v) => v[j]), series.fb.map((v) => v[j])]);
  plotLr.setData([series.t, series.lr]);
}

// ---------- telemetry ----------
let tasksShown = 0;
function onFrame(f) {
  state.frame = f;
  measured(f.points);
  referenced(f.points_ref);
  if (robot) for (let j = 0; j < arm.dof; j++) robot.setJointValue(arm.joints[j], f.q[j]);
  if (!targetPos || (!dragging && state.role !== 'operator')) {
    target.position.set(...f.target);
    if (!targetPos) targetPos = target.position.clone();
  }
  targetMat.color.set(f.reachable ? 0xffcc00 : 0xdd2222);
  $('reach').classList.toggle('hidden', f.reachable);
  $('pressure').textContent = f.pressure.toFixed(2);
  $('lr').textContent = f.learning_rate.toPrecision(3);
  $('updates').textContent = f.updates;
  $('diverged').classList.toggle('hidden', !f.diverged);
  $('network').checked = f.network_on;
  const s = f.stats;
  $('stats').textContent = `tick ${s.ticks} · missed deadlines ${s.missed} · jitter rms ${s.jitter_rms_ms.toFixed(2)} ms · work ${s.work_mean_ms.toFixed(3)} ms (max ${s.work_max_ms.toFixed(2)})`;
  marks.forEach((m, k) => m.material.color.set(f.task && f.task.mark === k ? 0xff7700 : 0x888888));
  $('task-status').textContent = f.task
    ? `${f.task.mode === 'pid' ? 'PID' : 'PID + NN'}: touch mark ${f.task.mark + 1} (move ${Math.max(0, f.task.next)} of ${arm.beam.sequence.length - 1}) · ${f.task.elapsed.toFixed(1)} s`
    : 'no run';
  if (f.tasks_done !== tasksShown) { tasksShown = f.tasks_done; refreshTasks(); }
  if (state.audio && state.audioJoint >= 0) {
    const hz = pitch(f.network[state.audioJoint], state.audioJoint);
    state.audio.oscillator.frequency.setTargetAtTime(hz, state.audio.context.currentTime, 0.02);
    $('pitch').textContent = `${hz.toFixed(0)} Hz`;
  }
  series.t.push(f.t);
  for (let j = 0; j < arm.dof; j++) series.err[j].push(f.error[j]);
  series.net.push(f.network);
  series.fb.push(f.feedback);
  series.lr.push(f.learning_rate);
  if (series.t.length > N) {
    series.t.shift(); series.net.shift(); series.fb.shift(); series.lr.shift();
    for (const e of series.err) e.shift();
  }
  const now = performance.now();
  if (now - lastPlot > 100) { lastPlot = now; drawPlots(); }
  state.ready = true;
}
async function refreshTasks() {
  const runs = await (await fetch(withToken('/api/tasks'))).json();
  const body = $('task-table').tBodies[0];
  body.innerHTML = '';
  const by = { pid: [], pid_nn: [] };
  runs.forEach((r, k) => {
    const pause = r.moves.reduce((a, m) => a + m.pause, 0) / r.moves.length;
    by[r.mode].push([r.time, pause]);
    body.insertAdjacentHTML('beforeend', `<tr><td>${k + 1}</td><td>${r.mode === 'pid' ? 'PID' : 'PID + NN'}</td><td>${r.time.toFixed(1)}</td><td>${pause.toFixed(2)}</td></tr>`);
  });
  const mean = (xs, i) => xs.length ? xs.reduce((a, x) => a + x[i], 0) / xs.length : NaN;
  const [tp, tn] = [mean(by.pid, 0), mean(by.pid_nn, 0)];
  const foot = $('task-table').tFoot;
  foot.innerHTML = `<tr><td></td><td>PID mean</td><td>${isNaN(tp) ? '—' : tp.toFixed(1)}</td><td>${isNaN(tp) ? '—' : mean(by.pid, 1).toFixed(2)}</td></tr>`
    + `<tr><td></td><td>PID + NN mean</td><td>${isNaN(tn) ? '—' : tn.toFixed(1)}</td><td>${isNaN(tn) ? '—' : mean(by.pid_nn, 1).toFixed(2)}</td></tr>`
    + `<tr><td></td><td>improvement</td><td>${isNaN(tp) || isNaN(tn) ? '—' : (100 * (tp - tn) / tp).toFixed(1) + ' %'}</td><td></td></tr>`;
}

function animate() {
  pollGamepad();
  controls.update();
  renderer.render(scene, camera);
  requestAnimationFrame(animate);
}
connect();
animate();
