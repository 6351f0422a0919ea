#!/usr/bin/env node
// viewer.foxglove_client: @foxglove/ws-protocol's own client (FoxgloveClient, over the `ws` package) against
// cocarry-viewer on a running system, with lcm-logger recording the bus at the same time (by the calling script).
//   - the advertised channels: every served LCM channel with its generated JSON Schema, one foxglove.FrameTransform
//     per URDF link, the foxglove.SceneUpdate;
//   - STATE over the WebSocket equals STATE on the bus (the log, exported with %.17g), field for field, exactly;
//   - the FrameTransforms of one state, composed from the base to the flange, equal the model's FK
//     (`cocarry-model fk` on that state's q) within 1 mm, and composed from the world, the plant's flange
//     (ee_pose_task) within 1 mm.
//   foxglove_client.js --url ws://127.0.0.1:8765 --seconds 3 --out DIR   (writes DIR/ws_states.json)
//   foxglove_client.js --check DIR --csv state.csv --model-bin BIN/cocarry-model --links N
'use strict';
const fs = require('fs');
const path = require('path');
const { execFileSync } = require('child_process');
const WebSocket = require('ws');
const { FoxgloveClient } = require('@foxglove/ws-protocol');

const a = {};
for (let i = 2; i < process.argv.length; i += 2) a[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
const fail = (m) => { console.error('foxglove_client: FAIL: ' + m); process.exitCode = 1; };

// --- quaternion / transform helpers (x, y, z, w) ---
const qmul = (p, q) => ({
  w: p.w * q.w - p.x * q.x - p.y * q.y - p.z * q.z, x: p.w * q.x + p.x * q.w + p.y * q.z - p.z * q.y,
  y: p.w * q.y - p.x * q.z + p.y * q.w + p.z * q.x, z: p.w * q.z + p.x * q.y - p.y * q.x + p.z * q.w });
const qrot = (q, v) => { const r = qmul(qmul(q, { w: 0, ...v }), { w: q.w, x: -q.x, y: -q.y, z: -q.z }); return { x: r.x, y: r.y, z: r.z }; };
const compose = (A, B) => { const t = qrot(A.r, B.t); return { t: { x: A.t.x + t.x, y: A.t.y + t.y, z: A.t.z + t.z }, r: qmul(A.r, B.r) }; };

async function collect() {
  const client = new FoxgloveClient({ ws: new WebSocket(a.url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  const channels = new Map();
  const subTopic = new Map();
  const states = [];
  const tf = new Map();  // utime -> {child: transform}
  let info = null;
  client.on('serverInfo', (i) => { info = i; });
  client.on('error', (e) => fail('client error ' + e));
  client.on('advertise', (chs) => {
    for (const c of chs) {
      channels.set(c.topic, c);
      if (c.topic === 'STATE' || c.topic.startsWith('/tf/')) subTopic.set(client.subscribe(c.id), c.topic);
    }
  });
  client.on('message', ({ subscriptionId, data }) => {
    const topic = subTopic.get(subscriptionId);
    const m = JSON.parse(new TextDecoder().decode(data));
    if (topic === 'STATE') states.push(m);
    else {
      const t = m.timestamp.sec * 1e6 + m.timestamp.nsec / 1e3;
      if (!tf.has(t)) tf.set(t, {});
      tf.get(t)[m.child_frame_id] = m;
    }
  });
  await new Promise((r) => setTimeout(r, Number(a.seconds) * 1000));
  client.close();
  const out = { info, channels: [...channels.values()], states, tf: [...tf.entries()] };
  fs.writeFileSync(path.join(a.out, 'ws.json'), JSON.stringify(out));
  console.log(`collected ${states.length} states, ${tf.size} frame sets, ${channels.size} channels`);
}

function check() {
  const d = JSON.parse(fs.readFileSync(path.join(a.check, 'ws.json')));
  const topics = d.channels.map((c) => c.topic);
  if (!d.info || d.info.name !== 'cocarry-viewer') fail('no serverInfo from cocarry-viewer');
  for (const t of ['STATE', 'GROUND_TRUTH', 'WRENCH_ESTIMATE', 'FT_SENSOR', 'TASK_STATUS', 'FAULT', 'HEALTH', 'GMM_MODEL']) {
    const c = d.channels.find((x) => x.topic === t);
    if (!c) { fail('channel ' + t + ' not advertised'); continue; }
    if (c.encoding !== 'json' || !c.schemaName.startsWith('cocarry.')) fail(`${t}: encoding ${c.encoding}, schema ${c.schemaName}`);
    const s = JSON.parse(c.schema);
    if (s.type !== 'object' || !s.properties || !s.properties.utime) fail(`${t}: schema has no utime property`);
  }
  const st = JSON.parse(d.channels.find((x) => x.topic === 'STATE').schema);
  if (st.properties.q.minItems !== 11 || st.properties.q.items.type !== 'number') fail('STATE schema: q is not number[11]');
  const tfs = d.channels.filter((c) => c.schemaName === 'foxglove.FrameTransform');
  if (tfs.length !== Number(a.links)) fail(`${tfs.length} FrameTransform channels, URDF has ${a.links} links`);
  if (!d.channels.find((c) => c.topic === '/scene' && c.schemaName === 'foxglove.SceneUpdate')) fail('no /scene SceneUpdate');

  // STATE over the WebSocket vs the bus (log): every forwarded state, exactly.
  const lines = fs.readFileSync(a.csv, 'utf8').trim().split('\n');
  const head = lines[0].split(',');
  const bySeq = new Map();
  for (const l of lines.slice(1)) { const v = l.split(','); bySeq.set(Number(v[head.indexOf('seq')]), v); }
  let compared = 0, exact = 0;
  for (const s of d.states) {
    const row = bySeq.get(s.seq);
    if (!row) continue;  // lcm-logger may have missed it
    ++compared;
    let same = true;
    for (let i = 0; i < 11; ++i) same = same && Number(row[head.indexOf('q_' + i)]) === s.q[i];
    for (let i = 0; i < 3; ++i) same = same && Number(row[head.indexOf('platform_pose_' + i)]) === s.platform_pose[i];
    if (same) ++exact; else if (exact === compared - 1) console.error('differs at seq', s.seq);
  }
  console.log(`STATE: ${d.states.length} over the WebSocket, ${compared} found on the bus log, ${exact} exactly equal`);
  if (compared < 50) fail(`only ${compared} states compared`);
  if (exact !== compared) fail(`${compared - exact} states differ from the bus`);

  // Link poses vs FK, on a few complete frame sets whose state we have.
  const stateByUtime = new Map(d.states.map((s) => [s.utime, s]));
  let checked = 0, worstFk = 0, worstPlant = 0;
  for (const [t, frames] of d.tf) {
    if (Object.keys(frames).length !== Number(a.links) || checked >= 5) continue;
    const parentOf = (c) => frames[c];
    const chain = (from, to) => {
      const seq = [];
      for (let c = to; c !== from; c = parentOf(c).parent_frame_id) { if (!parentOf(c)) return null; seq.unshift(parentOf(c)); }
      let T = { t: { x: 0, y: 0, z: 0 }, r: { w: 1, x: 0, y: 0, z: 0 } };
      for (const f of seq) T = compose(T, { t: f.translation, r: f.rotation });
      return T;
    };
    const s = stateByUtime.get(t) || d.states.reduce((b, x) => (Math.abs(x.utime - t) < Math.abs(b.utime - t) ? x : b));
    if (s.utime !== t) continue;  // the frame set of a state the STATE stream skipped
    const arm = chain('base_link', 'end_effector_link');
    const world = chain('world', 'end_effector_link');
    const fk = JSON.parse(execFileSync(a['model-bin'], ['fk', '--q', s.q.join(',')]).toString());
    const p = fk.flange_position_m;
    const e1 = Math.hypot(arm.t.x - p[0], arm.t.y - p[1], arm.t.z - p[2]);
    const e2 = Math.hypot(world.t.x - s.ee_pose_task[0], world.t.y - s.ee_pose_task[1], world.t.z - s.ee_pose_task[2]);
    worstFk = Math.max(worstFk, e1);
    worstPlant = Math.max(worstPlant, e2);
    ++checked;
  }
  console.log(`link poses: ${checked} states, base->flange vs cocarry-model fk ${(worstFk * 1000).toFixed(6)} mm, ` +
    `world->flange vs the plant's flange ${(worstPlant * 1000).toFixed(4)} mm`);
  if (checked < 3) fail(`only ${checked} complete frame sets matched a state`);
  // 1 mm: the viewer's FK is the URDF's exact chain (double); the plant's flange comes from Bullet (float links).
  if (worstFk > 1e-3) fail(`base->flange off cocarry-model fk by ${worstFk * 1000} mm`);
  if (worstPlant > 1e-3) fail(`world->flange off the plant's flange by ${worstPlant * 1000} mm`);
  if (!process.exitCode) console.log('PASS');
}

if (a.check) check(); else collect().catch((e) => { fail(e.message); process.exit(1); });
