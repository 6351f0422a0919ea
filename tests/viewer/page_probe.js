#!/usr/bin/env node
// Loads the viewer's page in headless Chromium (Debian's chromium, driven over the DevTools protocol with the `ws`
// package), lets it run, reads the page's probe (window.cocarryProbe) and saves a screenshot. Checks:
//   - the rendered flange (urdf-loader's end_effector_link after the state's joints and platform pose are applied)
//     is within --max-flange-mm of the plant's flange in the same state (robot_state_t.ee_pose_task);
//   - frames are drawn at --min-fps or more;
//   - bus-to-page latency (the viewer's receipt of a STATE to the animation frame that draws it) p95 <= --max-p95-ms.
// With --log-controls: exercises the log playback (pause, speed, seek) through the page's own controls' API.
// Prints one JSON line with the measured figures; exit 0 when every check passes, 1 otherwise.
//   page_probe.js --url http://127.0.0.1:8765/ --seconds 8 --screenshot out.png
'use strict';
const { spawn } = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');
const http = require('http');
const WebSocket = require('ws');

const args = { url: 'http://127.0.0.1:8765/', seconds: 8, screenshot: '', 'min-fps': 20, 'max-p95-ms': 100,
  'max-flange-mm': 5, 'min-states': 50, 'log-controls': false, 'rate-report-only': false, profile: '', trace: '', 'gpu-compositing': false, width: 1100, height: 700, chromium: 'chromium' };
for (let i = 2; i < process.argv.length; ++i) {
  const k = process.argv[i].replace(/^--/, '');
  if (!(k in args)) { console.error(`page_probe: unknown option --${k}`); process.exit(2); }
  if (typeof args[k] === 'boolean') args[k] = true; else args[k] = process.argv[++i];
}
const num = (k) => Number(args[k]);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
function fail(msg) { console.error('page_probe: FAIL: ' + msg); process.exitCode = 1; }

function getJson(url) {
  return new Promise((res, rej) => {
    http.get(url, (r) => { let b = ''; r.on('data', (d) => (b += d)); r.on('end', () => { try { res(JSON.parse(b)); } catch (e) { rej(e); } }); }).on('error', rej);
  });
}

// The pids of a process and all its descendants (from /proc).
function chromiumPids(root) {
  const children = new Map();
  for (const d of fs.readdirSync('/proc')) {
    if (!/^\d+$/.test(d)) continue;
    try {
      const st = fs.readFileSync(`/proc/${d}/stat`, 'utf8');
      const ppid = Number(st.slice(st.lastIndexOf(')') + 2).split(' ')[1]);
      if (!children.has(ppid)) children.set(ppid, []);
      children.get(ppid).push(Number(d));
    } catch (e) { /* gone */ }
  }
  const out = [], todo = [root];
  while (todo.length) { const p = todo.pop(); out.push(p); todo.push(...(children.get(p) || [])); }
  return out;
}

async function main() {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'cocarry-chromium-'));
  // At a higher priority when root (as the pipeline's logger): the test measures the page's frame rate and
  // latency, which on a shared 2-core machine depend on getting the CPU on time.
  const niceArgs = process.getuid && process.getuid() === 0 ? ['-n', '-10', args.chromium] : [args.chromium];
  // No GPU here: WebGL runs on SwiftShader (ANGLE's software GL), and the page is composited by Skia's software
  // compositor (--disable-gpu-compositing, the classic headless mode's default) instead of through SwiftShader too.
  // Compositing a 1100x700 frame through SwiftShader took 21-29 ms of CPU per frame (its worker threads), software
  // compositing 4 ms (docs/viewer.md, "Frame rate and latency"); --gpu-compositing restores the GPU path to compare.
  const chrome = spawn('nice', [...niceArgs,
    '--headless=new', '--no-sandbox', '--disable-dev-shm-usage', '--no-first-run', '--no-default-browser-check',
    '--mute-audio', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
    ...(args['gpu-compositing'] ? [] : ['--disable-gpu-compositing']),
    '--disable-background-timer-throttling', '--disable-renderer-backgrounding', '--disable-backgrounding-occluded-windows',
    `--window-size=${args.width},${args.height}`, `--user-data-dir=${profile}`, '--remote-debugging-port=0',
    '--remote-debugging-address=127.0.0.1', 'about:blank'], { stdio: ['ignore', 'ignore', 'pipe'] });
  // Chromium sets its own threads' priorities (its renderer's main thread, SwiftShader's workers at nice 0), which
  // undoes the nice above for exactly the threads that draw: every second, each of its threads is set to it again.
  let renice = null;
  if (niceArgs.length > 1) {
    const setAll = () => {
      for (const pid of chromiumPids(chrome.pid)) {
        let tids = [];
        try { tids = fs.readdirSync(`/proc/${pid}/task`); } catch (e) { continue; }
        for (const tid of tids) try { os.setPriority(Number(tid), -10); } catch (e) { /* gone */ }
      }
    };
    renice = setInterval(setAll, 1000);
  }
  const cleanup = () => {
    if (renice) clearInterval(renice);
    try { chrome.kill('SIGKILL'); } catch (e) { /* gone */ }
    // Chromium's children may still be writing the profile: best effort, /tmp is cleaned anyway.
    try { fs.rmSync(profile, { recursive: true, force: true, maxRetries: 5 }); } catch (e) { /* left in /tmp */ }
  };
  process.on('exit', cleanup);
  const port = await new Promise((res, rej) => {
    let err = '';
    const t = setTimeout(() => rej(new Error('chromium did not start (no DevTools port in 30 s): ' + err.slice(-500))), 30000);
    chrome.stderr.on('data', (d) => {
      err += d;
      const m = err.match(/DevTools listening on ws:\/\/127\.0\.0\.1:(\d+)\//);
      if (m) { clearTimeout(t); res(Number(m[1])); }
    });
    chrome.on('exit', (c) => rej(new Error(`chromium exited ${c}: ${err.slice(-500)}`)));
  });
  const targets = await getJson(`http://127.0.0.1:${port}/json/list`);
  const page = targets.find((t) => t.type === 'page');
  const cdp = new WebSocket(page.webSocketDebuggerUrl, { perMessageDeflate: false });
  await new Promise((r, j) => { cdp.on('open', r); cdp.on('error', j); });
  let nextId = 1;
  const pending = new Map();
  const consoleLines = [];
  cdp.on('message', (d) => {
    const m = JSON.parse(d);
    if (m.id && pending.has(m.id)) { pending.get(m.id)(m); pending.delete(m.id); }
    if (m.method === 'Runtime.consoleAPICalled') consoleLines.push(m.params.args.map((a) => a.value ?? a.description).join(' '));
    if (m.method === 'Runtime.exceptionThrown') consoleLines.push('EXCEPTION ' + JSON.stringify(m.params.exceptionDetails).slice(0, 400));
  });
  const send = (method, params = {}) => new Promise((res, rej) => {
    const id = nextId++;
    pending.set(id, (m) => (m.error ? rej(new Error(method + ': ' + JSON.stringify(m.error))) : res(m.result)));
    cdp.send(JSON.stringify({ id, method, params }));
  });
  const evaluate = async (expr) => {
    const r = await send('Runtime.evaluate', { expression: expr, returnByValue: true, awaitPromise: true });
    if (r.exceptionDetails) throw new Error('evaluate: ' + JSON.stringify(r.exceptionDetails).slice(0, 400));
    return r.result.value;
  };
  await send('Runtime.enable');
  await send('Page.enable');
  await send('Page.navigate', { url: args.url });
  // Wait for the page to connect and draw states.
  const t0 = Date.now();
  for (;;) {
    const st = await evaluate('window.cocarryProbe ? window.cocarryProbe.rendered : -1').catch(() => -1);
    if (st > 5) break;
    if (Date.now() - t0 > 90000) {
      console.error(consoleLines.join('\n'));
      const pr = await evaluate('JSON.stringify({probe: window.cocarryProbe && {states: window.cocarryProbe.states, rendered: window.cocarryProbe.rendered, frames: window.cocarryProbe.frames, connected: window.cocarryProbe.connected}, robot: !!window.cocarryRobot})').catch((e) => String(e));
      throw new Error('the page drew no state within 90 s: ' + pr);
    }
    await sleep(200);
  }
  // Measure over a window: reset the probe's arrays, wait, read.
  await evaluate('(() => { const p = window.cocarryProbe; p.latencyMs.length = 0; p.transportMs.length = 0; p.flangeErrM.length = 0; p.frameTimes.length = 0; p.frames0 = p.frames; p.rendered0 = p.rendered; p.t0 = performance.now(); return 1; })()');
  let controlsOk = true;
  if (args['log-controls']) {
    // Pause, change speed, seek, and play again: the log's status must follow each request.
    const st0 = await evaluate('fetch("api/playback").then(r => r.json())');
    const paused = await evaluate('window.cocarryPlayback({play: false}).then(() => fetch("api/playback")).then(r => r.json())');
    await sleep(600);
    const paused2 = await evaluate('fetch("api/playback").then(r => r.json())');
    const fast = await evaluate('window.cocarryPlayback({speed: 8}).then(() => fetch("api/playback")).then(r => r.json())');
    const mid = st0.start_us + 0.5 * (st0.end_us - st0.start_us);
    const seeked = await evaluate(`window.cocarryPlayback({seek_us: ${mid}}).then(() => fetch("api/playback")).then(r => r.json())`);
    const bad = await evaluate('fetch("api/playback", {method: "POST", body: JSON.stringify({speed: 100})}).then(r => r.status)');
    const slow = await evaluate('window.cocarryPlayback({speed: 1, play: true}).then(() => fetch("api/playback")).then(r => r.json())');
    const checks = [
      [st0.mode === 'log', 'mode is log'],
      [paused.playing === false && Math.abs(paused2.t_us - paused.t_us) < 1000, 'pause holds the time'],
      [fast.speed === 8, 'speed 8x'],
      [Math.abs(seeked.t_us - mid) < 50000, `seek to the middle (${seeked.t_us} vs ${mid})`],
      [bad === 400, 'speed 100x refused with 400'],
      [slow.playing === true && slow.speed === 1, 'play again at 1x'],
    ];
    for (const [ok, what] of checks) if (!ok) { controlsOk = false; fail('log controls: ' + what); }
  }
  // --profile FILE: a CPU profile of the page's main thread over the window (DevTools' .cpuprofile format), and a
  // summary of self time by function on stderr: where the page's per-frame time goes.
  if (args.profile) { await send('Profiler.enable'); await send('Profiler.setSamplingInterval', { interval: 500 }); await send('Profiler.start'); }
  // --trace FILE: a Chromium trace (all processes: renderer, GPU, compositor) over the window, for chrome://tracing.
  const traceEvents = [];
  let traceDone = null;
  if (args.trace) {
    cdp.on('message', (d) => {
      const m = JSON.parse(d);
      if (m.method === 'Tracing.dataCollected') traceEvents.push(...m.params.value);
      if (m.method === 'Tracing.tracingComplete' && traceDone) traceDone();
    });
    await send('Tracing.start', { transferMode: 'ReportEvents', traceConfig: { includedCategories: ['toplevel', 'viz', 'gpu', 'cc', 'blink', 'benchmark', 'devtools.timeline', 'disabled-by-default-devtools.timeline'] } });
  }
  await sleep(num('seconds') * 1000);
  if (args.trace) {
    const done = new Promise((r) => { traceDone = r; });
    await send('Tracing.end');
    await done;
    fs.writeFileSync(args.trace, JSON.stringify({ traceEvents }));
  }
  if (args.profile) {
    const { profile: prof } = await send('Profiler.stop');
    fs.writeFileSync(args.profile, JSON.stringify(prof));
    const dt = new Map(), self = new Map();
    for (let i = 0; i < prof.samples.length; ++i) dt.set(prof.samples[i], (dt.get(prof.samples[i]) || 0) + (prof.timeDeltas[i] || 0));
    let total = 0;
    for (const n of prof.nodes) {
      const cf = n.callFrame;
      const key = `${cf.functionName || '(anon)'} ${cf.url.split('/').slice(-1)[0]}:${cf.lineNumber + 1}`;
      const us = dt.get(n.id) || 0;
      total += us;
      self.set(key, (self.get(key) || 0) + us);
    }
    const top = [...self.entries()].sort((a, b) => b[1] - a[1]).slice(0, 40);
    console.error(`page_probe: profile ${(total / 1e6).toFixed(2)} s sampled; self time, top 40:`);
    for (const [k, us] of top) console.error(`  ${(us / 1000).toFixed(0).padStart(7)} ms ${(100 * us / total).toFixed(1).padStart(5)} %  ${k}`);
  }
  const p = await evaluate(`(() => { const p = window.cocarryProbe; return { frames: p.frames - p.frames0,
    rendered: p.rendered - p.rendered0, dt: (performance.now() - p.t0) / 1000, lat: p.latencyMs.slice(), tr: p.transportMs.slice(), err: p.flangeErrM.slice(), calls: p.drawCalls }; })()`);
  const lat = p.lat.slice().sort((a, b) => a - b);
  const tr = p.tr.slice().sort((a, b) => a - b);
  const q = (a, f) => (a.length ? a[Math.min(a.length - 1, Math.floor(f * a.length))] : NaN);
  const result = {
    seconds: Number(p.dt.toFixed(2)), fps: Number((p.frames / p.dt).toFixed(1)), states_drawn: p.rendered,
    latency_ms_p50: Number(q(lat, 0.5).toFixed(2)), latency_ms_p95: Number(q(lat, 0.95).toFixed(2)),
    latency_ms_max: Number((lat[lat.length - 1] ?? NaN).toFixed(2)),
    // Of the latency: the viewer's receipt to the page's onmessage (the rest is the wait for the next frame).
    transport_ms_p50: Number(q(tr, 0.5).toFixed(2)), transport_ms_p95: Number(q(tr, 0.95).toFixed(2)), draw_calls: p.calls,
    flange_err_mm_max: Number((1000 * Math.max(...p.err)).toFixed(4)), flange_samples: p.err.length,
    log_controls: args['log-controls'] ? controlsOk : undefined,
  };
  if (args.screenshot) {
    const shot = await send('Page.captureScreenshot', { format: 'png' });
    fs.writeFileSync(args.screenshot, Buffer.from(shot.data, 'base64'));
    result.screenshot = args.screenshot;
  }
  console.log(JSON.stringify(result));
  if (p.rendered < num('min-states')) fail(`only ${p.rendered} states drawn in ${p.dt} s (want >= ${args['min-states']})`);
  // --rate-report-only: fps and latency are printed, not asserted (browser.sh says when, and why).
  if (args['rate-report-only']) {
    if (!(result.fps >= num('min-fps'))) console.error(`page_probe: NOT MET (reported only): fps ${result.fps} < ${args['min-fps']}`);
    if (!(result.latency_ms_p95 <= num('max-p95-ms')))
      console.error(`page_probe: NOT MET (reported only): latency p95 ${result.latency_ms_p95} ms > ${args['max-p95-ms']} ms`);
  } else {
    if (!(result.fps >= num('min-fps'))) fail(`fps ${result.fps} < ${args['min-fps']}`);
    if (!(result.latency_ms_p95 <= num('max-p95-ms'))) fail(`latency p95 ${result.latency_ms_p95} ms > ${args['max-p95-ms']} ms`);
  }
  if (!(p.err.length > 0 && result.flange_err_mm_max <= num('max-flange-mm')))
    fail(`rendered flange off by ${result.flange_err_mm_max} mm (> ${args['max-flange-mm']} mm) over ${p.err.length} states`);
  const ex = consoleLines.filter((l) => l.startsWith('EXCEPTION'));
  if (ex.length) fail('page exceptions: ' + ex.join('\n'));
  cdp.close();
  cleanup();
  process.exit(process.exitCode || 0);
}
main().catch((e) => { console.error('page_probe: ' + e.message); process.exit(1); });
