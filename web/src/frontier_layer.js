// Every alive frontier as one instance of one THREE.InstancedMesh (a unit
// sphere mapped to the frontier's covariance ellipsoid, or a sphere sized by
// reward): thousands of frontiers are one draw call. Deltas update the
// touched instances only; a removal moves the last instance into the freed
// slot; the buffers grow by doubling. When the reward reference moves, only
// what depends on it is rewritten (colours, opacities, the spheres sized by
// reward), not the ellipsoids' eigen-decompositions. Picking intersects the ray with each
// instance's ellipsoid analytically (a few multiplications per frontier)
// instead of with the sphere's triangles.

import * as THREE from 'three';
import { mergeVertices } from 'three/addons/utils/BufferGeometryUtils.js';
import { ellipsoidMatrix, sphereMatrix } from './ellipsoid.js';
import { frontierKey, num, vec3 } from './util.js';

const INITIAL_CAPACITY = 1024;
const MAGENTA = new THREE.Color('#ff2bd6');
const SIGMAS = 2;                       // ellipsoid half-axes in standard deviations
const HALF_AXIS_RANGE_M = [0.2, 1.8];   // clamp: visible, and no frontier fills a room
const REWARD_RADIUS_RANGE_M = [0.25, 1.4];
// The reward reference follows the frontiers: recomputed at most this
// often, or at once when the count moved by REF_COUNT_CHANGE of it; the
// instances are restyled only when it moved by more than REF_TOLERANCE.
const REF_INTERVAL_MS = 1000;
const REF_COUNT_CHANGE = 0.1;
const REF_TOLERANCE = 0.05;

const _m = new THREE.Matrix4();
const _inv = new THREE.Matrix4();
const _c = new THREE.Color();

export class FrontierLayer {
  constructor() {
    this.group = new THREE.Group();
    this.baseGeometry = unitSphere();
    this.material = new THREE.MeshLambertMaterial({
      color: 0xffffff,
      emissive: 0x2a0024,
      transparent: true,
      depthWrite: false,
    });
    // The height band: a frontier is shown whole or not at all, by its
    // mean's height (cut by the clip planes, ellipsoids would show as rings).
    this.band = { value: new THREE.Vector2(-1e6, 1e6) };
    // Per-instance opacity (by reward): three's materials have one opacity,
    // so an instanced attribute scales it in the fragment shader.
    this.material.onBeforeCompile = (shader) => {
      shader.uniforms.heightBand = this.band;
      shader.vertexShader = `attribute float instanceOpacity;
varying float vInstanceOpacity;
varying float vCentreZ;
${shader.vertexShader.replace('#include <begin_vertex>', `#include <begin_vertex>
\tvInstanceOpacity = instanceOpacity;
\tvCentreZ = (modelMatrix * instanceMatrix * vec4(0.0, 0.0, 0.0, 1.0)).z;`)}`;
      shader.fragmentShader = `uniform vec2 heightBand;
varying float vInstanceOpacity;
varying float vCentreZ;
${shader.fragmentShader.replace('vec4 diffuseColor = vec4( diffuse, opacity );',
    `if (vCentreZ < heightBand.x || vCentreZ > heightBand.y) discard;
\tvec4 diffuseColor = vec4( diffuse, opacity * vInstanceOpacity );`)}`;
    };
    this.sizeMode = 'ellipsoid';  // or 'reward'
    this.rewardRef = 1;           // the reward drawn at full size and opacity
    this.refAt = -Infinity;       // performance.now() of its computation
    this.refCount = 0;            // the instance count it was computed over
    this.count = 0;
    this.capacity = 0;
    this.items = [];              // slot -> frontier JSON
    this.slots = new Map();       // "owner/uid" -> slot
    this.inverse = new Float32Array(0);  // slot -> 12 floats: unit-sphere space, row-major 3x4
    this.byReward = new Uint8Array(0);   // slot -> 1 when its size follows the reward (a sphere)
    this.mesh = null;
    this.grow(INITIAL_CAPACITY);
  }

  /** Replaces every instance (a snapshot). */
  reset(frontiers) {
    this.count = 0;
    this.items.length = 0;
    this.slots.clear();
    const list = [...frontiers];
    if (list.length > this.capacity) this.grow(2 ** Math.ceil(Math.log2(list.length)));
    this.setRewardRef(list);
    for (const f of list) this.upsert(f);
    this.commit();
  }

  /** Applies a delta's upserts and removals (keys "owner/uid"). */
  update(upserted, removedKeys) {
    for (const key of removedKeys) this.remove(key);
    for (const f of upserted) this.upsert(f);
    this.refreshRewardRef();
    this.commit();
  }

  // The reference from `list` (the 95th percentile of its rewards).
  setRewardRef(list) {
    this.rewardRef = rewardReference(list);
    this.refAt = performance.now();
    this.refCount = list.length;
  }

  // Recomputes the reference from the current frontiers when due (a
  // reference kept from earlier would let one outlier dim everything) and
  // restyles the instances when it moved. Meanwhile a reward above it
  // just shows at full strength.
  refreshRewardRef() {
    const due = performance.now() - this.refAt >= REF_INTERVAL_MS
      || Math.abs(this.count - this.refCount) >= REF_COUNT_CHANGE * this.refCount;
    if (!due) return;
    const before = this.rewardRef;
    this.setRewardRef(this.items);
    if (Math.abs(this.rewardRef - before) > REF_TOLERANCE * before) this.restyle();
  }

  /** Shows only the frontiers whose mean lies in [zMin, zMax]. */
  setBand(zMin, zMax) {
    this.band.value.set(zMin, zMax);
  }

  setSizeMode(mode) {
    this.sizeMode = mode;
    this.reencode();
    this.commit();
  }

  /** The frontier JSON of a key, if alive. */
  get(key) {
    const slot = this.slots.get(key);
    return slot === undefined ? null : this.items[slot];
  }

  // Writes one frontier into its slot (a new one at the end); commit() uploads.
  upsert(f) {
    const mean = vec3(f.mean);
    if (!mean) return;
    const key = frontierKey(f.owner, f.uid);
    let slot = this.slots.get(key);
    if (slot === undefined) {
      if (this.count === this.capacity) this.grow(this.capacity * 2);
      slot = this.count;
      this.count += 1;
      this.slots.set(key, slot);
    }
    this.items[slot] = f;
    this.encode(slot);
  }

  remove(key) {
    const slot = this.slots.get(key);
    if (slot === undefined) return;
    const last = this.count - 1;
    this.slots.delete(key);
    if (slot !== last) {
      const moved = this.items[last];
      this.items[slot] = moved;
      this.slots.set(frontierKey(moved.owner, moved.uid), slot);
      this.copySlot(last, slot);
    }
    this.items.length = last;
    this.count = last;
  }

  reencode() {
    for (let i = 0; i < this.count; i += 1) this.encode(i);
  }

  // The reward reference moved: what depends on it, for every instance (an
  // ellipsoid's shape does not; its eigen-decomposition is most of encode()).
  restyle() {
    for (let i = 0; i < this.count; i += 1) {
      const f = this.items[i];
      const strength = this.strength(f);
      if (this.byReward[i]) this.setShape(i, this.rewardSphere(f, strength));
      this.setStyle(i, strength);
    }
  }

  strength(f) {
    return Math.min(1, Math.max(0, num(f.reward, 0) / this.rewardRef));
  }

  rewardSphere(f, strength) {
    const [lo, hi] = REWARD_RADIUS_RANGE_M;
    return sphereMatrix(vec3(f.mean), lo + (hi - lo) * Math.sqrt(strength));
  }

  // Writes slot's matrix, colour, opacity and picking inverse.
  encode(slot) {
    const f = this.items[slot];
    const strength = this.strength(f);
    let e = null;
    if (this.sizeMode === 'ellipsoid') {
      e = ellipsoidMatrix(vec3(f.mean), f.covariance, {
        sigmas: SIGMAS, minHalfAxis: HALF_AXIS_RANGE_M[0], maxHalfAxis: HALF_AXIS_RANGE_M[1],
      });
    }
    // Sized by reward (also when the covariance is degenerate).
    this.byReward[slot] = e ? 0 : 1;
    this.setShape(slot, e || this.rewardSphere(f, strength));
    this.setStyle(slot, strength);
  }

  // The instance matrix (column-major 4x4 `e`) and its picking inverse.
  setShape(slot, e) {
    _m.fromArray(e);
    this.mesh.setMatrixAt(slot, _m);
    _inv.copy(_m).invert();
    const t = _inv.elements;  // column-major
    const o = slot * 12;
    for (let r = 0; r < 3; r += 1) {
      this.inverse[o + r * 4] = t[r];
      this.inverse[o + r * 4 + 1] = t[4 + r];
      this.inverse[o + r * 4 + 2] = t[8 + r];
      this.inverse[o + r * 4 + 3] = t[12 + r];
    }
  }

  setStyle(slot, strength) {
    _c.copy(MAGENTA).multiplyScalar(0.55 + 0.45 * strength);
    this.mesh.setColorAt(slot, _c);
    this.opacity.array[slot] = 0.12 + 0.5 * strength;
  }

  copySlot(from, to) {
    const m = this.mesh.instanceMatrix.array;
    m.copyWithin(to * 16, from * 16, from * 16 + 16);
    const c = this.mesh.instanceColor.array;
    c.copyWithin(to * 3, from * 3, from * 3 + 3);
    this.opacity.array[to] = this.opacity.array[from];
    this.inverse.copyWithin(to * 12, from * 12, from * 12 + 12);
    this.byReward[to] = this.byReward[from];
  }

  // Uploads the buffers (whole: removals scatter changes over them; 5,000
  // frontiers are 400 KB, well within a frame).
  commit() {
    this.mesh.count = this.count;
    this.mesh.instanceMatrix.needsUpdate = true;
    if (this.mesh.instanceColor) this.mesh.instanceColor.needsUpdate = true;
    this.opacity.needsUpdate = true;
  }

  // A new InstancedMesh of `capacity`, the current instances copied in.
  grow(capacity) {
    const old = this.mesh;
    const geometry = this.baseGeometry.clone();
    const opacity = new THREE.InstancedBufferAttribute(new Float32Array(capacity), 1);
    opacity.setUsage(THREE.DynamicDrawUsage);
    geometry.setAttribute('instanceOpacity', opacity);
    const mesh = new THREE.InstancedMesh(geometry, this.material, capacity);
    mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    mesh.setColorAt(0, MAGENTA);  // creates instanceColor
    mesh.instanceColor.setUsage(THREE.DynamicDrawUsage);
    // The instances span the map and move: the whole-mesh bounding sphere
    // would need recomputing on every change, for culling nothing.
    mesh.frustumCulled = false;
    mesh.renderOrder = 2;
    const inverse = new Float32Array(capacity * 12);
    const byReward = new Uint8Array(capacity);
    if (old) {
      mesh.instanceMatrix.array.set(old.instanceMatrix.array.subarray(0, this.count * 16));
      mesh.instanceColor.array.set(old.instanceColor.array.subarray(0, this.count * 3));
      opacity.array.set(this.opacity.array.subarray(0, this.count));
      inverse.set(this.inverse.subarray(0, this.count * 12));
      byReward.set(this.byReward.subarray(0, this.count));
      this.group.remove(old);
      old.geometry.dispose();
      old.dispose();
    }
    this.mesh = mesh;
    this.opacity = opacity;
    this.inverse = inverse;
    this.byReward = byReward;
    this.capacity = capacity;
    mesh.count = this.count;
    this.group.add(mesh);
  }

  /**
   * The nearest frontier the ray enters within the height band [zMin, zMax]
   * (what the clip shows): {key, frontier, point, distance} or null.
   */
  pick(ray, zMin, zMax) {
    if (!this.group.visible) return null;
    const { origin: o, direction: d } = ray;
    const inv = this.inverse;
    let best = null;
    for (let i = 0; i < this.count; i += 1) {
      const k = i * 12;
      // Ray in the unit sphere's space: o' = A^-1 o + b, d' = A^-1 d.
      const ox = inv[k] * o.x + inv[k + 1] * o.y + inv[k + 2] * o.z + inv[k + 3];
      const oy = inv[k + 4] * o.x + inv[k + 5] * o.y + inv[k + 6] * o.z + inv[k + 7];
      const oz = inv[k + 8] * o.x + inv[k + 9] * o.y + inv[k + 10] * o.z + inv[k + 11];
      const dx = inv[k] * d.x + inv[k + 1] * d.y + inv[k + 2] * d.z;
      const dy = inv[k + 4] * d.x + inv[k + 5] * d.y + inv[k + 6] * d.z;
      const dz = inv[k + 8] * d.x + inv[k + 9] * d.y + inv[k + 10] * d.z;
      const a = dx * dx + dy * dy + dz * dz;
      const b = ox * dx + oy * dy + oz * dz;
      const c = ox * ox + oy * oy + oz * oz - 1;
      const disc = b * b - a * c;
      if (disc < 0 || a === 0) continue;
      let t = (-b - Math.sqrt(disc)) / a;
      if (t < 0) t = (-b + Math.sqrt(disc)) / a;  // the camera is inside it
      if (t < 0 || (best && t >= best.distance)) continue;
      const mean = vec3(this.items[i].mean);
      if (mean[2] < zMin || mean[2] > zMax) continue;
      best = { slot: i, distance: t };
    }
    if (!best) return null;
    const f = this.items[best.slot];
    const point = new THREE.Vector3().copy(d).multiplyScalar(best.distance).add(o);
    return { key: frontierKey(f.owner, f.uid), frontier: f, point, distance: best.distance };
  }

  /** Calls fn(frontier, slot) for every instance (screen-space picking). */
  forEach(fn) {
    for (let i = 0; i < this.count; i += 1) fn(this.items[i], i);
  }
}

// A geodesic unit sphere of 80 triangles on 42 shared vertices: round
// enough under smooth shading at frontier sizes, and the draw cost is per
// triangle (a software rasteriser draws 6,000 of these in about 0.5 s, twice
// as fast as a 12x8 UV sphere).
function unitSphere() {
  const ico = new THREE.IcosahedronGeometry(1, 1);
  ico.deleteAttribute('normal');
  ico.deleteAttribute('uv');
  const g = mergeVertices(ico);
  g.computeVertexNormals();
  ico.dispose();
  return g;
}

// The 95th percentile of the rewards: one outlier does not dim the rest.
// (A typed array sorts numerically without a comparator: several times
// faster at thousands of frontiers, and this runs once a second.)
function rewardReference(list) {
  const all = new Float64Array(list.length);
  let n = 0;
  for (const f of list) {
    const r = num(f.reward, 0);
    if (r > 0) all[n++] = r;
  }
  if (!n) return 1;
  const rewards = all.subarray(0, n).sort();
  return rewards[Math.min(n - 1, Math.floor(n * 0.95))];
}
