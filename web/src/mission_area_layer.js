// Each agent's mission area (its geofence: the agent's status carries it,
// `mission_area` {min: [x,y,z], max: [x,y,z]} in REST and stream agents) as
// a thin wireframe box, one per distinct area: agents that share an area
// share its box, whose edges are striped in their colours (one agent's box
// is in its colour). The agents' statuses arrive ten times a second; the
// boxes are rebuilt only when an area, or who shares it, changed.

import * as THREE from 'three';
import { agentColour, vec3 } from './util.js';

const STRIPES_PER_AGENT = 3;  // on each edge of a shared box, per agent

/** An agent's mission area {min, max} if well formed (min below max on every axis), else null. */
export function missionArea(agent) {
  const area = agent && agent.mission_area;
  if (!area || typeof area !== 'object') return null;
  const min = vec3(area.min);
  const max = vec3(area.max);
  if (!min || !max || !min.every((v, i) => v < max[i])) return null;
  return { min, max };
}

export class MissionAreaLayer {
  constructor(clippingPlanes) {
    this.group = new THREE.Group();
    this.lines = new THREE.LineSegments(
      new THREE.BufferGeometry(),
      new THREE.LineBasicMaterial({
        vertexColors: true, transparent: true, opacity: 0.8, depthWrite: false, clippingPlanes,
      }),
    );
    this.lines.frustumCulled = false;
    this.lines.renderOrder = 4;  // under the trajectories (5) and the graph (6)
    this.group.add(this.lines);
    this.areas = [];      // [{min, max, agents: [id ascending]}], by their first agent
    this.signature = '';  // what the boxes were built from
  }

  get count() {
    return this.areas.length;
  }

  /** Brings the boxes in line with the agents' areas; true when they were rebuilt. */
  update(agents) {
    const byCorners = new Map();
    for (const [id, a] of agents) {
      const area = missionArea(a);
      if (!area) continue;
      const key = [...area.min, ...area.max].join(',');
      let entry = byCorners.get(key);
      if (!entry) byCorners.set(key, (entry = { ...area, key, agents: [] }));
      entry.agents.push(id);
    }
    const areas = [...byCorners.values()];
    for (const e of areas) e.agents.sort((x, y) => x - y);
    areas.sort((x, y) => x.agents[0] - y.agents[0]);
    const signature = areas.map((e) => `${e.agents.join('+')}@${e.key}`).join(';');
    if (signature === this.signature) return false;
    this.signature = signature;
    this.areas = areas;
    this.rebuild();
    return true;
  }

  rebuild() {
    const positions = [];
    const colours = [];
    const c = new THREE.Color();
    for (const { min, max, agents } of this.areas) {
      const corner = (i) => [i & 1 ? max[0] : min[0], i & 2 ? max[1] : min[1], i & 4 ? max[2] : min[2]];
      const stripes = agents.length === 1 ? 1 : agents.length * STRIPES_PER_AGENT;
      // The 12 edges: corner pairs that differ in one coordinate.
      for (let i = 0; i < 8; i += 1) {
        for (const bit of [1, 2, 4]) {
          if (i & bit) continue;
          const a = corner(i);
          const b = corner(i | bit);
          for (let s = 0; s < stripes; s += 1) {
            for (const t of [s / stripes, (s + 1) / stripes]) {
              positions.push(a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t);
            }
            c.set(agentColour(agents[s % agents.length]));
            colours.push(c.r, c.g, c.b, c.r, c.g, c.b);
          }
        }
      }
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(positions, 3));
    geometry.setAttribute('color', new THREE.Float32BufferAttribute(colours, 3));
    this.lines.geometry.dispose();
    this.lines.geometry = geometry;
  }

  /** The boxes drawn, for tests: [{min, max, agents}]. */
  describe() {
    return this.areas.map(({ min, max, agents }) => ({ min, max, agents: [...agents] }));
  }
}
