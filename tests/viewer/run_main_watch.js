#!/usr/bin/env node
// viewer.run_main's watcher: a Foxglove WebSocket client (@foxglove/ws-protocol) on the viewer that
// `tools/run-main.sh --viewer` serves, connected for the whole job. It subscribes to STATE and TASK_STATUS and
// records, per plant run (a run is recognised by STATE.seq starting again: every plant process counts from 0), the
// wall-clock window, the number of states received and the longest silence between two of them; and the modes and
// reproduction stages TASK_STATUS showed. It ends when the viewer closes the connection (run-main stops the viewer
// when the job ends) or on SIGTERM, and writes the summary as JSON.
//   run_main_watch.js --url ws://127.0.0.1:8765 --out summary.json [--connect-s 120]
'use strict';
const fs = require('fs');
const WebSocket = require('ws');
const { FoxgloveClient } = require('@foxglove/ws-protocol');

const a = { url: 'ws://127.0.0.1:8765', out: 'summary.json', 'connect-s': '120' };
for (let i = 2; i < process.argv.length; i += 2) {
  const k = process.argv[i].replace(/^--/, '');
  if (!(k in a)) { console.error(`run_main_watch: unknown option --${k}`); process.exit(2); }
  a[k] = process.argv[i + 1];
}
const nowS = () => Number(process.hrtime.bigint()) / 1e9;
const t0 = nowS();
const runs = [];           // {start_s, end_s, states, max_gap_s, last_seq}
const modes = new Set();
const stages = new Set();
let statusCount = 0;
let connectedAt = null;
let written = false;

function onState(m) {
  const t = nowS() - t0;
  let r = runs[runs.length - 1];
  // A new plant run: seq restarts (every plant counts from 0), or the first state.
  if (!r || m.seq < r.last_seq) {
    r = { start_s: t, end_s: t, states: 0, max_gap_s: 0, last_seq: -1, first_seq: m.seq };
    runs.push(r);
  } else {
    r.max_gap_s = Math.max(r.max_gap_s, t - r.end_s);
  }
  r.end_s = t;
  r.states += 1;
  r.last_seq = m.seq;
}

function write() {
  if (written) return;
  written = true;
  const summary = {
    connected_after_s: connectedAt, watched_s: nowS() - t0, runs, task_status: statusCount,
    modes: [...modes].sort(), stages: [...stages].sort(),
  };
  fs.writeFileSync(a.out, JSON.stringify(summary, null, 1));
  console.log(`run_main_watch: ${runs.length} plant runs, ${runs.reduce((s, r) => s + r.states, 0)} states, ` +
              `${statusCount} task statuses, modes ${summary.modes}, stages ${summary.stages}`);
}

function connect() {
  const ws = new WebSocket(a.url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  ws.on('error', () => {});  // reported through 'close' below
  const client = new FoxgloveClient({ ws });
  const topicOf = new Map();
  client.on('open', () => { if (connectedAt === null) connectedAt = nowS() - t0; });
  client.on('advertise', (chs) => {
    for (const c of chs) if (c.topic === 'STATE' || c.topic === 'TASK_STATUS') topicOf.set(client.subscribe(c.id), c.topic);
  });
  client.on('message', ({ subscriptionId, data }) => {
    const m = JSON.parse(new TextDecoder().decode(data));
    if (topicOf.get(subscriptionId) === 'STATE') onState(m);
    else { ++statusCount; modes.add(m.mode); stages.add(m.stage); }
  });
  client.on('close', () => {
    if (connectedAt === null && nowS() - t0 < Number(a['connect-s'])) { setTimeout(connect, 200); return; }
    write();
    process.exit(connectedAt === null ? 1 : 0);
  });
}
process.on('SIGTERM', () => { write(); process.exit(0); });
connect();
