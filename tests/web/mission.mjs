// A short simulated mission for the dashboard's browser tests: a real
// sightline-server (its own mission database, HTTP port and DDS partition)
// and sightline-sim run feeding it over DDS on loopback, plus Debian's
// chromium driven by playwright-core. Waits are for conditions with
// deadlines, never fixed sleeps.

import { spawn } from 'node:child_process';
import { mkdtempSync, mkdirSync, openSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

/**
 * Polls `check` (sync or async) until it returns a truthy value or `ms`
 * pass; a single check that hangs counts against the same deadline.
 */
export async function waitFor(what, check, ms = 30000, everyMs = 100) {
  const deadline = Date.now() + ms;
  let last;
  for (;;) {
    let timer;
    const hung = new Promise((_, reject) => {
      timer = setTimeout(() => reject(new Error('a check hung')), Math.max(1, deadline - Date.now()));
    });
    try {
      last = await Promise.race([Promise.resolve().then(check), hung]);
      if (last) return last;
    } catch (e) {
      last = e;
    } finally {
      clearTimeout(timer);
    }
    if (Date.now() > deadline) {
      throw new Error(`timed out after ${ms} ms waiting for ${what} (last: ${last})`);
    }
    await new Promise((r) => setTimeout(r, everyMs));
  }
}

/** A child process whose output goes to a log file. */
class Child {
  constructor(name, bin, args, logPath) {
    this.name = name;
    this.logPath = logPath;
    const fd = openSync(logPath, 'a');
    this.proc = spawn(bin, args, { stdio: ['ignore', fd, fd] });
    this.exited = new Promise((resolve) => this.proc.on('exit', (code, sig) => resolve({ code, sig })));
    this.running = true;
    this.exited.then(() => { this.running = false; });
  }
  log() {
    try { return readFileSync(this.logPath, 'utf8'); } catch { return ''; }
  }
  /** SIGTERM, then SIGKILL after `ms`; resolves with the exit. */
  async stop(ms = 15000) {
    if (!this.running) return this.exited;
    this.proc.kill('SIGTERM');
    const timer = setTimeout(() => this.running && this.proc.kill('SIGKILL'), ms);
    const r = await this.exited;
    clearTimeout(timer);
    return r;
  }
}

export class Mission {
  /**
   * opts: serverBin, simBin, webRoot, world, agents, duration, realtime,
   * artifacts (directory for logs and screenshots).
   */
  constructor(opts) {
    this.opts = opts;
    this.dir = mkdtempSync(join(tmpdir(), 'sightline-web-'));
    this.db = join(this.dir, 'mission.db');
    this.token = 'dashboardtest' + String(process.pid).padStart(8, '0') + 'abcdefabcdef';
    this.partition = `sightline-web-${process.pid}`;
    this.domain = (process.pid % 46) * 5 % 231;
    mkdirSync(opts.artifacts, { recursive: true });
    this.port = 0;
  }

  /** Starts the server (on `port`, 0: any) and waits until it is ready. */
  async startServer(port = 0) {
    const logPath = join(this.opts.artifacts, 'server.log');
    let started = 0;  // where this start's lines begin (the log is appended to)
    try { started = readFileSync(logPath, 'utf8').length; } catch { /* a new log */ }
    this.server = new Child('sightline-server', this.opts.serverBin, [
      '--db', this.db, '--domain', String(this.domain), '--partition', this.partition,
      '--http-port', String(port), '--token', this.token, '--web-root', this.opts.webRoot,
      '--progress',
    ], logPath);
    const line = await waitFor('sightline-server to be ready', () => {
      if (!this.server.running) throw new Error(`sightline-server exited:\n${this.server.log()}`);
      const text = this.server.log().slice(started);
      const m = /^http (\d+)$/m.exec(text);
      return m && /^ready$/m.test(text) ? m : null;
    }, 30000);
    this.port = Number(line[1]);
    return this.port;
  }

  async stopServer() {
    const r = await this.server.stop();
    if (r.code !== 0) throw new Error(`sightline-server exited with ${r.code ?? r.sig}`);
  }

  startSim() {
    const o = this.opts;
    this.sim = new Child('sightline-sim', o.simBin, [
      'run', '--world', o.world, '--agents', o.agents, '--duration', String(o.duration),
      '--realtime', String(o.realtime), '--domain', String(this.domain),
      '--partition', this.partition, '--no-progress',
    ], join(o.artifacts, 'sim.log'));
  }

  get url() { return `http://127.0.0.1:${this.port}`; }

  /** GET or POST on the REST API with the token. */
  async api(path, body) {
    const r = await fetch(this.url + path, {
      method: body === undefined ? 'GET' : 'POST',
      headers: { Authorization: `Bearer ${this.token}`, 'Content-Type': 'application/json' },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    const text = await r.text();
    if (!r.ok) throw new Error(`${path}: ${r.status} ${text}`);
    return JSON.parse(text);
  }

  async close() {
    if (this.sim) await this.sim.stop();
    if (this.server) await this.server.stop();
    rmSync(this.dir, { recursive: true, force: true });
  }
}

/** Debian's chromium, headless, as playwright-core's browser. */
export async function launchChromium(chromium) {
  return chromium.launch({
    executablePath: process.env.SIGHTLINE_CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: [
      '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      // WebGL without a GPU: SwiftShader.
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    ],
  });
}
