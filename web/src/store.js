// The dashboard's picture of the mission, fed by the stream: a snapshot
// replaces everything, a delta upserts and removes by key. Items keep the
// server's JSON forms (server/src/json_codec.cpp); entries without a usable
// key are dropped, other missing fields are the readers' business (util.js).
//
// Events: 'reset' after a snapshot; 'change' after a delta, detail:
//   {agents: Set<id>, frontiersUpserted: [f], frontiersRemoved: [key],
//    graph: bool, viewpointsUpserted: [v], viewpointsRemoved: [key],
//    commands: [c], events: [e], coverage: [sample]}
// ('change' is also sent for what REST answers carry: commands, the autonomy
// switch, older coverage samples).

import { arr, frontierKey, num, uint } from './util.js';

const MAX_EVENTS = 2000;
// Commands kept: the newest MAX_COMMANDS, and any older one still open
// (an agent may yet answer it).
const MAX_COMMANDS = 2000;

/** The states a command does not leave (storage/src/records.cpp is_terminal). */
export const FINAL_COMMAND_STATES = new Set(['rejected', 'completed', 'failed']);

const nodeKey = (n) => `${n.agent}/${n.id}`;
const edgeKey = (e) => `${e.agent}/${e.from}/${e.to}`;
/** A viewpoint's key in the store ("agent/id"). */
export const viewpointKey = (v) => `${v.agent}/${v.id}`;

function hasKeys(item, ...names) {
  return item && typeof item === 'object' && names.every((n) => uint(item[n]) !== null);
}

function emptyChange() {
  return {
    agents: new Set(), frontiersUpserted: [], frontiersRemoved: [], graph: false,
    viewpointsUpserted: [], viewpointsRemoved: [], commands: [], events: [], coverage: [],
  };
}

export class MissionStore extends EventTarget {
  constructor() {
    super();
    this.clear();
  }

  clear() {
    this.revision = 0;
    this.agents = new Map();      // id -> agent
    this.frontiers = new Map();   // "owner/uid" -> frontier
    this.nodes = new Map();       // "agent/id" -> topometric node
    this.edges = new Map();       // "agent/from/to" -> edge
    this.viewpoints = new Map();  // "agent/id" -> viewpoint summary
    this.commands = new Map();    // id -> command (MAX_COMMANDS and the open ones)
    this.events = new Map();      // id -> event (the newest MAX_EVENTS)
    this.coverage = [];           // coverage samples by index (time order)
  }

  /** Applies one stream message; unknown types are ignored. */
  apply(msg) {
    if (msg.type === 'snapshot') this.applySnapshot(msg);
    else if (msg.type === 'delta') this.applyDelta(msg);
  }

  applySnapshot(msg) {
    this.clear();
    this.revision = num(msg.revision, 0);
    for (const a of arr(msg.agents)) if (hasKeys(a, 'id')) this.agents.set(a.id, a);
    for (const f of arr(msg.frontiers)) {
      if (hasKeys(f, 'owner', 'uid')) this.frontiers.set(frontierKey(f.owner, f.uid), f);
    }
    for (const n of arr(msg.topo_nodes)) if (hasKeys(n, 'agent', 'id')) this.nodes.set(nodeKey(n), n);
    for (const e of arr(msg.topo_edges)) {
      if (hasKeys(e, 'agent', 'from', 'to')) this.edges.set(edgeKey(e), e);
    }
    for (const v of arr(msg.viewpoints)) {
      if (hasKeys(v, 'agent', 'id')) this.viewpoints.set(viewpointKey(v), v);
    }
    for (const c of arr(msg.commands)) if (hasKeys(c, 'id')) this.commands.set(c.id, c);
    this.trimCommands();
    for (const e of arr(msg.events)) if (hasKeys(e, 'id')) this.events.set(e.id, e);
    this.trimEvents();
    this.mergeCoverage(msg.coverage);
    this.dispatchEvent(new Event('reset'));
  }

  applyDelta(msg) {
    this.revision = num(msg.revision, this.revision);
    const ch = emptyChange();
    for (const a of arr(msg.agents)) {
      if (!hasKeys(a, 'id')) continue;
      this.agents.set(a.id, a);
      ch.agents.add(a.id);
    }
    for (const f of arr(msg.frontiers)) {
      if (!hasKeys(f, 'owner', 'uid')) continue;
      this.frontiers.set(frontierKey(f.owner, f.uid), f);
      ch.frontiersUpserted.push(f);
    }
    for (const f of arr(msg.frontiers_removed)) {
      if (!hasKeys(f, 'owner', 'uid')) continue;
      const key = frontierKey(f.owner, f.uid);
      if (this.frontiers.delete(key)) ch.frontiersRemoved.push(key);
    }
    for (const n of arr(msg.topo_nodes)) {
      if (hasKeys(n, 'agent', 'id')) { this.nodes.set(nodeKey(n), n); ch.graph = true; }
    }
    for (const n of arr(msg.topo_nodes_removed)) {
      if (hasKeys(n, 'agent', 'id') && this.nodes.delete(nodeKey(n))) ch.graph = true;
    }
    for (const e of arr(msg.topo_edges)) {
      if (hasKeys(e, 'agent', 'from', 'to')) { this.edges.set(edgeKey(e), e); ch.graph = true; }
    }
    for (const e of arr(msg.topo_edges_removed)) {
      if (hasKeys(e, 'agent', 'from', 'to') && this.edges.delete(edgeKey(e))) ch.graph = true;
    }
    for (const v of arr(msg.viewpoints)) {
      if (!hasKeys(v, 'agent', 'id')) continue;
      this.viewpoints.set(viewpointKey(v), v);
      ch.viewpointsUpserted.push(v);
    }
    for (const v of arr(msg.viewpoints_removed)) {
      if (!hasKeys(v, 'agent', 'id')) continue;
      const key = viewpointKey(v);
      if (this.viewpoints.delete(key)) ch.viewpointsRemoved.push(key);
    }
    for (const c of arr(msg.commands)) if (this.putCommand(c)) ch.commands.push(c);
    this.trimCommands();
    for (const e of arr(msg.events)) {
      if (!hasKeys(e, 'id')) continue;
      this.events.set(e.id, e);
      ch.events.push(e);
    }
    this.trimEvents();
    ch.coverage = this.mergeCoverage(msg.coverage);
    this.dispatchEvent(new CustomEvent('change', { detail: ch }));
  }

  /**
   * Keeps the newer of two versions of a command (the stream and a REST
   * answer may arrive in either order); true when it was stored.
   */
  putCommand(c) {
    if (!hasKeys(c, 'id')) return false;
    const known = this.commands.get(c.id);
    if (known && num(known.updated_s, 0) > num(c.updated_s, 0)) return false;
    this.commands.set(c.id, c);
    return true;
  }

  /** A command from a REST answer (POST, GET /commands/ID). */
  upsertCommand(c) {
    if (!this.putCommand(c)) return;
    this.trimCommands();
    const ch = emptyChange();
    ch.commands.push(c);
    this.dispatchEvent(new CustomEvent('change', { detail: ch }));
  }

  /** The autonomy switch as POST /agents/ID/autonomy answered it. */
  setAutonomous(id, on) {
    const a = this.agents.get(id);
    if (!a) return;
    this.agents.set(id, { ...a, autonomous: on });
    const ch = emptyChange();
    ch.agents.add(id);
    this.dispatchEvent(new CustomEvent('change', { detail: ch }));
  }

  /** Older coverage samples from GET /api/v1/coverage (the snapshot holds the newest). */
  addCoverage(samples) {
    const ch = emptyChange();
    ch.coverage = this.mergeCoverage(samples);
    if (ch.coverage.length) this.dispatchEvent(new CustomEvent('change', { detail: ch }));
  }

  /**
   * Merges samples into this.coverage (sorted by index; a sample replaces
   * the one of its index: a delta may revise one) and returns the usable
   * ones. One pass over the stored samples from the first incoming index
   * on: a delta's samples at the end cost only themselves, a backfill's
   * older page one pass over the whole series.
   */
  mergeCoverage(samples) {
    const incoming = arr(samples).filter((c) => c && typeof c === 'object' && uint(c.index) !== null
      && num(c.t_s) !== null && num(c.explored_m3) !== null);
    if (!incoming.length) return incoming;
    // Stable: of two samples with one index the later (newer) stays last.
    incoming.sort((a, b) => a.index - b.index);
    const list = this.coverage;
    // The first stored sample not before the incoming ones (binary search).
    let lo = 0;
    let hi = list.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (list[mid].index < incoming[0].index) lo = mid + 1;
      else hi = mid;
    }
    const tail = list.splice(lo);
    let i = 0;
    for (let j = 0; j < incoming.length; j += 1) {
      const c = incoming[j];
      if (j + 1 < incoming.length && incoming[j + 1].index === c.index) continue;  // revised in this batch
      while (i < tail.length && tail[i].index < c.index) list.push(tail[i++]);
      if (i < tail.length && tail[i].index === c.index) i += 1;  // replaced
      list.push(c);
    }
    while (i < tail.length) list.push(tail[i++]);
    return incoming;
  }

  // Drops the oldest closed commands beyond the newest MAX_COMMANDS.
  trimCommands() {
    if (this.commands.size <= MAX_COMMANDS) return;
    const ids = [...this.commands.keys()].sort((a, b) => b - a);
    for (const id of ids.slice(MAX_COMMANDS)) {
      if (FINAL_COMMAND_STATES.has(this.commands.get(id).state)) this.commands.delete(id);
    }
  }

  trimEvents() {
    if (this.events.size <= MAX_EVENTS) return;
    const ids = [...this.events.keys()].sort((a, b) => a - b);
    for (const id of ids.slice(0, ids.length - MAX_EVENTS)) this.events.delete(id);
  }

  /** Every agent's trajectory nodes in stamp order: Map agent id -> [node]. */
  trajectories() {
    const out = new Map();
    for (const n of this.nodes.values()) {
      if (n.kind !== 'trajectory') continue;
      let list = out.get(n.agent);
      if (!list) out.set(n.agent, (list = []));
      list.push(n);
    }
    for (const list of out.values()) {
      list.sort((a, b) => num(a.stamp_s, 0) - num(b.stamp_s, 0) || a.id - b.id);
    }
    return out;
  }
}

