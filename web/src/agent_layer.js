// The agents in the 3D view: a marker per agent, pointing along its heading
// (an arrow for a UGV, an arrow in a rotor ring for a UAV), its name as a
// label, and a small diamond at its current goal. Markers keep a constant
// size on screen (the scene calls scaleToScreen each frame), so agents stay
// visible over a whole mine.

import * as THREE from 'three';
import { CSS2DObject } from 'three/addons/renderers/CSS2DRenderer.js';
import { agentColour, agentName, num, str, vec3 } from './util.js';

const MARKER_PX = 30;  // an agent's marker length on screen
const GOAL_PX = 12;

function arrowGeometry() {
  const s = new THREE.Shape();
  s.moveTo(0.55, 0);
  s.lineTo(-0.45, 0.42);
  s.lineTo(-0.22, 0);
  s.lineTo(-0.45, -0.42);
  s.closePath();
  const g = new THREE.ExtrudeGeometry(s, { depth: 0.16, bevelEnabled: false });
  g.translate(0, 0, -0.08);
  return g;
}

const ARROW = arrowGeometry();
const RING = new THREE.TorusGeometry(0.62, 0.07, 6, 32);
const HALO = new THREE.RingGeometry(0.78, 0.9, 40);
const GOAL = new THREE.OctahedronGeometry(0.5, 0);

export class AgentLayer {
  constructor(clippingPlanes) {
    this.group = new THREE.Group();
    this.clippingPlanes = clippingPlanes;
    this.agents = new Map();  // id -> {root, body, label, goal, halo, kind}
    this.selected = null;
    this.zRange = [-Infinity, Infinity];
  }

  entry(id) {
    let e = this.agents.get(id);
    if (e) return e;
    const colour = new THREE.Color(agentColour(id));
    const material = new THREE.MeshLambertMaterial({
      color: colour, emissive: colour.clone().multiplyScalar(0.35),
      transparent: true, clippingPlanes: this.clippingPlanes,
      depthTest: false,  // an agent is never hidden behind frontiers or meshes
    });
    const root = new THREE.Group();
    const body = new THREE.Group();
    root.add(body);
    const halo = new THREE.Mesh(HALO, new THREE.MeshBasicMaterial({
      color: 0xffffff, transparent: true, opacity: 0.9, side: THREE.DoubleSide, depthTest: false,
    }));
    halo.visible = false;
    halo.renderOrder = 21;
    root.add(halo);
    const labelEl = document.createElement('div');
    labelEl.className = 'agent-label';
    labelEl.style.setProperty('--agent-colour', agentColour(id));
    const label = new CSS2DObject(labelEl);
    label.center.set(-0.25, 1.4);
    root.add(label);
    const goal = new THREE.Mesh(GOAL, new THREE.MeshBasicMaterial({
      color: colour, wireframe: true, clippingPlanes: this.clippingPlanes,
    }));
    goal.visible = false;
    goal.renderOrder = 19;
    this.group.add(root, goal);
    e = { id, root, body, label, labelEl, goal, halo, material, kind: null };
    this.agents.set(id, e);
    return e;
  }

  /** Brings the markers in line with the store's agents. */
  update(agents) {
    for (const [id, a] of agents) {
      const e = this.entry(id);
      const kind = str(a.kind, 'unknown');
      if (kind !== e.kind) {
        e.body.clear();
        const arrow = new THREE.Mesh(ARROW, e.material);
        arrow.userData.agent = id;
        arrow.renderOrder = 20;  // over the transparent layers
        if (kind === 'uav') {
          arrow.scale.setScalar(0.75);
          const ring = new THREE.Mesh(RING, e.material);
          ring.userData.agent = id;
          ring.renderOrder = 20;
          e.body.add(ring);
        }
        e.body.add(arrow);
        e.kind = kind;
      }
      const p = vec3(a.position);
      e.root.visible = !!p;
      if (p) e.root.position.set(...p);
      e.body.rotation.z = num(a.yaw_rad, 0);
      // Out of contact: drawn faded, where it was last heard.
      e.material.opacity = a.reachable === true && a.link !== 'down' ? 1 : 0.45;
      e.labelEl.textContent = agentName(a);
      e.labelEl.classList.toggle('stale', a.reachable !== true);
      const g = vec3(a.goal);
      e.goal.visible = !!g;
      if (g) e.goal.position.set(...g);
    }
    for (const [id, e] of this.agents) {
      if (agents.has(id)) continue;
      this.group.remove(e.root, e.goal);
      e.label.element.remove();
      e.material.dispose();
      this.agents.delete(id);
    }
    this.applySelection();
    this.applyClip();
  }

  setSelected(id) {
    this.selected = id;
    this.applySelection();
    this.applyClip();
  }

  applySelection() {
    for (const [id, e] of this.agents) {
      e.halo.visible = id === this.selected;
      e.labelEl.classList.toggle('selected', id === this.selected);
    }
  }

  /** Labels are HTML, not clipped by the planes: hidden by hand outside the band. */
  setZRange(zMin, zMax) {
    this.zRange = [zMin, zMax];
    this.applyClip();
  }

  applyClip() {
    const [lo, hi] = this.zRange;
    for (const e of this.agents.values()) {
      const z = e.root.position.z;
      e.label.visible = e.root.visible && z >= lo && z <= hi;
      e.halo.visible = e.label.visible && e.id === this.selected;
    }
  }

  /** Constant on-screen size: world metres per pixel at each marker's distance. */
  scaleToScreen(camera, viewportHeight) {
    const k = (2 * Math.tan(THREE.MathUtils.degToRad(camera.fov) / 2)) / Math.max(1, viewportHeight);
    for (const e of this.agents.values()) {
      const d = camera.position.distanceTo(e.root.position);
      e.root.scale.setScalar(Math.max(0.9, d * k * MARKER_PX));
      const dg = camera.position.distanceTo(e.goal.position);
      e.goal.scale.setScalar(Math.max(0.3, dg * k * GOAL_PX));
    }
  }

  /** The meshes a click can hit (userData.agent is the id). */
  pickables() {
    const out = [];
    for (const e of this.agents.values()) if (e.root.visible) out.push(...e.body.children);
    return out;
  }
}
