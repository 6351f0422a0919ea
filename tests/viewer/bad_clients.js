#!/usr/bin/env node
// viewer.bad_input's clients: malformed WebSocket frames, bad requests, a client that never reads, 50 clients at
// once; then a fresh client must still get STATE promptly. Prints what it saw; exit 1 if a check fails.
//   bad_clients.js --port 8765 [--phase all|frames|requests|stuck|many|fresh]
'use strict';
const net = require('net');
const crypto = require('crypto');
const WebSocket = require('ws');

const a = { port: '8765', phase: 'all', stuck_s: '8' };
for (let i = 2; i < process.argv.length; i += 2) a[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
const PORT = Number(a.port);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
let failed = false;
const fail = (m) => { console.error('bad_clients: FAIL: ' + m); failed = true; };
const SUB = 'foxglove.websocket.v1';

/// A raw TCP client that completes the WebSocket handshake and then does whatever the caller writes.
function rawClient() {
  return new Promise((res, rej) => {
    const s = net.connect(PORT, '127.0.0.1');
    const key = crypto.randomBytes(16).toString('base64');
    let buf = Buffer.alloc(0);
    s.once('connect', () => s.write(`GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n` +
      `Sec-WebSocket-Key: ${key}\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: ${SUB}\r\n\r\n`));
    const onData = (d) => {
      buf = Buffer.concat([buf, d]);
      const end = buf.indexOf('\r\n\r\n');
      if (end < 0) return;
      s.removeListener('data', onData);
      if (!/^HTTP\/1\.1 101/.test(buf.toString())) return rej(new Error('handshake refused: ' + buf.toString().split('\r\n')[0]));
      s.leftover = buf.subarray(end + 4);  // frames that came with the handshake's answer
      res(s);
    };
    s.on('data', onData);
    s.on('error', rej);
  });
}
/// A masked client frame.
function frame(opcode, payload, { fin = true, mask = true, lenOverride = null } = {}) {
  const p = Buffer.from(payload);
  const head = [((fin ? 0x80 : 0) | opcode)];
  const len = lenOverride ?? p.length;
  let ext = Buffer.alloc(0);
  if (lenOverride !== null && lenOverride > 0xffff) { head.push((mask ? 0x80 : 0) | 127); ext = Buffer.alloc(8); ext.writeBigUInt64BE(BigInt(len)); }
  else if (len > 125) { head.push((mask ? 0x80 : 0) | 126); ext = Buffer.alloc(2); ext.writeUInt16BE(len); }
  else head.push((mask ? 0x80 : 0) | len);
  const m = crypto.randomBytes(4);
  const body = mask ? Buffer.from(p.map((b, i) => b ^ m[i % 4])) : p;
  return Buffer.concat([Buffer.from(head), ext, mask ? m : Buffer.alloc(0), body]);
}
const closedWithin = (s, ms) => new Promise((r) => { const t = setTimeout(() => r(false), ms); s.on('close', () => { clearTimeout(t); r(true); }); s.on('error', () => {}); s.resume(); });

/// A well-behaved Foxglove client (plain ws) that subscribes to `topics` ('*': every channel) and counts STATE.
function goodClient(topics) {
  return new Promise((res, rej) => {
    const ws = new WebSocket(`ws://127.0.0.1:${PORT}/`, [SUB]);
    const c = { ws, count: 0, status: [], latencies: [], closed: false };
    ws.on('message', (d, isBinary) => {
      if (!isBinary) {
        const m = JSON.parse(d.toString());
        if (m.op === 'advertise') {
          const subs = m.channels.filter((ch) => topics.includes('*') || topics.includes(ch.topic)).map((ch, i) => ({ id: i + 1, channelId: ch.id }));
          c.stateSub = subs.find((s) => m.channels.find((ch) => ch.id === s.channelId).topic === 'STATE')?.id;
          ws.send(JSON.stringify({ op: 'subscribe', subscriptions: subs }));
          res(c);
        } else if (m.op === 'status') c.status.push(m);
        return;
      }
      if (d.readUInt32LE(1) !== c.stateSub) return;
      ++c.count;
      const t = Number(d.readBigUInt64LE(5)) / 1e6;
      c.latencies.push(Date.now() - t);
    });
    ws.on('close', () => { c.closed = true; });
    ws.on('error', rej);
  });
}

async function frames() {
  const cases = [
    ['random bytes', () => crypto.randomBytes(4096)],
    ['unmasked text frame', () => frame(1, '{"op":"subscribe"}', { mask: false })],
    ['reserved opcode 3', () => frame(3, 'x')],
    ['2^62-byte frame length', () => frame(2, 'abc', { lenOverride: 2 ** 62 })],
    ['continuation without a start', () => frame(0, 'abc')],
    ['control frame > 125 bytes', () => frame(9, 'p'.repeat(200))],
    ['text that is not UTF-8 / JSON', () => frame(1, Buffer.from([0xff, 0xfe, 0x00, 0x7b]))],
  ];
  // All at once (each on its own connection, as many bad clients would be): a case the server ignores costs the
  // whole 3 s wait, one after the other they took up to 21 s of the test.
  const results = await Promise.all(cases.map(async ([what, bytes]) => {
    const s = await rawClient();
    s.write(bytes());
    const closed = await closedWithin(s, 3000);
    s.destroy();
    return [what, closed];
  }));
  for (const [what, closed] of results)
    console.log(`malformed: ${what}: ${closed ? 'connection closed by the server' : 'ignored (connection kept)'}`);
}

async function requests() {
  const c = await goodClient([]);
  const bad = ['not json', '{"op":"nope"}', '{"op":"subscribe","subscriptions":[{"id":1,"channelId":999999}]}',
    '{"op":"subscribe","subscriptions":"x"}', '{"op":"unsubscribe","subscriptionIds":[42]}',
    '{"op":"advertise","channels":[{"id":1,"topic":"COMMAND","encoding":"json","schemaName":"x"}]}', '[]', '{"op":7}'];
  for (const b of bad) c.ws.send(b);
  c.ws.send(Buffer.from([1, 0, 0, 0, 1, 2, 3]));  // client message data: no client publishing here
  await sleep(1000);
  console.log(`bad requests: ${bad.length + 1} sent, ${c.status.length} status replies (levels ${[...new Set(c.status.map((s) => s.level))]})`);
  if (c.status.length !== bad.length + 1) fail(`expected ${bad.length + 1} status replies, got ${c.status.length}`);
  if (c.closed) fail('the server closed a client for bad requests');
  c.ws.close();
}

/// STATE per second a lone reading client gets now (the reference of the phases below: the forwarding cap, or less
/// when the machine is loaded).
async function referenceRate(seconds = 2, topics = ['STATE']) {
  const c = await goodClient(topics);
  await sleep(seconds * 1000);
  c.ws.close();
  return c.count / seconds;
}

async function stuck() {
  // The reference subscribes to every channel, as the stuck client will: the viewer's encoding work is then the
  // same with and without it, and what differs is only the stuck client itself.
  const r0 = await referenceRate(3, ['*']);
  // Subscribes to everything, then never reads: the server's writes to it block, its queue drops, it is dropped.
  const s = await rawClient();
  let adv = s.leftover;
  if (!adv.includes('"advertise"'))
    await new Promise((r) => { s.resume(); s.on('data', function f(d) { adv = Buffer.concat([adv, d]); if (adv.includes('"advertise"')) { s.removeListener('data', f); r(); } }); });
  const subs = [];
  for (let i = 1; i < 60; ++i) subs.push({ id: i, channelId: i });  // unknown ids are refused, fine
  s.write(frame(1, JSON.stringify({ op: 'subscribe', subscriptions: subs })));
  s.pause();
  const other = await goodClient(['*']);
  const perSecond = [];
  for (let i = 0; i < Number(a.stuck_s); ++i) {
    const before = other.count;
    await sleep(1000);
    perSecond.push(other.count - before);
  }
  console.log(`never-reading client: ${a.stuck_s} s beside a reading client, which got ${perSecond.join(' ')} STATE ` +
    `per second (alone before: ${r0.toFixed(0)}/s)`);
  // Were the hub held up by the stuck client, the reading one would stop once the stuck one's socket buffers filled
  // (within a second at these rates): it must get STATE in every second, on average at least half its rate alone.
  if (Math.min(...perSecond) === 0) fail('the reading client went a whole second without a state');
  const mean = perSecond.reduce((x, y) => x + y, 0) / perSecond.length;
  if (mean < 0.5 * r0) fail(`the reading client got ${mean}/s beside a stuck one, ${r0}/s alone`);
  other.ws.close();
  s.destroy();
}

async function many() {
  const r0 = await referenceRate();
  const n = 50;
  const cs = await Promise.all(Array.from({ length: n }, () => goodClient(['STATE'])));
  await sleep(3000);
  const counts = cs.map((c) => c.count).sort((x, y) => x - y);
  console.log(`${n} clients at once: STATE received min ${counts[0]}, median ${counts[n >> 1]}, max ${counts[n - 1]} ` +
    `in 3 s (one client alone before: ${r0.toFixed(0)}/s)`);
  // Each of the 50 is served: at least a tenth of a lone client's rate (50 sender threads and 50 parsers share the 2
  // cores, not evenly: a refused or starved client would get none).
  if (counts[0] < 0.1 * r0 * 3) fail(`a client of ${n} got only ${counts[0]} states in 3 s`);
  for (const c of cs) c.ws.close();
}

async function fresh() {
  const c = await goodClient(['STATE']);
  await sleep(2000);
  const l = c.latencies.sort((x, y) => x - y);
  const p95 = l[Math.floor(0.95 * l.length)];
  console.log(`fresh client after the abuse: ${c.count} STATE in 2 s, latency p95 ${p95} ms (ms clock)`);
  if (c.count < 100) fail(`fresh client got ${c.count} states`);
  if (!(p95 <= 100)) fail(`fresh client latency p95 ${p95} ms`);
  c.ws.close();
}

// Every phase is bounded: a hang is a failure, not a ctest timeout.
setTimeout(() => { console.error('bad_clients: FAIL: phase ' + a.phase + ' did not finish in 60 s'); process.exit(1); }, 60000).unref();
(async () => {
  const phases = { frames, requests, stuck, many, fresh };
  for (const [name, f] of Object.entries(phases)) if (a.phase === 'all' || a.phase === name) await f();
  process.exit(failed ? 1 : 0);
})().catch((e) => { console.error('bad_clients: ' + e.stack); process.exit(1); });
