// The cocarry viewer page: one more Foxglove WebSocket client (foxglove.websocket.v1, JSON encoding) of
// cocarry-viewer. Draws the URDF with the state's platform pose and joints, the viewer's SceneUpdate (object,
// partner, force arrows, GMM ellipses, paths, goal), a panel and live plots. window.cocarryProbe exposes what the
// browser test measures: frames drawn, bus-to-page latency, rendered flange vs the plant's flange.
// Per-frame cost: the stream channels (STATE, WRENCH_ESTIMATE, TASK_STATUS at 50-100 Hz) and the scene (50 Hz) are
// kept as received bytes and decoded once per animation frame, the latest only (nothing between two frames is
// drawn, so nothing else is decoded); a frame is drawn only when a state, the scene, the camera or the window
// changed; the scene's objects and materials are reused (scene.js); the panel's DOM is written only when its text
// changed, at 4 Hz, and the plots at 5 Hz.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import URDFLoader from 'urdf-loader';
import uPlot from 'uplot';
import { SceneDrawer } from './scene.js';

const WINDOW_S = 20;  // plots show the last 20 s
const PROBE_MAX = 5000;
const probe = { frames: 0, frameTimes: [], latencyMs: [], transportMs: [], flangeErrM: [], states: 0, rendered: 0,
  connected: false, drawCalls: 0 };
window.cocarryProbe = probe;
const push = (a, v) => { a.push(v); if (a.length > PROBE_MAX) a.shift(); };

// --- three.js scene, z up (the task frame) ---
const view = document.getElementById('view');
// No preserveDrawingBuffer: the browser may swap the canvas's buffers instead of copying them at every frame
// (with software rendering 1-3 ms of the browser's CPU per frame); a screenshot (DevTools) takes the composited page.
const renderer = new THREE.WebGLRenderer({ antialias: false });
renderer.setPixelRatio(1);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xeef0f3);
const camera = new THREE.PerspectiveCamera(50, 1, 0.05, 100);
camera.up.set(0, 0, 1);
camera.position.set(-1.6, -2.4, 1.6);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0.4, 0, 0);
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.0));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(2, -3, 5);
scene.add(sun);
const FLOOR_Z = -0.35;
const grid = new THREE.GridHelper(12, 24, 0x9999aa, 0xccccdd);
grid.rotateX(Math.PI / 2);
grid.position.set(1, -1, FLOOR_Z);
scene.add(grid);
const drawer = new SceneDrawer(scene);

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h, false);
  renderer.domElement.style.width = w + 'px';
  renderer.domElement.style.height = h + 'px';
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
}
let dirty = true;  // something to draw: a state, the scene, the camera, the window
window.addEventListener('resize', () => { resize(); dirty = true; });
// OrbitControls move the camera from their pointer and wheel handlers (and say so with 'change'), not only in
// update(): a paused view is drawn again when it is orbited.
controls.addEventListener('change', () => { dirty = true; });
resize();

// --- the robot ---
let robot = null;
const WHEELS = ['wheel_fl_joint', 'wheel_fr_joint', 'wheel_rl_joint', 'wheel_rr_joint'];
const ARM = ['joint_1', 'joint_2', 'joint_3', 'joint_4', 'joint_5', 'joint_6', 'joint_7'];
fetch('robot.urdf').then((r) => r.text()).then((text) => {
  const loader = new URDFLoader();
  // The project URDF has collision geometry only (primitives, no meshes): draw that.
  loader.parseCollision = true;
  robot = loader.parse(text);
  robot.traverse((o) => {
    if (o.isURDFCollider) o.visible = true;
    if (o.isMesh) o.material = new THREE.MeshLambertMaterial({ color: o.parent && o.parent.name.startsWith('wheel') ? 0x333333 : 0x8899aa });
  });
  scene.add(robot);
  window.cocarryRobot = robot;
  dirty = true;
}).catch((e) => console.error('robot.urdf: ' + e));

// --- state ---
let paused = false;
let latestState = null;
const faults = new Map(), health = new Map();
const plotData = { t: [], fz: [], fs: [], v: [] };
let lastWrench = null, lastStatus = null;
// The latest undecoded message of each coalesced topic: { bytes, recvNs (the viewer's receipt), arriveMs }.
const pending = new Map();
const COALESCED = new Set(['STATE', 'WRENCH_ESTIMATE', 'TASK_STATUS', '/scene']);
const utf8 = new TextDecoder();
const decode = (bytes) => JSON.parse(utf8.decode(bytes));
const followBox = document.getElementById('follow');

const JOINTS = WHEELS.concat(ARM);
const eePos = new THREE.Vector3(), camOffset = new THREE.Vector3();
function applyState(s) {
  if (!robot) return false;
  for (let i = 0; i < 11; ++i) robot.setJointValue(JOINTS[i], s.q[i]);
  robot.position.set(s.platform_pose[0], s.platform_pose[1], 0);
  robot.rotation.set(0, 0, s.platform_pose[2]);
  robot.updateMatrixWorld(true);
  const ee = robot.links['end_effector_link'];
  if (ee) {
    ee.getWorldPosition(eePos);
    push(probe.flangeErrM, Math.hypot(eePos.x - s.ee_pose_task[0], eePos.y - s.ee_pose_task[1], eePos.z - s.ee_pose_task[2]));
  }
  if (followBox.checked) {
    camOffset.subVectors(camera.position, controls.target);
    controls.target.set(s.platform_pose[0] + 0.4, s.platform_pose[1], 0);
    camera.position.copy(controls.target).add(camOffset);
  }
  return true;
}

// --- plots ---
function mkPlot(el, series) {
  return new uPlot({ width: 330, height: 140, scales: { x: { time: false } }, legend: { show: true },
    axes: [{ label: 't [s]' }, {}], series: [{ label: 't' }].concat(series) }, [[], ...series.map(() => [])], el);
}
const forcePlot = mkPlot(document.getElementById('plot-force'),
  [{ label: 'f_z est.', stroke: '#e33' }, { label: 'f_s learned', stroke: '#1a4' }]);
const speedPlot = mkPlot(document.getElementById('plot-speed'), [{ label: '|v|', stroke: '#36f' }]);
// One point per drawn state (the plots' resolution is the frame rate, 20-60 Hz: 400-1200 points over 20 s).
function addPlotPoint(tS) {
  if (plotData.t.length && tS < plotData.t[plotData.t.length - 1]) for (const k in plotData) plotData[k].length = 0;
  plotData.t.push(tS);
  plotData.fz.push(lastWrench ? lastWrench.force[2] : null);
  plotData.fs.push(lastStatus ? lastStatus.support_force : null);
  const v = lastStatus ? lastStatus.ee_velocity : null;
  plotData.v.push(v ? Math.hypot(v[0], v[1], v[2]) : null);
  plotsStale = true;
}
let lastPlotDraw = 0, plotsStale = false;
function drawPlots(now) {
  if (!plotsStale || now - lastPlotDraw < 200) return;  // redrawn only with new points, at most at 5 Hz
  lastPlotDraw = now;
  plotsStale = false;
  // The points older than the window go in one splice per draw (not one shift per point).
  const t = plotData.t;
  let old = 0;
  while (old < t.length && t[old] < t[t.length - 1] - WINDOW_S) ++old;
  if (old) for (const k in plotData) plotData[k].splice(0, old);
  forcePlot.setData([plotData.t, plotData.fz, plotData.fs]);
  speedPlot.setData([plotData.t, plotData.v]);
}

// --- panel ---
const MODES = ['idle', 'admittance', 'track', 'reconfigure', 'reproduce', 'safe stop'];
const STAGES = ['idle', 'lift', 'carry', 'lower', 'done'];
let lastPanel = 0;
const panelHtml = new Map();
// Writes an element's HTML only when it changed (a write means style, layout and paint of the panel).
function setHtml(id, html) {
  if (panelHtml.get(id) === html) return;
  panelHtml.set(id, html);
  document.getElementById(id).innerHTML = html;
}
function drawPanel(now) {
  if (now - lastPanel < 250) return;
  lastPanel = now;
  const rows = [];
  if (lastStatus) {
    rows.push(['mode', MODES[lastStatus.mode] ?? lastStatus.mode]);
    rows.push(['stage', `${STAGES[lastStatus.stage] ?? lastStatus.stage} (${lastStatus.stage_time_s.toFixed(1)} / ${lastStatus.stage_max_s.toFixed(1)} s)`]);
    rows.push(['models', `lift ${lastStatus.model_versions[0]}, carry ${lastStatus.model_versions[1]}, lower ${lastStatus.model_versions[2]}`]);
    rows.push(['support force', lastStatus.support_force.toFixed(2) + ' N']);
    rows.push(['sigma', lastStatus.sigma.toFixed(3)]);
    rows.push(['safe stop', lastStatus.faulted ? '<span class="fault">yes</span>' : 'no']);
  }
  if (latestState) rows.push(['flange', latestState.ee_pose_task.slice(0, 3).map((v) => v.toFixed(3)).join(', ') + ' m']);
  if (probe.latencyMs.length) {
    const l = probe.latencyMs.slice(-200).sort((a, b) => a - b);
    rows.push(['latency p50/p95', `${l[Math.floor(l.length * 0.5)].toFixed(1)} / ${l[Math.floor(l.length * 0.95)].toFixed(1)} ms`]);
  }
  const ft = probe.frameTimes;
  if (ft.length > 10) rows.push(['fps', (1000 * (ft.length - 1) / (ft[ft.length - 1] - ft[0])).toFixed(0)]);
  setHtml('task', rows.map(([k, v]) => `<tr><td>${k}</td><td>${v}</td></tr>`).join(''));
  const active = [...faults.values()].filter((f) => f.active);
  const esc = (t) => String(t).replace(/&/g, '&amp;').replace(/</g, '&lt;');
  setHtml('faults', active.length ? `<span class="fault">${active.map((f) => esc(`${f.source}: ${f.reason} (${f.detail})`)).join('; ')}</span>` : 'none');
  setHtml('health', [...health.values()].map((h) => {
    let rej = 0;
    for (let i = 0; i < h.num_channels; ++i) rej += h.rejected_decode[i] + h.rejected_invalid[i];
    const age = (Date.now() - h.seen) / 1000;
    return `<tr><td>${h.process}</td><td>up ${h.uptime_s.toFixed(0)} s, ${h.num_channels} ch, ` +
      `<span class="${rej ? 'fault' : ''}">${rej} rejected</span>, faults ${h.active_faults}` +
      `${age > 3 ? ' <span class="fault">(silent ' + age.toFixed(0) + ' s)</span>' : ''}</td></tr>`;
  }).join(''));
}

// --- Foxglove WebSocket client ---
// What the page draws: the GMM's ellipses and goal come in /scene (the viewer builds them from GMM_MODEL).
const WANT = ['STATE', 'WRENCH_ESTIMATE', 'TASK_STATUS', 'FAULT', 'HEALTH', '/scene'];
let ws = null;
const bySub = new Map();
function connect() {
  ws = new WebSocket(`ws://${location.host}/`, ['foxglove.websocket.v1']);
  ws.binaryType = 'arraybuffer';
  let nextSub = 1;
  ws.onopen = () => { probe.connected = true; document.getElementById('status').textContent = 'connected to ' + location.host; };
  ws.onclose = () => {
    probe.connected = false;
    document.getElementById('status').textContent = 'disconnected; retrying...';
    bySub.clear();
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => {
    if (typeof ev.data === 'string') {
      const m = JSON.parse(ev.data);
      if (m.op === 'advertise') {
        const subs = [];
        for (const c of m.channels) {
          // The robot's prefix, if any, is before the name: match on the suffix.
          const want = WANT.find((w) => c.topic === w || c.topic.endsWith('_' + w) && !c.topic.startsWith('/'));
          if (want) { const id = nextSub++; bySub.set(id, want); subs.push({ id, channelId: c.id }); }
        }
        if (subs.length) ws.send(JSON.stringify({ op: 'subscribe', subscriptions: subs }));
      } else if (m.op === 'status') {
        document.getElementById('status').textContent = m.message;
      }
      return;
    }
    const dv = new DataView(ev.data);
    if (dv.getUint8(0) !== 1) return;
    const topic = bySub.get(dv.getUint32(1, true));
    if (paused && topic !== 'HEALTH' && topic !== 'FAULT') return;
    const bytes = new Uint8Array(ev.data, 13);
    if (COALESCED.has(topic)) {
      pending.set(topic, { bytes, recvNs: dv.getBigUint64(5, true), arriveMs: performance.timeOrigin + performance.now() });
      if (topic === 'STATE') ++probe.states;
      return;
    }
    const m = decode(bytes);
    if (topic === 'FAULT') faults.set(m.source + '/' + m.code, m);
    else if (topic === 'HEALTH') { m.seen = Date.now(); health.set(m.process + '/' + m.pid, m); }
  };
}

// Decodes the latest message of each coalesced topic (once per frame); true when there is something new to draw.
function takePending() {
  let changed = false;
  const w = pending.get('WRENCH_ESTIMATE'), st = pending.get('TASK_STATUS'), sc = pending.get('/scene');
  if (w) lastWrench = decode(w.bytes);
  if (st) lastStatus = decode(st.bytes);
  if (sc) { drawer.update(decode(sc.bytes)); changed = true; }
  const s = pending.get('STATE');
  pending.clear();
  if (s) {
    const m = decode(s.bytes);
    if (applyState(m)) {
      latestState = m;
      addPlotPoint(m.utime / 1e6);
      // Bus-to-page: the viewer's receipt (wall clock, in the message frame) to the frame that shows it; of which
      // transport: the receipt to the page's onmessage.
      push(probe.latencyMs, performance.timeOrigin + performance.now() - Number(s.recvNs) / 1e6);
      push(probe.transportMs, s.arriveMs - Number(s.recvNs) / 1e6);
      ++probe.rendered;
      changed = true;
    } else {
      pending.set('STATE', s);  // the robot model is not loaded yet: keep it for the next frame
    }
  }
  return changed;
}
connect();

// --- pause, log controls ---
document.getElementById('pause').onclick = (e) => {
  paused = !paused;
  pending.clear();
  e.target.textContent = paused ? 'resume view' : 'pause view';
};
let log = null;
async function playback(req) {
  const r = await fetch('api/playback', req ? { method: 'POST', body: JSON.stringify(req) } : {});
  log = await r.json();
  if (log.mode !== 'log') return;
  document.getElementById('logctl').hidden = false;
  document.getElementById('play').textContent = log.playing ? 'pause' : 'play';
  document.getElementById('speed').value = String(log.speed);
  const span = Math.max(1, log.end_us - log.start_us);
  if (!seeking) document.getElementById('seek').value = String(Math.round(1000 * (log.t_us - log.start_us) / span));
  document.getElementById('logtime').textContent = `${((log.t_us - log.start_us) / 1e6).toFixed(1)} / ${(span / 1e6).toFixed(1)} s`;
}
let seeking = false;
document.getElementById('play').onclick = () => playback({ play: !log.playing });
document.getElementById('speed').onchange = (e) => playback({ speed: Number(e.target.value) });
const seek = document.getElementById('seek');
seek.oninput = () => { seeking = true; };
seek.onchange = () => {
  seeking = false;
  playback({ seek_us: log.start_us + (log.end_us - log.start_us) * Number(seek.value) / 1000 });
};
playback();
setInterval(() => { if (log && log.mode === 'log') playback(); }, 500);
window.cocarryPlayback = playback;

// --- the frame loop ---
// At most MAX_FPS frames/s (?max_fps=N, 0: every animation frame): with software rendering a frame costs 10-15 ms
// of CPU in the browser, so drawing at the display's 60 Hz took most of a core from the processes on the bus.
// Half a display interval of slack keeps every other 60 Hz tick for 30 fps.
const MAX_FPS = Number(new URLSearchParams(location.search).get('max_fps') ?? 30);
const MIN_FRAME_MS = MAX_FPS > 0 ? 1000 / MAX_FPS - 1000 / 120 : 0;
let lastFrame = -Infinity;
function frame(now) {
  requestAnimationFrame(frame);
  if (now - lastFrame >= MIN_FRAME_MS) {
    if (takePending()) dirty = true;
    if (controls.update()) dirty = true;
    if (dirty) {
      dirty = false;
      lastFrame = now;
      renderer.render(scene, camera);
      probe.drawCalls = renderer.info.render.calls;
      ++probe.frames;
      push(probe.frameTimes, now);
    }
  }
  drawPanel(now);
  drawPlots(now);
}
requestAnimationFrame(frame);
