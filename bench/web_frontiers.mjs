// The dashboard's cost with many frontiers (issue 7: "stays smooth with
// thousands of frontiers"), measured in Debian's chromium on the real page.
//
// A small node server on 127.0.0.1 serves web/ as sightline-server's
// StaticFiles maps it (/, /src/, /vendor/three/), answers the REST reads the
// page makes (GET /api/v1/frontiers from the synthetic mission, paged and
// filtered as server/src/rest_api.cpp does; empty events and coverage) and
// accepts the stream's WebSocket without sending on it. The harness then
// hands the page stream messages in the server's JSON forms
// (server/src/json_codec.cpp, stream_hub.cpp) the way the page's own stream
// does: JSON.parse of the text, then window.sightline.store.apply (main.js's
// 'message' listener), which runs every listener (the instanced frontier
// layer, the table's refresh, the inspector) synchronously. Only the
// socket's framing is left out.
//
// Per frontier count it reports: (a) a snapshot (parse, apply), (b) deltas
// changing 1 % and 10 % of the frontiers (60 % of them updated, 20 %
// removed, 20 % new), (c) frame times over FRAMES requestAnimationFrame
// frames while the camera orbits (the mouse drags the real OrbitControls),
// idle and while 1 % deltas arrive ten times a second as from the server's
// stream, (d) the frontier table: a refresh (its REST pages from the
// mock, parse, sort, one page of rows) and a re-sort by a column header, and
// (e) deltas that move the reward reference the layer scales colours by (a
// fifth of the rewards tripled, then restored), each of which restyles
// every instance.
// The data is seeded: means uniform in a 200 m x 200 m x 20 m box,
// flattened random covariances, rewards, owners 1..7.
//
//   node bench/web_frontiers.mjs [--sizes 1000,5000,10000] [--frames 120]
//        [--seed 7] [--web-root DIR] [--json FILE] [--screenshots DIR]
//
// --web-root runs another copy of web/ (e.g. a revision before a change,
// `git archive HEAD web | tar -x -C /tmp/before` with its node_modules
// linked) in the same setup. Chromium is launched as the browser test does
// (tests/web/mission.mjs): headless, SwiftShader WebGL.

import { createHash } from 'node:crypto';
import { existsSync, readFileSync, statSync, writeFileSync } from 'node:fs';
import { createServer } from 'node:http';
import { createRequire } from 'node:module';
import { cpus, loadavg } from 'node:os';
import { dirname, extname, join, normalize, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';

import { launchChromium, waitFor } from '../tests/web/mission.mjs';

const repo = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const { values: opts } = parseArgs({
  options: {
    sizes: { type: 'string', default: '1000,5000,10000' },
    frames: { type: 'string', default: '120' },
    seed: { type: 'string', default: '7' },
    'web-root': { type: 'string', default: join(repo, 'web') },
    json: { type: 'string' },
    screenshots: { type: 'string' },
  },
});
const SIZES = opts.sizes.split(',').map(Number);
const FRAMES = Number(opts.frames);
const SEED = Number(opts.seed);
const webRoot = resolve(opts['web-root']);
if (!SIZES.every((n) => Number.isInteger(n) && n > 0) || !(FRAMES >= 10) || !Number.isInteger(SEED)) {
  throw new Error('--sizes takes positive integers, --frames at least 10, --seed an integer');
}
// playwright-core as web/ installed it (npm ci).
const { chromium } = createRequire(join(repo, 'web', 'package.json'))('playwright-core');

const AGENTS = 7;
const BOX = { min: [-100, -100, 0], max: [100, 100, 20] };
const SNAPSHOT_REPS = 5;
const DELTA_REPS = { 0.01: 30, 0.1: 10 };
const TABLE_REPS = 3;
const SHIFT_REPS = 4;
const WARMUP_FRAMES = 15;
const LIVE_DELTA_MS = 100;  // the stream's tick (StreamHub: 10 deltas a second)
const TOKEN = 'webbenchtoken0123456789abcdef';

// -- seeded data ----------------------------------------------------------------

// mulberry32: small, fast, and the same sequence on every run.
function rng(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

const round = (x, k = 1000) => Math.round(x * k) / k;

// A random rotation (a unit quaternion) as row-major 3x3.
function rotation(rand) {
  let [w, x, y, z] = [rand() - 0.5, rand() - 0.5, rand() - 0.5, rand() - 0.5];
  const n = Math.hypot(w, x, y, z) || 1;
  [w, x, y, z] = [w / n, x / n, y / n, z / n];
  return [
    1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
    2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
    2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
  ];
}

// A frontier is a patch: two spreads of 0.2-0.9 m, one (its normal) of a few cm.
function covariance(rand) {
  const r = rotation(rand);
  const s = [0.2 + 0.7 * rand(), 0.2 + 0.7 * rand(), 0.02 + 0.06 * rand()].map((v) => v * v);
  const c = new Array(9);
  for (let i = 0; i < 3; i += 1) {
    for (let j = 0; j < 3; j += 1) {
      let v = 0;
      for (let k = 0; k < 3; k += 1) v += r[i * 3 + k] * s[k] * r[j * 3 + k];
      c[i * 3 + j] = round(v, 1e6);
    }
  }
  return c;
}

class SyntheticMission {
  constructor(seed) {
    this.rand = rng(seed);
    this.frontiers = new Map();  // "owner/uid" -> frontier JSON (the stream's form)
    this.nextUid = new Array(AGENTS + 1).fill(0);
    this.revision = 1;
    this.clock = 1000;
    this.sorted = null;  // REST order (owner, uid), rebuilt after a change
    this.boosted = null; // the keys rewardShift() raised
  }

  point() {
    return BOX.min.map((lo, i) => round(lo + (BOX.max[i] - lo) * this.rand()));
  }

  newFrontier() {
    const owner = 1 + Math.floor(this.rand() * AGENTS);
    const uid = this.nextUid[owner]++;
    const mean = this.point();
    const area = 0.5 + 7.5 * this.rand();
    return {
      owner, uid, version: 1, mean, covariance: covariance(this.rand), area_m2: round(area),
      reward: round(area * (0.5 + this.rand())),
      observer: [round(mean[0] + 4 * this.rand() - 2), round(mean[1] + 4 * this.rand() - 2), round(mean[2] * 0.2 + 0.6)],
      anchor_pose: Math.floor(this.rand() * 5000), updated_s: round(this.clock),
    };
  }

  agents() {
    const out = [];
    for (let id = 1; id <= AGENTS; id += 1) {
      const p = this.point();
      out.push({
        id, kind: id <= 5 ? 'ugv' : 'uav', reachable: true, autonomous: false, last_heard_s: Date.now() / 1000,
        position: p, yaw_rad: round(this.rand() * 6.28), mode: 'explore', sync_phase: 'none', goal: null,
        goal_frontier: null, link: 'up', stamp_s: this.clock, distance_m: 0,
        mission_area: { min: BOX.min, max: BOX.max },
      });
    }
    return out;
  }

  snapshot(n) {
    while (this.frontiers.size < n) {
      const f = this.newFrontier();
      this.frontiers.set(`${f.owner}/${f.uid}`, f);
    }
    this.sorted = null;
    this.revision += 1;
    return JSON.stringify({
      type: 'snapshot', revision: this.revision, agents: this.agents(), frontiers: [...this.frontiers.values()],
      topo_nodes: [], topo_edges: [], viewpoints: [], commands: [], events: [], coverage: [],
    });
  }

  // A delta touching `fraction` of the frontiers: 60 % updated (moved a
  // little, new reward, version + 1), 20 % removed, 20 % new.
  delta(fraction) {
    const k = Math.max(1, Math.round(fraction * this.frontiers.size));
    const keys = [...this.frontiers.keys()];
    // Distinct picks (a partial Fisher-Yates).
    const removeCount = Math.round(0.2 * k);
    const updateCount = k - 2 * removeCount;
    for (let i = 0; i < removeCount + updateCount; i += 1) {
      const j = i + Math.floor(this.rand() * (keys.length - i));
      [keys[i], keys[j]] = [keys[j], keys[i]];
    }
    this.clock += 0.1;
    const upserted = [];
    const removed = [];
    for (let i = 0; i < updateCount; i += 1) {
      const f = this.frontiers.get(keys[i]);
      const g = {
        ...f, version: f.version + 1, mean: f.mean.map((c) => round(c + 0.4 * (this.rand() - 0.5))),
        covariance: covariance(this.rand), reward: round(f.reward * (0.8 + 0.4 * this.rand())),
        updated_s: round(this.clock),
      };
      this.frontiers.set(keys[i], g);
      upserted.push(g);
    }
    for (let i = updateCount; i < updateCount + removeCount; i += 1) {
      const f = this.frontiers.get(keys[i]);
      this.frontiers.delete(keys[i]);
      removed.push({ owner: f.owner, uid: f.uid });
    }
    for (let i = 0; i < removeCount; i += 1) {
      const f = this.newFrontier();
      this.frontiers.set(`${f.owner}/${f.uid}`, f);
      upserted.push(f);
    }
    this.sorted = null;
    this.revision += 1;
    return JSON.stringify({ type: 'delta', revision: this.revision, frontiers: upserted, frontiers_removed: removed });
  }

  // A delta that moves the reward reference (the 95th percentile the layer
  // scales colour and opacity by): a fifth of the frontiers get three times
  // their reward, and on the next call lose it again.
  rewardShift() {
    let keys = this.boosted;
    const factor = keys ? 1 / 3 : 3;
    if (!keys) {
      keys = [...this.frontiers.keys()].filter(() => this.rand() < 0.2);
      this.boosted = keys;
    } else {
      this.boosted = null;
    }
    this.clock += 0.1;
    const upserted = [];
    for (const key of keys) {
      const f = this.frontiers.get(key);
      if (!f) continue;
      const g = { ...f, version: f.version + 1, reward: round(f.reward * factor), updated_s: round(this.clock) };
      this.frontiers.set(key, g);
      upserted.push(g);
    }
    this.sorted = null;
    this.revision += 1;
    return JSON.stringify({ type: 'delta', revision: this.revision, frontiers: upserted, frontiers_removed: [] });
  }

  // GET /api/v1/frontiers: (owner, uid) order, owner / min_reward / state
  // filters, limit (at most 1000) and offset; items carry pruned_by.
  listFrontiers(query) {
    if (!this.sorted) {
      this.sorted = [...this.frontiers.values()].sort((a, b) => a.owner - b.owner || a.uid - b.uid);
    }
    const owner = query.has('owner') ? Number(query.get('owner')) : null;
    const minReward = query.has('min_reward') ? Number(query.get('min_reward')) : -Infinity;
    const state = query.get('state') || 'alive';
    const limit = Math.min(1000, Number(query.get('limit') || 100));
    const offset = Number(query.get('offset') || 0);
    // One frontier in seven has been seen by a teammate's viewpoint.
    const prunedBy = (f) => (f.uid % 7 === 3 ? { agent: 1 + (f.owner % AGENTS), viewpoint: f.uid } : null);
    const items = [];
    let total = 0;
    for (const f of this.sorted) {
      if (owner !== null && f.owner !== owner) continue;
      if (!(f.reward >= minReward)) continue;
      const by = prunedBy(f);
      if ((state === 'open' && by) || (state === 'pruned' && !by)) continue;
      if (total >= offset && items.length < limit) items.push({ ...f, pruned_by: by });
      total += 1;
    }
    return { items, total, offset, limit };
  }
}

// -- the server -----------------------------------------------------------------

const TYPES = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.css': 'text/css; charset=utf-8',
  '.json': 'application/json', '.map': 'application/json',
};

// A file under `root` (plain segments only), or null.
function fileUnder(root, rel) {
  const path = normalize(join(root, rel));
  if (!path.startsWith(root + sep)) return null;
  try {
    return statSync(path).isFile() ? path : null;
  } catch {
    return null;
  }
}

function startServer(getMission) {
  const sockets = new Set();
  const server = createServer((req, res) => {
    const url = new URL(req.url, 'http://127.0.0.1');
    const json = (status, body) => {
      const text = JSON.stringify(body);
      res.writeHead(status, { 'Content-Type': 'application/json', 'Cache-Control': 'no-store' });
      res.end(text);
    };
    if (url.pathname.startsWith('/api/v1/')) {
      const what = url.pathname.slice('/api/v1/'.length);
      if (req.headers.authorization !== `Bearer ${TOKEN}`) return json(401, { error: { code: 'unauthorized', message: 'token' } });
      if (what === 'frontiers') return json(200, getMission().listFrontiers(url.searchParams));
      if (what === 'events' || what === 'coverage' || what === 'commands') return json(200, { items: [], next_cursor: null });
      if (what === 'stream') return json(426, { error: { code: 'upgrade_required', message: 'a WebSocket' } });
      return json(404, { error: { code: 'not_found', message: `${url.pathname} is not mocked` } });
    }
    let path = null;
    if (url.pathname === '/') path = join(webRoot, 'index.html');
    else if (url.pathname.startsWith('/src/')) path = fileUnder(join(webRoot, 'src'), url.pathname.slice(5));
    else if (url.pathname.startsWith('/vendor/three/')) {
      const rel = url.pathname.slice('/vendor/three/'.length);
      if (rel.startsWith('build/') || rel.startsWith('examples/jsm/')) {
        path = fileUnder(join(webRoot, 'node_modules', 'three'), rel);
      }
    }
    if (!path) {
      res.writeHead(404).end();
      return;
    }
    res.writeHead(200, { 'Content-Type': TYPES[extname(path)] || 'application/octet-stream' });
    res.end(readFileSync(path));
  });
  // The stream: the handshake only (the subprotocol echoed, as the server
  // does); nothing is sent on it, the harness applies messages itself.
  server.on('upgrade', (req, socket) => {
    const proto = String(req.headers['sec-websocket-protocol'] || '').split(',')[0].trim();
    if (!req.url.startsWith('/api/v1/stream') || proto !== `bearer.${TOKEN}`) {
      socket.destroy();
      return;
    }
    const accept = createHash('sha1').update(`${req.headers['sec-websocket-key']}258EAFA5-E914-47DA-95CA-C5AB0DC85B11`).digest('base64');
    socket.write(['HTTP/1.1 101 Switching Protocols', 'Upgrade: websocket', 'Connection: Upgrade',
      `Sec-WebSocket-Accept: ${accept}`, `Sec-WebSocket-Protocol: ${proto}`, '', ''].join('\r\n'));
    socket.on('error', () => {});
    socket.on('data', () => {});
    sockets.add(socket);
    socket.on('close', () => sockets.delete(socket));
  });
  return new Promise((ok) => {
    server.listen(0, '127.0.0.1', () => ok({
      port: server.address().port,
      close: () => new Promise((done) => {
        for (const s of sockets) s.destroy();
        server.close(done);
      }),
    }));
  });
}

// -- statistics -----------------------------------------------------------------

function quantile(values, q) {
  if (!values.length) return NaN;
  const s = [...values].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.max(0, Math.ceil(q * s.length) - 1))];
}
const median = (v) => quantile(v, 0.5);
const p95 = (v) => quantile(v, 0.95);
const fmt = (v) => (Number.isFinite(v) ? (v >= 100 ? v.toFixed(0) : v.toFixed(1)) : '–');

// -- one frontier count ---------------------------------------------------------

// In the page: what the stream's onmessage and main.js's listener do with a message.
function applyInPage(text) {
  const t0 = performance.now();
  const msg = JSON.parse(text);
  const t1 = performance.now();
  window.sightline.store.apply(msg);
  const t2 = performance.now();
  return { parseMs: t1 - t0, applyMs: t2 - t1 };
}

async function measure(browser, server, n, mission) {
  const context = await browser.newContext({ viewport: { width: 1600, height: 1000 } });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(`http://127.0.0.1:${server.port}/#token=${TOKEN}`);
  await waitFor('the page connected to the stream', () => page.evaluate(() => window.sightline?.state.connected), 30000);
  const env = await page.evaluate(() => {
    performance.setResourceTimingBufferSize(100000);
    // Every table render (main.js's onRows sets frontierTotal): its time.
    const st = window.sightline.state;
    let total = st.frontierTotal;
    window.benchTable = [];
    Object.defineProperty(st, 'frontierTotal', {
      get: () => total,
      set: (v) => { total = v; window.benchTable.push(performance.now()); },
      enumerable: true,
      configurable: true,
    });
    const canvas = document.querySelector('[data-testid=scene-canvas]');
    const gl = document.createElement('canvas').getContext('webgl2');
    const info = gl && gl.getExtension('WEBGL_debug_renderer_info');
    return {
      renderer: gl ? String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER)) : 'none',
      canvas: `${canvas.width}x${canvas.height}`,
      software: window.sightline.state.softwareRendering,
    };
  });
  const out = { n, env };

  // Waits until the table has rendered after `since` and no frontier page
  // was asked for in the last `quietMs` (a refresh the changes queued is done).
  const tableSettled = (since, quietMs = 2500) => waitFor('the frontier table to settle', () => page.evaluate(
    ({ since: t, quiet }) => {
      const last = window.benchTable.at(-1) ?? -Infinity;
      const fetches = performance.getEntriesByType('resource').filter((e) => e.name.includes('/api/v1/frontiers'));
      const lastFetch = fetches.length ? Math.max(...fetches.map((e) => e.startTime)) : -Infinity;
      return last > t && last >= lastFetch && performance.now() - Math.max(lastFetch, last) > quiet;
    }, { since, quiet: quietMs }), 60000, 200);

  // (a) snapshots.
  const snap = [];
  for (let i = 0; i < SNAPSHOT_REPS; i += 1) {
    const text = mission.snapshot(n);
    const before = await page.evaluate(() => performance.now());
    snap.push(await page.evaluate(applyInPage, text));
    await tableSettled(before, i === SNAPSHOT_REPS - 1 ? 2500 : 100);
  }
  const drawn = await page.evaluate(() => window.sightline.state.frontiersInScene);
  if (drawn !== n) throw new Error(`${drawn} frontiers drawn of ${n}`);
  out.snapshotParseMs = median(snap.map((s) => s.parseMs));
  out.snapshotApplyMs = median(snap.map((s) => s.applyMs));
  out.snapshotBytes = mission.snapshot(n).length;

  // (b) deltas, at the stream's pace (the page's timers and table run between).
  for (const fraction of [0.01, 0.1]) {
    const runs = [];
    let last = 0;
    for (let i = 0; i < DELTA_REPS[fraction]; i += 1) {
      const text = mission.delta(fraction);
      last = await page.evaluate(() => performance.now());
      runs.push(await page.evaluate(applyInPage, text));
      await page.evaluate((ms) => new Promise((r) => setTimeout(r, ms)), LIVE_DELTA_MS);
    }
    out[`delta${fraction * 100}ParseMs`] = median(runs.map((r) => r.parseMs));
    out[`delta${fraction * 100}ApplyMs`] = median(runs.map((r) => r.applyMs));
    out[`delta${fraction * 100}ApplyMaxMs`] = Math.max(...runs.map((r) => r.applyMs));
    await tableSettled(last);
  }

  // (e) deltas that move the reward reference, each more than the layer's
  // 1 s recomputation interval after the last (the table settled meanwhile).
  const shifts = [];
  for (let i = 0; i < SHIFT_REPS; i += 1) {
    await page.evaluate(() => new Promise((r) => setTimeout(r, 1200)));
    shifts.push(await page.evaluate(applyInPage, mission.rewardShift()));
  }
  out.shiftApplyMs = median(shifts.map((r) => r.applyMs));
  out.shiftChanged = Math.round(0.2 * n);
  await tableSettled(await page.evaluate(() => performance.now()) - 1e9);

  const count = await page.evaluate(() => [window.sightline.state.frontiersInScene, window.sightline.store.frontiers.size]);
  if (count[0] !== count[1] || count[1] !== mission.frontiers.size) throw new Error(`counts differ: ${count} vs ${mission.frontiers.size}`);

  // (d) the table: a refresh as a change starts it (the 2 s minimum
  // interval has passed: tableSettled waited it), and a re-sort.
  const refresh = [];
  const restWait = [];
  for (let i = 0; i < TABLE_REPS; i += 1) {
    await waitFor('2 s since the last table fetch', () => page.evaluate(() => {
      const f = performance.getEntriesByType('resource').filter((e) => e.name.includes('/api/v1/frontiers'));
      return performance.now() - Math.max(...f.map((e) => e.startTime)) > 2100;
    }), 10000, 100);
    const text = mission.delta(1 / n);  // one frontier changed
    const t0 = await page.evaluate((t) => {
      const start = performance.now();
      window.sightline.store.apply(JSON.parse(t));
      return start;
    }, text);
    await tableSettled(t0, 300);
    const r = await page.evaluate((start) => {
      const end = window.benchTable.find((t) => t > start);
      const wait = performance.getEntriesByType('resource')
        .filter((e) => e.name.includes('/api/v1/frontiers') && e.startTime >= start && e.responseEnd <= end)
        .reduce((s, e) => s + (e.responseEnd - e.startTime), 0);
      return { total: end - start, wait };
    }, t0);
    refresh.push(r.total);
    restWait.push(r.wait);
  }
  out.tableRefreshMs = median(refresh);
  out.tableRestWaitMs = median(restWait);
  out.tableSortMs = median(await page.evaluate(() => {
    const times = [];
    for (const column of ['area', 'area', 'updated', 'reward']) {
      const th = document.querySelector(`th[data-sort=${column}]`);
      const t0 = performance.now();
      th.click();
      times.push(performance.now() - t0);
    }
    return times;
  }));

  // (c) frames while the camera orbits: the mouse drags a circle in the view.
  const box = await page.getByTestId('scene-canvas').boundingBox();
  const cx = box.x + box.width / 2;
  const cy = box.y + box.height / 2;
  const orbit = async (live) => {
    // From the same view each time: top-down over the whole map.
    await page.evaluate(() => new Promise((r) => {
      window.sightline.resetView();
      requestAnimationFrame(() => requestAnimationFrame(r));
    }));
    await page.evaluate(({ withDeltas, everyMs }) => {
      window.benchFrames = [];
      window.benchLive = [];
      window.benchRecording = true;
      const tick = (t) => {
        window.benchFrames.push(t);
        if (window.benchRecording) requestAnimationFrame(tick);
      };
      requestAnimationFrame(tick);
      if (withDeltas) {
        // As the stream delivers them: one message a tick.
        window.benchTimer = setInterval(async () => {
          const text = await window.benchNextDelta();
          const t0 = performance.now();
          window.sightline.store.apply(JSON.parse(text));
          window.benchLive.push(performance.now() - t0);
        }, everyMs);
      }
    }, { withDeltas: live, everyMs: LIVE_DELTA_MS });
    const radius = Math.min(box.width, box.height) / 5;
    await page.mouse.move(cx + radius, cy);
    await page.mouse.down();
    for (let i = 1; ; i += 1) {
      const a = (i * Math.PI) / 30;
      await page.mouse.move(cx + radius * Math.cos(a), cy + radius * Math.sin(a));
      if (i % 5 === 0) {
        const have = await page.evaluate(() => window.benchFrames.length);
        if (have > WARMUP_FRAMES + FRAMES + 1) break;
      }
    }
    await page.mouse.up();
    return page.evaluate(() => {
      window.benchRecording = false;
      clearInterval(window.benchTimer);
      const f = window.benchFrames;
      return { intervals: f.slice(1).map((t, i) => t - f[i]), live: window.benchLive };
    });
  };
  await page.exposeFunction('benchNextDelta', () => mission.delta(0.01));
  for (const [name, live] of [['idle', false], ['live', true]]) {
    const r = await orbit(live);
    const frames = r.intervals.slice(WARMUP_FRAMES, WARMUP_FRAMES + FRAMES);
    out[`frame_${name}MedianMs`] = median(frames);
    out[`frame_${name}P95Ms`] = p95(frames);
    if (live) out.liveDeltaApplyMs = median(r.live);
    if (opts.screenshots && !live) await page.screenshot({ path: join(opts.screenshots, `web-frontiers-${n}.png`) });
    // The view settles (damping) and the queued table refresh runs out.
    await tableSettled(await page.evaluate(() => performance.now() - 1e9));
  }
  if (errors.length) throw new Error(`page errors: ${errors.join('\n')}`);
  await context.close();
  return out;
}

// -- main -----------------------------------------------------------------------

if (!existsSync(join(webRoot, 'index.html'))) throw new Error(`no dashboard at ${webRoot}`);
let mission = null;
const loadBefore = loadavg()[0];
const server = await startServer(() => mission);
const browser = await launchChromium(chromium);
const results = [];
try {
  for (const n of SIZES) {
    mission = new SyntheticMission(SEED * 1000003 + n);
    const r = await measure(browser, server, n, mission);
    results.push(r);
    process.stderr.write(`${n} frontiers done\n`);
  }
} finally {
  await browser.close();
  await server.close();
}

const env = results[0].env;
console.log(`dashboard at ${webRoot}`);
console.log(`chromium ${browser.version()}, WebGL renderer "${env.renderer}" (software: ${env.software}), `
  + `canvas ${env.canvas} px, ${cpus().length} cores (load average ${loadBefore.toFixed(1)} before, `
  + `${loadavg()[0].toFixed(1)} after); seed ${SEED}; ${FRAMES} frames after ${WARMUP_FRAMES}`);
console.log('times in ms, medians (frames: median and p95 of the intervals)');
function table(head, rows) {
  const widths = head.map((h, i) => Math.max(h.length, ...rows.map((r) => r[i].length)));
  const line = (cells) => `| ${cells.map((c, i) => c.padStart(widths[i])).join(' | ')} |`;
  console.log(line(head));
  console.log(`|${widths.map((w) => `${'-'.repeat(w + 1)}:`).join('|')}|`);
  for (const r of rows) console.log(line(r));
}
table(['frontiers', 'snapshot MB', 'parse', 'apply', 'Δ1 % parse', 'apply', 'Δ10 % parse', 'apply', 'Δ10 % max',
  'reward shift apply', 'table refresh', '(REST wait)', 'table sort'],
results.map((r) => [String(r.n), (r.snapshotBytes / 1e6).toFixed(1), fmt(r.snapshotParseMs), fmt(r.snapshotApplyMs),
  fmt(r.delta1ParseMs), fmt(r.delta1ApplyMs), fmt(r.delta10ParseMs), fmt(r.delta10ApplyMs), fmt(r.delta10ApplyMaxMs),
  fmt(r.shiftApplyMs), fmt(r.tableRefreshMs), fmt(r.tableRestWaitMs), fmt(r.tableSortMs)]));
console.log('');
table(['frontiers', 'frame (orbit)', 'p95', 'frame (orbit, 10 Δ1 %/s)', 'p95', 'Δ1 % apply meanwhile'],
  results.map((r) => [String(r.n), fmt(r.frame_idleMedianMs), fmt(r.frame_idleP95Ms), fmt(r.frame_liveMedianMs),
    fmt(r.frame_liveP95Ms), fmt(r.liveDeltaApplyMs)]));
if (opts.json) writeFileSync(opts.json, JSON.stringify(results, null, 2));
