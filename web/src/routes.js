// Planned paths from GET /api/v1/route: the selected agent's route to its
// current goal (its goal frontier when it has one, else its goal point),
// kept fresh as the agent moves, and one-off routes for the goto preview.
//
// Event 'change' (detail: {agent, length_m, error}) when the tracked route
// changed; the scene draws it.

import { vec3 } from './util.js';

const REFRESH_MS = 3000;

/** The route's `to` parameter for a goto target, or null. */
export function routeEnd(target) {
  if (!target) return null;
  if (target.frontier) return `frontier:${target.frontier.owner}/${target.frontier.uid}`;
  const p = vec3(target.point);
  return p ? `point:${p.map((c) => c.toFixed(3)).join(',')}` : null;
}

function goalOf(agent) {
  if (!agent) return null;
  const f = agent.goal_frontier;
  if (f && Number.isInteger(f.owner) && Number.isInteger(f.uid)) return routeEnd({ frontier: f });
  return routeEnd({ point: agent.goal });
}

export class RouteTracker extends EventTarget {
  constructor(api, store, selection, scene) {
    super();
    this.api = api;
    this.store = store;
    this.selection = selection;
    this.scene = scene;
    this.key = null;        // "agent -> end" of the route drawn
    this.lastFetch = 0;
    this.inFlight = false;
    this.info = { agent: null, length_m: null, error: null };
    selection.addEventListener('change', () => this.check(true));
    store.addEventListener('reset', () => this.check(true));
    store.addEventListener('change', (e) => {
      if (e.detail.agents.has(this.selection.agent)) this.check(false);
    });
    setInterval(() => this.check(false), REFRESH_MS);
  }

  check(force) {
    const id = this.selection.agent;
    const end = goalOf(this.store.agents.get(id));
    const key = id !== null && end ? `${id} -> ${end}` : null;
    if (key === null) {
      if (this.key !== null) {
        this.key = null;
        this.scene.setRoute(null);
        this.publish({ agent: id, length_m: null, error: null });
      }
      return;
    }
    const due = performance.now() - this.lastFetch >= REFRESH_MS;
    if (this.inFlight || (!force && key === this.key && !due)) return;
    this.fetch(id, end, key);
  }

  async fetch(id, end, key) {
    this.inFlight = true;
    this.lastFetch = performance.now();
    try {
      const r = await this.api.get('/route', { from: `agent:${id}`, to: end });
      if (this.currentKey() !== key) return;  // the selection or goal moved on meanwhile
      this.key = key;
      this.scene.setRoute(r && r.waypoints);
      this.publish({ agent: id, length_m: r && typeof r.length_m === 'number' ? r.length_m : null, error: null });
    } catch (e) {
      if (this.currentKey() !== key) return;
      this.key = key;
      this.scene.setRoute(null);
      this.publish({ agent: id, length_m: null, error: e.status === 404 ? 'no route on the merged map' : e.message });
    } finally {
      this.inFlight = false;
      // A change meanwhile was turned away by check() (in flight) and this
      // answer was dropped: ask for the current route now, not at the next
      // refresh (the previous agent's path would stay up until then).
      if (this.currentKey() !== key) this.check(true);
    }
  }

  currentKey() {
    const id = this.selection.agent;
    const end = goalOf(this.store.agents.get(id));
    return id !== null && end ? `${id} -> ${end}` : null;
  }

  publish(info) {
    this.info = info;
    this.dispatchEvent(new CustomEvent('change', { detail: info }));
  }

  /** The route agent `id` would take to a goto target: {waypoints, length_m} or null. */
  async preview(id, target) {
    const end = routeEnd(target);
    if (!end) return null;
    try {
      const r = await this.api.get('/route', { from: `agent:${id}`, to: end });
      return r && Array.isArray(r.waypoints) ? r : null;
    } catch {
      return null;  // no route: the preview shows the marker alone
    }
  }
}
