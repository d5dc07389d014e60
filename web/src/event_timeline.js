// The event timeline, newest first: the snapshot's recent events, the
// stream's new ones on top, and older pages from GET /api/v1/events
// (before=<oldest id>) at the bottom on request. Severity colours the
// entry; a severity filter hides the lesser ones.
//
// Only live appends trim, from the bottom: to MAX_LIVE entries, or to
// MAX_HISTORY once the operator loaded older pages (which stop there), so
// what was just loaded stays. A trim moves the bottom: the next older page
// then starts from the oldest entry listed (no gap). A page asked for
// before a snapshot reset is dropped.

import { el, fmtClock, str, uint } from './util.js';

const RANK = { debug: 0, info: 1, warning: 2, error: 3 };
const MAX_LIVE = 2000;      // entries kept by live appends alone (the store keeps as many)
const MAX_HISTORY = 10000;  // entries kept with older pages loaded
const OLDER_PAGE = 100;

export class EventTimeline {
  constructor({ list, more, severity, api, store }) {
    this.list = list;
    this.more = more;
    this.severity = severity;
    this.api = api;
    this.store = store;
    this.entries = new Map();  // id -> li
    this.cap = MAX_LIVE;       // entries live appends keep: MAX_HISTORY once older pages are loaded
    this.olderCursor = null;   // where the next older page starts; null: from the oldest listed
    this.exhausted = false;    // the server has nothing older than the oldest listed
    this.loading = false;
    this.generation = 0;       // bumped by a reset: an older page asked for before is dropped
    store.addEventListener('reset', () => this.renderAll());
    store.addEventListener('change', (e) => {
      for (const ev of e.detail.events) this.add(ev);
    });
    more.addEventListener('click', () => this.loadOlder());
    severity.addEventListener('change', () => this.applyFilter());
  }

  renderAll() {
    this.generation += 1;
    this.loading = false;
    this.list.replaceChildren();
    this.entries.clear();
    this.cap = MAX_LIVE;
    this.olderCursor = null;
    this.exhausted = false;
    const events = [...this.store.events.values()].sort((a, b) => b.id - a.id);
    this.list.append(...events.map((ev) => this.entry(ev)));
    this.updateMore();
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
      if (idOf(child) < ev.id) { before = child; break; }
    }
    this.list.insertBefore(li, before);
    this.trim();
  }

  // Drops the oldest entries beyond the cap; the next older page then
  // starts from the new bottom (what was dropped can be loaded again).
  // While an older page is out the bottom stays: the page joins it there,
  // and its arrival raises the cap.
  trim() {
    if (this.loading || this.entries.size <= this.cap) return;  // the cursor stays
    while (this.entries.size > this.cap) {
      const last = this.list.lastElementChild;
      this.entries.delete(idOf(last));
      last.remove();
    }
    this.olderCursor = null;
    this.exhausted = false;
    this.updateMore();
  }

  async loadOlder() {
    if (this.exhausted || this.loading || this.entries.size >= MAX_HISTORY) return;
    const oldest = this.list.lastElementChild;
    const before = this.olderCursor ?? (oldest ? idOf(oldest) : 0);
    const generation = this.generation;
    this.loading = true;
    this.updateMore();
    try {
      const limit = Math.min(OLDER_PAGE, MAX_HISTORY - this.entries.size);
      const page = await this.api.get('/events', { before, limit });
      if (generation !== this.generation) return;  // a snapshot reset the list meanwhile
      const items = Array.isArray(page && page.items) ? page.items : [];
      // Newest first, all older than the bottom entry: appended in order.
      for (const ev of items) {
        if (uint(ev.id) === null || this.entries.has(ev.id)) continue;
        this.list.append(this.entry(ev));
      }
      this.cap = MAX_HISTORY;
      this.olderCursor = uint(page && page.next_cursor);
      this.exhausted = this.olderCursor === null || !items.length;
      this.loading = false;
      this.updateMore();
    } catch (e) {
      if (generation !== this.generation) return;
      this.loading = false;
      this.trim();  // what live appends added meanwhile
      this.updateMore(`Older events unavailable (${e.message}); retry`);
    }
  }

  // The "Load older" button's state; `text` overrides its label.
  updateMore(text) {
    const full = this.entries.size >= MAX_HISTORY;
    this.more.disabled = this.loading || this.exhausted || full;
    this.more.textContent = text || (this.loading ? 'Loading older events…'
      : this.exhausted ? 'No older events'
        : full ? `Showing the most events kept (${MAX_HISTORY})` : 'Load older events');
  }

  minRank() {
    return RANK[this.severity.value] ?? 0;
  }

  applyFilter() {
    const min = this.minRank();
    for (const li of this.entries.values()) li.hidden = (RANK[li.dataset.severity] ?? 1) < min;
  }
}

// The event id of a list entry (data-testid "event-<id>").
function idOf(li) {
  return Number(li.dataset.testid.slice(6));
}
