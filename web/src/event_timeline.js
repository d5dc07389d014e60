// The event timeline, newest first: the snapshot's recent events, the
// stream's new ones on top, and older pages from GET /api/v1/events
// (before=<oldest id>) at the bottom on request. Severity colours the
// entry; a severity filter hides the lesser ones.

import { el, fmtClock, str, uint } from './util.js';

const RANK = { debug: 0, info: 1, warning: 2, error: 3 };
const MAX_LISTED = 2000;
const OLDER_PAGE = 100;

export class EventTimeline {
  constructor({ list, more, severity, api, store }) {
    this.list = list;
    this.more = more;
    this.severity = severity;
    this.api = api;
    this.store = store;
    this.entries = new Map();  // id -> li
    this.olderCursor = null;   // where the next older page starts; null: from the oldest listed
    this.exhausted = false;
    store.addEventListener('reset', () => this.renderAll());
    store.addEventListener('change', (e) => {
      for (const ev of e.detail.events) this.add(ev);
    });
    more.addEventListener('click', () => this.loadOlder());
    severity.addEventListener('change', () => this.applyFilter());
  }

  renderAll() {
    this.list.replaceChildren();
    this.entries.clear();
    this.olderCursor = null;
    this.exhausted = false;
    this.more.disabled = false;
    this.more.textContent = 'Load older events';
    const events = [...this.store.events.values()].sort((a, b) => b.id - a.id);
    this.list.append(...events.map((ev) => this.entry(ev)));
  }

  entry(ev) {
    const sev = str(ev.severity, 'info');
    const detail = ev.detail === null || ev.detail === undefined ? '' : JSON.stringify(ev.detail);
    const li = el('li', {
      class: `event sev-${RANK[sev] !== undefined ? sev : 'info'}`,
      dataset: { testid: `event-${ev.id}`, severity: sev },
      title: detail,
    },
    el('time', {}, fmtClock(ev.stamp_s)),
    el('span', { class: 'sev' }, sev),
    el('span', { class: 'source' }, str(ev.source)),
    el('span', { class: 'message' }, str(ev.message)));
    li.hidden = (RANK[sev] ?? 1) < this.minRank();
    this.entries.set(ev.id, li);
    return li;
  }

  // A new event: in id order (the stream sends them ascending).
  add(ev) {
    if (uint(ev.id) === null || this.entries.has(ev.id)) return;
    const li = this.entry(ev);
    let before = null;
    for (const child of this.list.children) {
      if (Number(child.dataset.testid.slice(6)) < ev.id) { before = child; break; }
    }
    this.list.insertBefore(li, before);
    this.trim();
  }

  trim() {
    while (this.entries.size > MAX_LISTED) {
      const last = this.list.lastElementChild;
      this.entries.delete(Number(last.dataset.testid.slice(6)));
      last.remove();
      this.exhausted = false;
    }
  }

  async loadOlder() {
    if (this.exhausted) return;
    const ids = [...this.entries.keys()];
    const before = this.olderCursor ?? (ids.length ? Math.min(...ids) : 0);
    this.more.disabled = true;
    try {
      const page = await this.api.get('/events', { before, limit: OLDER_PAGE });
      const items = Array.isArray(page && page.items) ? page.items : [];
      for (const ev of items) {
        if (uint(ev.id) === null || this.entries.has(ev.id)) continue;
        this.list.append(this.entry(ev));
      }
      this.olderCursor = uint(page && page.next_cursor);
      this.exhausted = this.olderCursor === null || !items.length;
      this.more.textContent = this.exhausted ? 'No older events' : 'Load older events';
    } catch (e) {
      this.more.textContent = `Older events unavailable (${e.message}); retry`;
    } finally {
      this.more.disabled = this.exhausted;
    }
  }

  minRank() {
    return RANK[this.severity.value] ?? 0;
  }

  applyFilter() {
    const min = this.minRank();
    for (const li of this.entries.values()) li.hidden = (RANK[li.dataset.severity] ?? 1) < min;
  }
}
