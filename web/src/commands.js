// Commands to the agents and their lifecycle. send() posts a command and
// lists it at once as "pending"; the server's record (state created, sent,
// accepted, rejected, completed, failed) then replaces the entry and moves
// on with the stream's "commands" deltas, or with GET /api/v1/commands/ID
// for a command that has been quiet a while (e.g. during a reconnect).

import { FINAL_COMMAND_STATES } from './store.js';
import { agentName, arr, el, fmtClock, fmtPoint, num, setText, str, uint } from './util.js';

const MAX_LISTED = 200;
// Refused POSTs stay listed (the server has no record of them) up to this
// many, the newest; STOP ALL with unreachable agents adds one per agent.
const MAX_REFUSED = 20;
const POLL_MS = 3000;
const QUIET_S = 5;      // a non-terminal command unchanged this long is fetched
const WATCH_S = 600;    // ... unless it is older than this (an agent that never answers)
const POLL_BATCH = 4;   // commands fetched per poll

/**
 * What a command does, in words: "goto frontier 1/42", "explore-sync 600 s".
 * `kind` is a POST body's ("goto") or a record's ("goto_point",
 * "goto_frontier": api::to_string(CommandKind)).
 */
export function describeCommand(kind, params) {
  const p = params && typeof params === 'object' ? params : {};
  switch (kind) {
    case 'goto':
    case 'goto_point':
    case 'goto_frontier':
    case 'goto_node':
      // A teammate's frontier goes as a goto to its observer: params name both.
      if (p.frontier && typeof p.frontier === 'object') return `goto frontier ${p.frontier.owner}/${p.frontier.uid}`;
      return `goto ${fmtPoint(p.point)}`;
    case 'explore_sync':
      return `explore-sync ${num(p.duration_s) !== null ? `${p.duration_s} s` : ''}`.trim();
    case 'return_home':
      return 'return home';
    default:
      return str(kind, 'command');
  }
}

export class CommandCenter {
  constructor({ api, store, list, toast }) {
    this.api = api;
    this.store = store;
    this.list = list;  // the #command-list element
    this.toast = toast;
    this.entries = new Map();  // command id -> element
    this.localSeq = 0;
    this.refused = [];         // the local "refused" elements, oldest first
    store.addEventListener('reset', () => this.renderAll());
    store.addEventListener('change', (e) => {
      for (const c of e.detail.commands) this.renderOne(this.store.commands.get(c.id) || c);
      if (e.detail.agents.size) this.refreshNames();
    });
    setInterval(() => this.pollQuiet(), POLL_MS);
  }

  /**
   * Posts `body` to agent `id` ({kind: ...}); resolves with the command
   * record, or null when it was refused (the entry shows why).
   */
  async send(id, body) {
    const agent = this.store.agents.get(id);
    const name = agent ? agentName(agent) : `Agent ${id}`;
    this.localSeq += 1;
    const local = this.entry({
      testid: `command-local-${this.localSeq}`, state: 'pending', title: `${name} · ${describeCommand(body.kind, body)}`,
    });
    this.list.prepend(local);
    try {
      const record = await this.api.post(`/agents/${id}/commands`, body);
      local.remove();
      if (record && uint(record.id) !== null) this.store.upsertCommand(record);
      return record;
    } catch (e) {
      local.dataset.state = 'error';
      setText(local.querySelector('.cmd-state'), 'refused');
      setText(local.querySelector('.cmd-detail'), e.message);
      this.refused.push(local);
      while (this.refused.length > MAX_REFUSED) this.refused.shift().remove();
      this.toast(`${name}: ${describeCommand(body.kind, body)} refused: ${e.message}`, 'error');
      return null;
    }
  }

  stop(id) {
    return this.send(id, { kind: 'stop' });
  }

  /** Stop to every agent at once (the unreachable ones answer 409, listed). */
  async stopAll() {
    const ids = [...this.store.agents.keys()];
    if (!ids.length) {
      this.toast('No agents to stop', 'warning');
      return;
    }
    const results = await Promise.all(ids.map((id) => this.stop(id)));
    const sent = results.filter(Boolean).length;
    this.toast(`Stop sent to ${sent} of ${ids.length} agents`, sent === ids.length ? 'info' : 'warning');
  }

  async setAutonomy(id, enabled) {
    const agent = this.store.agents.get(id);
    const name = agent ? agentName(agent) : `Agent ${id}`;
    try {
      const r = await this.api.post(`/agents/${id}/autonomy`, { enabled });
      this.store.setAutonomous(id, r && typeof r.autonomous === 'boolean' ? r.autonomous : enabled);
      this.toast(`${name}: autonomous mode ${enabled ? 'on' : 'off'}`, 'info');
    } catch (e) {
      this.toast(`${name}: autonomy not changed: ${e.message}`, 'error');
    }
  }

  // -- the list ---------------------------------------------------------------

  entry({ testid, state, title }) {
    return el('li', { class: 'cmd', dataset: { testid, state } },
      el('div', { class: 'cmd-head' },
        el('span', { class: 'cmd-title' }, title),
        el('span', { class: 'cmd-state' }, state)),
      el('div', { class: 'cmd-steps' }),
      el('div', { class: 'cmd-detail' }));
  }

  renderAll() {
    for (const node of this.entries.values()) node.remove();
    this.entries.clear();
    const ids = [...this.store.commands.keys()].sort((a, b) => b - a).slice(0, MAX_LISTED);
    for (const id of ids.reverse()) this.renderOne(this.store.commands.get(id));
  }

  renderOne(c) {
    if (!c || uint(c.id) === null) return;
    let node = this.entries.get(c.id);
    if (!node) {
      node = this.entry({ testid: `command-${c.id}`, state: str(c.state, 'unknown'), title: '' });
      node.addEventListener('click', () => this.toggleHistory(c.id, node));
      this.entries.set(c.id, node);
      this.insertOrdered(c.id, node);
      this.trim();
    }
    node.dataset.state = str(c.state, 'unknown');
    node.dataset.agent = String(c.agent);
    node.dataset.kind = str(c.kind);
    setText(node.querySelector('.cmd-title'), `#${c.id} · ${this.agentLabel(c.agent)} · ${describeCommand(c.kind, c.params)}`);
    setText(node.querySelector('.cmd-state'), str(c.state, 'unknown'));
    const steps = node.querySelector('.cmd-steps');
    steps.replaceChildren(...lifecycle(c).map(([name, at]) =>
      el('span', { class: `step step-${name}` }, name, el('small', {}, at))));
    setText(node.querySelector('.cmd-detail'), str(c.reason));
  }

  agentLabel(id) {
    const a = this.store.agents.get(id);
    return a ? agentName(a) : `Agent ${id}`;
  }

  refreshNames() {
    for (const [id, node] of this.entries) {
      const c = this.store.commands.get(id);
      if (c) setText(node.querySelector('.cmd-title'), `#${c.id} · ${this.agentLabel(c.agent)} · ${describeCommand(c.kind, c.params)}`);
    }
  }

  // Newest (highest id) first; a late older command goes to its place.
  insertOrdered(id, node) {
    for (const child of this.list.children) {
      const m = /^command-(\d+)$/.exec(child.dataset.testid || '');
      if (m && Number(m[1]) < id) {
        this.list.insertBefore(node, child);
        return;
      }
    }
    this.list.append(node);
  }

  trim() {
    if (this.entries.size <= MAX_LISTED) return;
    const oldest = Math.min(...this.entries.keys());
    this.entries.get(oldest).remove();
    this.entries.delete(oldest);
  }

  async toggleHistory(id, node) {
    const open = node.querySelector('.cmd-history');
    if (open) {
      open.remove();
      return;
    }
    const box = el('ol', { class: 'cmd-history' }, el('li', {}, 'loading…'));
    node.append(box);
    try {
      const c = await this.api.get(`/commands/${id}`);
      this.store.upsertCommand(c);
      box.replaceChildren(...arr(c && c.transitions).map((t) =>
        el('li', {}, `${fmtClock(t.stamp_s)}  ${t.from ? `${t.from} → ` : ''}${str(t.to)}${t.reason ? ` (${t.reason})` : ''}`)));
      if (!box.children.length) box.append(el('li', {}, 'no transitions recorded'));
    } catch (e) {
      box.replaceChildren(el('li', {}, `history unavailable: ${e.message}`));
    }
  }

  // Asks REST about listed commands that are still open but quiet.
  pollQuiet() {
    const now = Date.now() / 1000;
    const quiet = [...this.entries.keys()]
      .map((id) => this.store.commands.get(id))
      .filter((c) => c && !FINAL_COMMAND_STATES.has(c.state) && now - num(c.updated_s, 0) > QUIET_S
        && now - num(c.created_s, 0) < WATCH_S)
      .slice(0, POLL_BATCH);
    for (const c of quiet) {
      this.api.get(`/commands/${c.id}`).then((fresh) => this.store.upsertCommand(fresh)).catch(() => {});
    }
  }
}

// The states a command went through, with the time of each relative to
// its creation: [["created", "14:03:27"], ["sent", "+0.0 s"], ...].
function lifecycle(c) {
  const created = num(c.created_s);
  const out = [['created', fmtClock(created)]];
  for (const name of ['sent', 'accepted', 'rejected', 'completed', 'failed']) {
    const at = num(c[`${name}_s`]);
    if (at !== null) out.push([name, created !== null ? `+${(at - created).toFixed(1)} s` : fmtClock(at)]);
    else if (c.state === name) out.push([name, '']);
  }
  return out;
}
