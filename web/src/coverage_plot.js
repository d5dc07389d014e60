// Explored volume over time (a simulated mission's ground truth), drawn on
// a plain canvas: explored m³ as a filled line, the reachable volume as the
// dashed ceiling. Samples come with the stream ("coverage" in the snapshot,
// which holds the newest, and in deltas); older ones than the snapshot's are
// read from GET /api/v1/coverage. The panel is hidden while there are no
// samples (a mission not from the simulator has none).

import { num, setText, uint } from './util.js';

const PAGE = 10000;  // the server's largest coverage page
const EXPLORED = '#38bdf8';
const REACHABLE = '#7b8794';

export class CoveragePlot {
  constructor({ panel, canvas, readout, store, api }) {
    this.panel = panel;
    this.canvas = canvas;
    this.readout = readout;
    this.store = store;
    this.api = api;
    this.generation = 0;  // a newer snapshot makes an older backfill moot
    store.addEventListener('reset', () => {
      this.draw();
      this.backfill();
    });
    store.addEventListener('change', (e) => { if (e.detail.coverage.length) this.draw(); });
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  // Reads the samples before the snapshot's first, oldest first.
  async backfill() {
    const generation = (this.generation += 1);
    const first = this.store.coverage.length ? uint(this.store.coverage[0].index) : null;
    if (first === null || first === 0) return;
    let after = null;
    try {
      for (;;) {
        const page = await this.api.get('/coverage', { after, limit: PAGE });
        if (generation !== this.generation) return;
        const items = (Array.isArray(page && page.items) ? page.items : [])
          .filter((c) => uint(c.index) !== null && c.index < first);
        this.store.addCoverage(items);
        after = uint(page && page.next_cursor);
        if (after === null || after >= first - 1) return;
      }
    } catch {
      // Older samples unavailable: the plot starts at the snapshot's first.
    }
  }

  draw() {
    const samples = this.store.coverage;
    this.panel.hidden = samples.length === 0;
    this.canvas.dataset.samples = String(samples.length);
    if (!samples.length) return;
    const last = samples[samples.length - 1];
    const reachable = num(last.reachable_m3);
    const fraction = num(last.fraction);
    setText(this.readout, `${last.explored_m3.toFixed(0)} m³ explored`
      + (fraction !== null ? ` · ${(fraction * 100).toFixed(1)} %` : '')
      + (reachable !== null ? ` of ${reachable.toFixed(0)} m³` : '')
      + ` · t = ${formatTime(last.t_s)}`);

    const dpr = window.devicePixelRatio || 1;
    const w = this.canvas.clientWidth;
    const h = this.canvas.clientHeight;
    if (w === 0 || h === 0) return;
    if (this.canvas.width !== Math.round(w * dpr) || this.canvas.height !== Math.round(h * dpr)) {
      this.canvas.width = Math.round(w * dpr);
      this.canvas.height = Math.round(h * dpr);
    }
    const g = this.canvas.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);

    const pad = { left: 44, right: 8, top: 8, bottom: 18 };
    const t0 = samples[0].t_s;
    const t1 = Math.max(last.t_s, t0 + 1);
    let vMax = 1;
    for (const s of samples) vMax = Math.max(vMax, s.explored_m3, num(s.reachable_m3, 0));
    const yTicks = niceTicks(0, vMax, 4);
    vMax = yTicks[yTicks.length - 1];
    const x = (t) => pad.left + ((t - t0) / (t1 - t0)) * (w - pad.left - pad.right);
    const y = (v) => h - pad.bottom - (v / vMax) * (h - pad.top - pad.bottom);

    g.font = '10px system-ui, sans-serif';
    g.fillStyle = '#8a96a3';
    g.strokeStyle = '#1f2a36';
    g.lineWidth = 1;
    g.textAlign = 'right';
    g.textBaseline = 'middle';
    for (const v of yTicks) {
      g.beginPath();
      g.moveTo(pad.left, Math.round(y(v)) + 0.5);
      g.lineTo(w - pad.right, Math.round(y(v)) + 0.5);
      g.stroke();
      g.fillText(formatVolume(v), pad.left - 4, y(v));
    }
    g.textAlign = 'center';
    g.textBaseline = 'top';
    for (const t of niceTicks(t0, t1, 4)) {
      if (t < t0 || t > t1) continue;
      // Labels stay inside the canvas (the last one at the right edge).
      const label = formatTime(t);
      const half = g.measureText(label).width / 2;
      g.fillText(label, Math.min(w - half - 1, Math.max(pad.left + half, x(t))), h - pad.bottom + 4);
    }

    const withReachable = samples.filter((s) => num(s.reachable_m3) !== null);
    if (withReachable.length) {
      g.strokeStyle = REACHABLE;
      g.setLineDash([4, 3]);
      g.beginPath();
      withReachable.forEach((s, i) => (i ? g.lineTo : g.moveTo).call(g, x(s.t_s), y(s.reachable_m3)));
      g.stroke();
      g.setLineDash([]);
    }
    g.beginPath();
    samples.forEach((s, i) => (i ? g.lineTo : g.moveTo).call(g, x(s.t_s), y(s.explored_m3)));
    g.strokeStyle = EXPLORED;
    g.lineWidth = 1.8;
    g.stroke();
    g.lineTo(x(last.t_s), y(0));
    g.lineTo(x(t0), y(0));
    g.closePath();
    g.fillStyle = 'rgba(56, 189, 248, 0.15)';
    g.fill();
  }
}

// Round tick values spanning [lo, hi] (about `count` of them).
function niceTicks(lo, hi, count) {
  const span = Math.max(hi - lo, 1e-9);
  const raw = span / count;
  const mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) || 10 * mag;
  const out = [];
  for (let v = Math.floor(lo / step) * step; v <= hi + step * 0.999; v += step) out.push(Number(v.toFixed(10)));
  return out;
}

function formatVolume(v) {
  return v >= 10000 ? `${(v / 1000).toFixed(0)}k` : v.toFixed(0);
}

function formatTime(t) {
  if (t < 120) return `${t.toFixed(0)} s`;
  const min = t / 60;
  return `${Number.isInteger(Math.round(min * 10) / 10) ? min.toFixed(0) : min.toFixed(1)} min`;
}
