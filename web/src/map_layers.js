// The map's static-ish layers: the merged topometric graph (white), each
// agent's trajectory (its trajectory nodes in stamp order, then its live
// position) and, on demand, the viewpoints' visible meshes fetched from
// REST. Each rebuilds its geometry from the store when told it changed
// (the scene throttles that).

import * as THREE from 'three';
import { Line2 } from 'three/addons/lines/Line2.js';
import { LineGeometry } from 'three/addons/lines/LineGeometry.js';
import { LineMaterial } from 'three/addons/lines/LineMaterial.js';
import { viewpointKey } from './store.js';
import { agentColour, arr, num, uint, vec3 } from './util.js';

export class GraphLayer {
  constructor(clippingPlanes) {
    this.group = new THREE.Group();
    this.edges = new THREE.LineSegments(
      new THREE.BufferGeometry(),
      new THREE.LineBasicMaterial({
        color: 0xffffff, transparent: true, opacity: 0.85, depthWrite: false, clippingPlanes,
      }),
    );
    this.nodes = new THREE.Points(
      new THREE.BufferGeometry(),
      new THREE.PointsMaterial({
        color: 0xffffff, size: 3, sizeAttenuation: false, transparent: true, opacity: 0.8,
        depthWrite: false, clippingPlanes,
      }),
    );
    for (const o of [this.edges, this.nodes]) {
      o.frustumCulled = false;
      o.renderOrder = 6;  // over the frontiers (2) and the trajectories (5) under it
      this.group.add(o);
    }
  }

  rebuild(store) {
    const nodePositions = new Float32Array(store.nodes.size * 3);
    let n = 0;
    for (const node of store.nodes.values()) {
      const p = vec3(node.position);
      if (!p) continue;
      nodePositions.set(p, n * 3);
      n += 1;
    }
    const edgePositions = new Float32Array(store.edges.size * 6);
    let e = 0;
    for (const edge of store.edges.values()) {
      // Both ends are nodes of the edge's agent (api/types.h TopoEdge).
      const a = store.nodes.get(`${edge.agent}/${edge.from}`);
      const b = store.nodes.get(`${edge.agent}/${edge.to}`);
      const pa = a && vec3(a.position);
      const pb = b && vec3(b.position);
      if (!pa || !pb) continue;
      edgePositions.set(pa, e * 6);
      edgePositions.set(pb, e * 6 + 3);
      e += 1;
    }
    replacePositions(this.nodes, nodePositions.subarray(0, n * 3));
    replacePositions(this.edges, edgePositions.subarray(0, e * 6));
  }
}

function replacePositions(object, positions) {
  const old = object.geometry;
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  object.geometry = geometry;
  old.dispose();
}

export class TrajectoryLayer {
  constructor(clippingPlanes) {
    this.group = new THREE.Group();
    this.clippingPlanes = clippingPlanes;
    this.lines = new Map();  // agent id -> Line2
    this.resolution = new THREE.Vector2(1, 1);
  }

  setResolution(width, height) {
    this.resolution.set(width, height);
    for (const line of this.lines.values()) line.material.resolution.copy(this.resolution);
  }

  rebuild(store) {
    const trajectories = store.trajectories();
    const seen = new Set();
    for (const [id, agent] of store.agents) {
      const points = [];
      for (const node of trajectories.get(id) || []) {
        const p = vec3(node.position);
        if (p) points.push(...p);
      }
      const live = vec3(agent.position);
      if (live) points.push(...live);
      if (points.length < 6) continue;
      seen.add(id);
      let line = this.lines.get(id);
      if (!line) {
        const material = new LineMaterial({
          color: new THREE.Color(agentColour(id)).getHex(),
          linewidth: 5,  // wide: the white graph runs along its middle
          transparent: true,
          opacity: 0.7,
          depthWrite: false,
        });
        material.clippingPlanes = this.clippingPlanes;
        material.resolution.copy(this.resolution);
        line = new Line2(new LineGeometry(), material);
        line.renderOrder = 5;
        this.lines.set(id, line);
        this.group.add(line);
      }
      const geometry = new LineGeometry();
      geometry.setPositions(points);
      line.geometry.dispose();
      line.geometry = geometry;
    }
    for (const [id, line] of this.lines) {
      if (seen.has(id)) continue;
      this.group.remove(line);
      line.geometry.dispose();
      line.material.dispose();
      this.lines.delete(id);
    }
  }
}

const MAX_MESHES = 60;     // newest viewpoints drawn; each is up to 40,000 triangles
const MAX_IN_FLIGHT = 2;   // mesh requests at once

export class ViewpointLayer {
  constructor(api, clippingPlanes, onLoaded) {
    this.api = api;
    this.onLoaded = onLoaded;  // a mesh arrived: the scene redraws
    this.group = new THREE.Group();
    this.material = new THREE.MeshLambertMaterial({
      color: 0x7b9cc2, transparent: true, opacity: 0.3, side: THREE.DoubleSide,
      depthWrite: false, clippingPlanes,
    });
    this.meshes = new Map();   // "agent/id" -> {mesh, stamp}
    this.wanted = new Map();   // "agent/id" -> summary: the newest MAX_MESHES viewpoints
    this.queue = [];           // viewpoint summaries to fetch
    this.inFlight = new Set(); // "agent/id" of the requests out (this generation's)
    this.enabled = false;
    this.group.visible = false;
    this.generation = 0;       // bumped on disable: late answers are dropped
  }

  setEnabled(on, store) {
    this.enabled = on;
    this.group.visible = on;
    if (on) {
      this.sync(store);
    } else {
      this.generation += 1;
      this.queue = [];
      this.wanted.clear();
      // The requests out finish on their own (and are dropped): a new
      // generation does not wait for them.
      this.inFlight = new Set();
      for (const key of [...this.meshes.keys()]) this.drop(key);
    }
  }

  /** Brings the meshes in line with the newest MAX_MESHES viewpoints. */
  sync(store) {
    if (!this.enabled) return;
    const newest = [...store.viewpoints.values()]
      .sort((a, b) => num(b.stamp_s, 0) - num(a.stamp_s, 0))
      .slice(0, MAX_MESHES);
    this.wanted = new Map(newest.map((v) => [viewpointKey(v), v]));
    for (const key of [...this.meshes.keys()]) if (!this.wanted.has(key)) this.drop(key);
    // Not the ones out already: their answers come (and are checked) anyway.
    this.queue = newest.filter((v) => !this.inFlight.has(viewpointKey(v)) && this.stale(v));
    this.pump();
  }

  // True when viewpoint summary `v` has no mesh, or one of an older stamp.
  stale(v) {
    const have = this.meshes.get(viewpointKey(v));
    return !have || have.stamp !== v.stamp_s;
  }

  drop(key) {
    const entry = this.meshes.get(key);
    if (!entry) return;
    this.group.remove(entry.mesh);
    entry.mesh.geometry.dispose();
    this.meshes.delete(key);
  }

  pump() {
    while (this.inFlight.size < MAX_IN_FLIGHT && this.queue.length) {
      const v = this.queue.shift();
      const key = viewpointKey(v);
      const { generation, inFlight } = this;
      inFlight.add(key);
      this.api.get(`/viewpoints/${v.agent}/${v.id}`)
        .then((full) => this.arrived(generation, v, full))
        .catch(() => {})  // evicted meanwhile (404) or offline: the next sync asks again
        .finally(() => { inFlight.delete(key); this.pump(); });
    }
  }

  // A mesh answer: kept only if still wanted (the cap holds), and asked
  // again when the viewpoint changed while it was out.
  arrived(generation, v, full) {
    if (generation !== this.generation) return;
    const want = this.wanted.get(viewpointKey(v));
    if (!want) return;
    this.add(v, full);
    if (want.stamp_s !== v.stamp_s) this.queue.push(want);  // pumped when this request ends
  }

  add(summary, full) {
    const vertices = arr(full && full.vertices);
    const triangles = arr(full && full.triangles);
    if (vertices.length < 9 || triangles.length < 3) return;
    const key = viewpointKey(summary);
    this.drop(key);
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(Float32Array.from(vertices, (x) => num(x, 0)), 3));
    const vertexCount = vertices.length / 3;
    const index = Uint32Array.from(triangles, (i) => {
      const k = uint(i, 0);
      return k < vertexCount ? k : 0;
    });
    geometry.setIndex(new THREE.BufferAttribute(index, 1));
    geometry.computeVertexNormals();
    const mesh = new THREE.Mesh(geometry, this.material);
    mesh.userData.viewpoint = key;
    this.meshes.set(key, { mesh, stamp: summary.stamp_s });
    this.group.add(mesh);
    this.onLoaded();
  }

  /** The meshes, for raycasting goto targets. */
  pickables() {
    return this.enabled ? [...this.meshes.values()].map((e) => e.mesh) : [];
  }
}
