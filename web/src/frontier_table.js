// The frontier table, read from GET /api/v1/frontiers (its owner, min_reward
// and state filters, paged through at the server's largest page) and
// refreshed when the stream says frontiers changed, at most every 2 s. The
// server lists in (owner, uid) order only, so sorting by a column happens
// here, over everything fetched; the table shows one page of it. A row
// selects its frontier and flies the view there; its Goto button proposes
// it to the selected agent (disabled, the reason as its title, for a pair
// the server refuses: GotoFlow.refusal). A frontier a teammate's viewpoint
// has observed (the server's pruned_by) is dimmed and names that viewpoint.

import { agentName, el, fmtNum, fmtPoint, frontierKey, num, setText, uint, vec3 } from './util.js';

const REFRESH_MIN_MS = 2000;
const FETCH_PAGE = 1000;     // the server's default max_page
const MAX_FETCHED = 20000;   // a bound on one refresh's work
const ROWS_PER_PAGE = 100;

const COLUMNS = {
  owner: (f) => num(f.owner, 0),
  uid: (f) => num(f.uid, 0),
  area: (f) => num(f.area_m2, 0),
  reward: (f) => num(f.reward, 0),
  updated: (f) => num(f.updated_s, 0),
};

export class FrontierTable {
  constructor({ panel, api, store, selection, scene, goto, onRows }) {
    this.panel = panel;
    this.api = api;
    this.store = store;
    this.selection = selection;
    this.scene = scene;
    this.goto = goto;
    this.onRows = onRows;  // (shown, total) after each render, for window.sightline
    this.table = panel.querySelector('table');
    this.body = this.table.querySelector('tbody');
    this.ownerSelect = panel.querySelector('[data-testid=frontier-filter-agent]');
    this.minReward = panel.querySelector('[data-testid=frontier-filter-min-reward]');
    this.stateSelect = panel.querySelector('[data-testid=frontier-filter-state]');
    this.summary = panel.querySelector('.frontier-summary');
    this.pageLabel = panel.querySelector('.page-label');
    this.rows = [];       // fetched, sorted
    this.rowCache = new Map();  // "owner/uid" -> {tr, cells, gotoButton, frontier} on the page
    this.total = 0;       // matching on the server
    this.page = 0;
    this.sort = { column: 'reward', descending: true };
    this.lastFetch = -Infinity;
    this.timer = null;
    this.dueAt = 0;
    this.filterTimer = null;
    this.fetching = false;
    this.again = false;   // a refresh was asked for while one ran
    this.generation = 0;  // filters changed: an older answer is dropped

    for (const th of this.table.querySelectorAll('th[data-sort]')) {
      th.addEventListener('click', () => this.sortBy(th.dataset.sort));
    }
    this.ownerSelect.addEventListener('change', () => this.filtersChanged());
    this.minReward.addEventListener('input', () => this.filtersChanged());
    this.stateSelect.addEventListener('change', () => this.filtersChanged());
    panel.querySelector('[data-testid=frontier-page-prev]').addEventListener('click', () => this.turn(-1));
    panel.querySelector('[data-testid=frontier-page-next]').addEventListener('click', () => this.turn(1));
    const toggle = panel.querySelector('[data-testid=frontier-table-toggle]');
    toggle.addEventListener('click', () => {
      const collapsed = panel.dataset.collapsed !== 'true';
      panel.dataset.collapsed = String(collapsed);
      toggle.setAttribute('aria-expanded', String(!collapsed));
    });

    store.addEventListener('reset', () => { this.updateOwners(); this.refresh(); });
    store.addEventListener('change', (e) => {
      if (e.detail.frontiersUpserted.length || e.detail.frontiersRemoved.length) this.refresh();
      if (e.detail.agents.size) this.updateOwners();
    });
    selection.addEventListener('change', () => this.renderPage());
    this.renderSortMarks();
  }

  filtersChanged() {
    this.generation += 1;
    this.page = 0;
    clearTimeout(this.filterTimer);
    this.filterTimer = setTimeout(() => this.refresh(true), 250);  // typing settles first
  }

  /** A refresh soon: at once if asked or the last was 2 s ago, else when due. */
  refresh(now = false) {
    if (this.fetching) {
      this.again = true;
      return;
    }
    const t = performance.now();
    const due = now ? t : Math.max(t, this.lastFetch + REFRESH_MIN_MS);
    if (this.timer !== null && this.dueAt <= due) return;
    clearTimeout(this.timer);
    this.dueAt = due;
    this.timer = setTimeout(() => {
      this.timer = null;
      this.fetchAll();
    }, due - t);
  }

  filters() {
    const owner = this.ownerSelect.value;
    const min = this.minReward.value.trim();
    const state = this.stateSelect.value;
    return {
      owner: owner === '' ? null : owner,
      min_reward: min !== '' && Number.isFinite(Number(min)) ? Number(min) : null,
      state: state === 'open' || state === 'pruned' ? state : null,
    };
  }

  async fetchAll() {
    this.fetching = true;
    this.lastFetch = performance.now();
    const generation = this.generation;
    const filters = this.filters();
    // By key: pages are read at successive state revisions, so a frontier
    // can shift across a page boundary and come twice (the later copy,
    // the newer, stays).
    const rows = new Map();
    let total = 0;
    try {
      for (let offset = 0; offset < MAX_FETCHED;) {
        const page = await this.api.get('/frontiers', { ...filters, limit: FETCH_PAGE, offset });
        const items = Array.isArray(page && page.items) ? page.items : [];
        total = uint(page && page.total, rows.size + items.length);
        for (const f of items) {
          if (uint(f.owner) !== null && uint(f.uid) !== null) rows.set(frontierKey(f.owner, f.uid), f);
        }
        offset += items.length;
        if (!items.length || offset >= total) break;
      }
      if (generation === this.generation) {
        this.rows = [...rows.values()];
        this.total = total;
        this.applySort();
        this.panel.dataset.error = '';
      }
    } catch (e) {
      this.panel.dataset.error = e.message;
      setText(this.summary, `frontiers unavailable: ${e.message}`);
    } finally {
      this.fetching = false;
      const stale = generation !== this.generation;
      if (this.again || stale) {
        this.again = false;
        this.refresh(stale);
      }
    }
  }

  sortBy(column) {
    if (!COLUMNS[column]) return;
    this.sort = this.sort.column === column
      ? { column, descending: !this.sort.descending }
      : { column, descending: column !== 'owner' && column !== 'uid' };
    this.renderSortMarks();
    this.applySort();
  }

  applySort() {
    const key = COLUMNS[this.sort.column];
    const sign = this.sort.descending ? -1 : 1;
    // Ties by (owner, uid): the order stays put between refreshes.
    this.rows.sort((a, b) => sign * (key(a) - key(b)) || a.owner - b.owner || a.uid - b.uid);
    this.renderPage();
  }

  renderSortMarks() {
    for (const th of this.table.querySelectorAll('th[data-sort]')) {
      const on = th.dataset.sort === this.sort.column;
      th.setAttribute('aria-sort', on ? (this.sort.descending ? 'descending' : 'ascending') : 'none');
    }
  }

  turn(delta) {
    const pages = Math.max(1, Math.ceil(this.rows.length / ROWS_PER_PAGE));
    this.page = Math.min(pages - 1, Math.max(0, this.page + delta));
    this.renderPage();
  }

  /** Shows the page holding frontier `key` (selected in the view), if fetched. */
  reveal(key) {
    const i = this.rows.findIndex((f) => frontierKey(f.owner, f.uid) === key);
    if (i < 0) return;
    this.page = Math.floor(i / ROWS_PER_PAGE);
    this.renderPage();
    this.body.querySelector('tr.selected')?.scrollIntoView({ block: 'nearest' });
  }

  // Rows are kept per frontier and updated in place; they move only when
  // the order changed, so a row under the pointer stays put between
  // refreshes.
  renderPage() {
    const pages = Math.max(1, Math.ceil(this.rows.length / ROWS_PER_PAGE));
    this.page = Math.min(this.page, pages - 1);
    const start = this.page * ROWS_PER_PAGE;
    const slice = this.rows.slice(start, start + ROWS_PER_PAGE);
    const agent = this.store.agents.get(this.selection.agent);
    const wanted = slice.map((f) => this.row(f, agent));
    const keep = new Set(wanted);
    for (const [key, row] of this.rowCache) {
      if (!keep.has(row.tr)) {
        row.tr.remove();
        this.rowCache.delete(key);
      }
    }
    const current = [...this.body.children];
    if (current.length !== wanted.length || current.some((tr, i) => tr !== wanted[i])) {
      wanted.forEach((tr, i) => {
        if (this.body.children[i] !== tr) this.body.insertBefore(tr, this.body.children[i] || null);
      });
    }
    const capped = this.total > this.rows.length ? ` (first ${this.rows.length} fetched)` : '';
    setText(this.summary, `${this.total} frontier${this.total === 1 ? '' : 's'}${capped}`);
    setText(this.pageLabel, this.rows.length
      ? `${start + 1}–${start + slice.length} of ${this.rows.length}` : '0 of 0');
    this.onRows(slice.length, this.total);
  }

  // The row of frontier `f` (made once, its cells brought up to date).
  row(f, agent) {
    const key = frontierKey(f.owner, f.uid);
    let row = this.rowCache.get(key);
    if (!row) {
      const id = `${f.owner}-${f.uid}`;
      const cells = Array.from({ length: 8 }, (_, i) => el('td', { class: i < 5 ? 'num' : '' }));
      const gotoButton = el('button', {
        class: 'btn small',
        dataset: { testid: `frontier-goto-${id}` },
        onclick: (e) => {
          e.stopPropagation();
          const fr = this.rowCache.get(key).frontier;
          this.selection.selectFrontier(key);
          this.goto.propose(this.selection.agent, { frontier: { owner: fr.owner, uid: fr.uid }, point: vec3(fr.mean) });
        },
      }, 'Goto');
      const tr = el('tr', {
        dataset: { testid: `frontier-row-${id}`, key },
        onclick: () => {
          this.selection.selectFrontier(key);
          const p = vec3(this.rowCache.get(key).frontier.mean);
          if (p) this.scene.flyTo(p);
        },
      }, cells, el('td', {}, gotoButton));
      row = { tr, cells, gotoButton, frontier: f };
      this.rowCache.set(key, row);
    }
    row.frontier = f;
    const seen = prunedBy(f);
    const seer = seen && (this.store.agents.get(seen.agent) || { id: seen.agent });
    const text = [String(f.owner), String(f.uid), fmtNum(f.area_m2, 2), fmtNum(f.reward, 2),
      fmtNum(f.updated_s, 1), fmtPoint(f.mean), f.observer ? fmtPoint(f.observer) : 'none',
      seen ? `${agentName(seer)} · viewpoint ${seen.viewpoint}` : '—'];
    text.forEach((t, i) => setText(row.cells[i], t));
    row.tr.classList.toggle('pruned', !!seen);
    row.tr.dataset.pruned = String(!!seen);
    row.cells[7].title = seen
      ? `Observed by ${agentName(seer)}'s viewpoint ${seen.viewpoint}: left out of the team's assignment`
      : '';
    row.tr.classList.toggle('selected', key === this.selection.frontier);
    const refusal = agent && this.goto.refusal(agent.id, { frontier: f });
    row.gotoButton.disabled = !agent || !!refusal;
    row.gotoButton.title = !agent ? 'Select an agent first'
      : refusal || `Send ${agentName(agent)} here (asks first)`;
    return row.tr;
  }

  // The owner filter lists every agent (frontiers are named by their owner).
  updateOwners() {
    const agents = [...this.store.agents.values()].sort((a, b) => a.id - b.id);
    const options = [['', 'all'], ...agents.map((a) => [String(a.id), agentName(a)])];
    const have = [...this.ownerSelect.options].map((o) => `${o.value}=${o.textContent}`).join();
    if (have === options.map(([v, t]) => `${v}=${t}`).join()) return;
    const current = this.ownerSelect.value;
    this.ownerSelect.replaceChildren(...options.map(([value, text]) => el('option', { value }, text)));
    this.ownerSelect.value = options.some(([v]) => v === current) ? current : '';
  }
}

// The server's pruned_by mark, if well formed: {agent, viewpoint} or null.
function prunedBy(f) {
  const p = f && f.pruned_by;
  if (!p || typeof p !== 'object') return null;
  const agent = uint(p.agent);
  const viewpoint = uint(p.viewpoint);
  return agent === null || viewpoint === null ? null : { agent, viewpoint };
}
