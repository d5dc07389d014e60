// The 3D view: renderer, camera (Z up, top-down by default), orbit controls,
// the height clip, and the layers (graph, trajectories, frontiers,
// viewpoint meshes, the agents' mission areas, agents, the selected agent's
// planned path, the goto preview). It follows the store by itself and
// draws only when something changed (render on demand). Picking returns
// what lies under a click; what a click means (select, goto target) is the
// caller's.
//
// Events: 'click' (detail: {clientX, clientY}: a click without a drag),
// 'bounds' (the map's extent changed: detail THREE.Box3).

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { CSS2DRenderer } from 'three/addons/renderers/CSS2DRenderer.js';
import { Line2 } from 'three/addons/lines/Line2.js';
import { LineGeometry } from 'three/addons/lines/LineGeometry.js';
import { LineMaterial } from 'three/addons/lines/LineMaterial.js';
import { AgentLayer } from './agent_layer.js';
import { FrontierLayer } from './frontier_layer.js';
import { GraphLayer, TrajectoryLayer, ViewpointLayer } from './map_layers.js';
import { MissionAreaLayer } from './mission_area_layer.js';
import { frontierKey, vec3 } from './util.js';

const REBUILD_INTERVAL_MS = 300;  // graph and trajectories at most this often
const CLICK_SLOP_PX = 5;          // a pointer that moved more was a drag
const PICK_RADIUS_PX = 9;         // screen-space tolerance for nodes and small frontiers
const MARKER_PX = 26;             // the goto preview and selected-frontier rings
const FLY_MS = 450;
// Redraws for data (not for the camera) wait at least this long, and at
// least twice the last frame's cost: on a slow (software) renderer the
// stream's 10 deltas a second must not keep it busy and the page stuck.
const DATA_REDRAW_MIN_MS = 100;
const DATA_REDRAW_MAX_MS = 2000;
const UNCLIPPED = 1e6;

export class SceneView extends EventTarget {
  constructor(container, store, api) {
    super();
    this.container = container;
    this.store = store;
    this.ok = false;
    // A software rasteriser (no GPU driver: SwiftShader, llvmpipe) pays for
    // multisampling and high-DPI pixels several times over: without them,
    // thousands of frontiers still draw in well under a second.
    this.software = softwareRendering();
    try {
      this.renderer = new THREE.WebGLRenderer({ antialias: !this.software });
    } catch (e) {
      container.append(Object.assign(document.createElement('div'), {
        className: 'scene-error',
        textContent: `3D view unavailable (WebGL: ${e.message}). The panels keep working.`,
      }));
      return;
    }
    this.ok = true;
    const r = this.renderer;
    r.setPixelRatio(this.software ? 1 : Math.min(window.devicePixelRatio || 1, 2));
    r.localClippingEnabled = true;
    r.setClearColor(0x0a0e13);
    r.domElement.dataset.testid = 'scene-canvas';
    container.append(r.domElement);

    this.labels = new CSS2DRenderer();
    this.labels.domElement.className = 'scene-labels';
    container.append(this.labels.domElement);

    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.05, 5000);
    this.camera.up.set(0, 0, 1);  // before the controls read it: the world is Z up
    this.controls = new OrbitControls(this.camera, r.domElement);
    this.controls.enableDamping = true;
    this.controls.dampingFactor = 0.12;
    this.controls.zoomToCursor = true;
    this.controls.addEventListener('start', () => { this.userMoved = true; });
    this.userMoved = false;  // until the operator moves the view, it follows the map

    this.scene.add(new THREE.HemisphereLight(0xdfe9f5, 0x1b2330, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(0.4, -0.6, 1);
    this.scene.add(sun);

    // The height band [zMin, zMax] that stays drawn (floors above are hidden).
    this.clipTop = new THREE.Plane(new THREE.Vector3(0, 0, -1), UNCLIPPED);
    this.clipBottom = new THREE.Plane(new THREE.Vector3(0, 0, 1), UNCLIPPED);
    const planes = [this.clipTop, this.clipBottom];
    this.zBand = [-UNCLIPPED, UNCLIPPED];

    this.grid = new THREE.Group();
    this.scene.add(this.grid);
    this.gridKey = '';
    this.graph = new GraphLayer(planes);
    this.trajectories = new TrajectoryLayer(planes);
    this.frontiers = new FrontierLayer();
    this.viewpoints = new ViewpointLayer(api, planes, () => { this.dataDirty = true; });
    this.areas = new MissionAreaLayer(planes);
    this.agents = new AgentLayer(planes);
    for (const layer of [this.viewpoints, this.areas, this.graph, this.trajectories, this.frontiers, this.agents]) {
      this.scene.add(layer.group);
    }

    this.route = makePathLine(0xff3b3b, 4, false);
    this.previewRoute = makePathLine(0xffb020, 3, true);
    this.previewMarker = makeMarker(0xffb020);
    this.frontierMarker = makeMarker(0xfff176);
    this.scene.add(this.route, this.previewRoute, this.previewMarker, this.frontierMarker);
    this.selectedFrontier = null;
    this.previewRoutePoints = 0;

    this.dataDirty = true;   // the mission changed: redraw when the budget allows
    this.viewDirty = true;   // the camera moved: redraw now
    this.lastRenderAt = -Infinity;
    this.frameCostMs = 0;    // the last frame's time, render to the next frame
    this.measuring = false;
    this.graphDirty = true;
    this.trajectoriesDirty = true;
    this.lastRebuild = 0;
    this.tween = null;
    this.box = new THREE.Box3();     // the map's extent
    this.fitBox = new THREE.Box3();  // the extent the view was last fitted to

    store.addEventListener('reset', () => this.onReset());
    store.addEventListener('change', (e) => this.onChange(e.detail));
    this.controls.addEventListener('change', () => { this.viewDirty = true; });
    new ResizeObserver(() => this.resize()).observe(container);
    this.listenForClicks(r.domElement);
    this.resize();
    this.fitView();
    r.setAnimationLoop(() => this.frame());
  }

  /** What the operator did (selection, clip, layers): drawn on the next frame. */
  requestRender() {
    this.viewDirty = true;
  }

  onReset() {
    this.frontiers.reset(this.store.frontiers.values());
    this.agents.update(this.store.agents);
    this.areas.update(this.store.agents);
    this.viewpoints.sync(this.store);
    this.graphDirty = true;
    this.trajectoriesDirty = true;
    this.refreshFrontierMarker();
    this.viewDirty = true;
  }

  onChange(ch) {
    if (ch.frontiersUpserted.length || ch.frontiersRemoved.length) {
      this.frontiers.update(ch.frontiersUpserted, ch.frontiersRemoved);
      this.refreshFrontierMarker();
      this.dataDirty = true;
    }
    if (ch.agents.size) {
      this.agents.update(this.store.agents);
      this.areas.update(this.store.agents);  // (rebuilt only when an area changed)
      this.trajectoriesDirty = true;  // their live ends moved
      this.dataDirty = true;
    }
    if (ch.graph) {
      this.graphDirty = true;
      this.trajectoriesDirty = true;
    }
    if (ch.viewpointsUpserted.length || ch.viewpointsRemoved.length) this.viewpoints.sync(this.store);
  }

  frame() {
    const now = performance.now();
    if (this.measuring) {
      this.frameCostMs = now - this.lastRenderAt;
      this.measuring = false;
    }
    if (this.tween) {
      const t = Math.min(1, (now - this.tween.start) / FLY_MS);
      const s = t * t * (3 - 2 * t);
      this.controls.target.lerpVectors(this.tween.fromTarget, this.tween.toTarget, s);
      this.camera.position.lerpVectors(this.tween.fromCamera, this.tween.toCamera, s);
      if (t >= 1) this.tween = null;
      this.viewDirty = true;
    }
    if (this.controls.update()) this.viewDirty = true;
    if ((this.graphDirty || this.trajectoriesDirty) && now - this.lastRebuild > REBUILD_INTERVAL_MS) {
      this.lastRebuild = now;
      if (this.graphDirty) this.graph.rebuild(this.store);
      if (this.trajectoriesDirty) this.trajectories.rebuild(this.store);
      this.graphDirty = false;
      this.trajectoriesDirty = false;
      this.updateBounds();
      this.dataDirty = true;
    }
    const budget = Math.min(DATA_REDRAW_MAX_MS, Math.max(DATA_REDRAW_MIN_MS, 2 * this.frameCostMs));
    if (!this.viewDirty && !(this.dataDirty && now - this.lastRenderAt >= budget)) return;
    this.dataDirty = false;
    this.viewDirty = false;
    const distance = this.camera.position.distanceTo(this.controls.target);
    this.camera.near = Math.max(0.02, distance / 500);
    this.camera.far = Math.max(1000, distance * 20);
    this.camera.updateProjectionMatrix();
    const height = this.renderer.domElement.clientHeight;
    this.agents.scaleToScreen(this.camera, height);
    for (const m of [this.previewMarker, this.frontierMarker]) {
      if (m.visible) m.scale.setScalar(this.metresPerPixel(m.position, height) * MARKER_PX);
    }
    this.renderer.render(this.scene, this.camera);
    this.labels.render(this.scene, this.camera);
    this.lastRenderAt = now;
    this.measuring = true;
  }

  metresPerPixel(at, height) {
    const d = this.camera.position.distanceTo(at);
    return (2 * d * Math.tan(THREE.MathUtils.degToRad(this.camera.fov) / 2)) / Math.max(1, height);
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h);
    this.labels.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.trajectories.setResolution(w, h);
    for (const line of [this.route, this.previewRoute]) line.material.resolution.set(w, h);
    this.viewDirty = true;
  }

  // The extent of everything known: topometric nodes, agents, frontiers.
  updateBounds() {
    const box = new THREE.Box3();
    const p = new THREE.Vector3();
    for (const n of this.store.nodes.values()) {
      const v = vec3(n.position);
      if (v) box.expandByPoint(p.set(...v));
    }
    for (const a of this.store.agents.values()) {
      const v = vec3(a.position);
      if (v) box.expandByPoint(p.set(...v));
    }
    this.frontiers.forEach((f) => box.expandByPoint(p.set(...f.mean)));
    if (box.isEmpty()) return;
    const moved = this.box.isEmpty()
      || box.min.distanceTo(this.box.min) > 0.5 || box.max.distanceTo(this.box.max) > 0.5;
    if (!moved) return;
    this.box.copy(box);
    this.updateGrid();
    this.dispatchEvent(new CustomEvent('bounds', { detail: box.clone() }));
    // Until the operator takes the view, it follows the map as it grows
    // (by more than a couple of metres: not on every step of an agent).
    if (!this.userMoved && !this.fitBox.clone().expandByScalar(2).containsBox(box)) this.fitView();
  }

  updateGrid() {
    const b = this.box;
    const size = b.getSize(new THREE.Vector3());
    const span = Math.ceil((Math.max(size.x, size.y) * 2 + 60) / 10) * 10;
    const centre = b.getCenter(new THREE.Vector3());
    const cx = Math.round(centre.x / 10) * 10;
    const cy = Math.round(centre.y / 10) * 10;
    const key = `${span}/${cx}/${cy}/${b.min.z.toFixed(1)}`;
    if (key === this.gridKey) return;
    this.gridKey = key;
    for (const g of this.grid.children) g.dispose();  // GridHelper: its geometry and material
    this.grid.clear();
    const minor = new THREE.GridHelper(span, span, 0x18212b, 0x18212b);
    const major = new THREE.GridHelper(span, span / 10, 0x2b3a4a, 0x2b3a4a);
    for (const g of [minor, major]) {
      g.rotation.x = Math.PI / 2;  // GridHelper lies in XZ; the floor is XY
      g.position.set(cx, cy, b.min.z - 0.05);
      g.material.depthWrite = false;
      this.grid.add(g);
    }
  }

  /** Top-down over the whole map; the view follows the map again. */
  fitView() {
    if (!this.ok) return;
    this.userMoved = false;
    this.tween = null;
    const box = this.box.isEmpty()
      ? new THREE.Box3(new THREE.Vector3(-10, -10, 0), new THREE.Vector3(10, 10, 2))
      : this.box;
    this.fitBox.copy(this.box);
    const centre = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3());
    const halfFov = THREE.MathUtils.degToRad(this.camera.fov) / 2;
    const halfHeight = Math.max(size.y / 2, size.x / 2 / this.camera.aspect) * 1.1 + 2;
    const distance = halfHeight / Math.tan(halfFov) + size.z / 2;
    this.controls.target.copy(centre);
    // A hair south of straight above: looking exactly along -Z leaves the
    // orbit's heading undefined; this keeps +Y up on screen.
    this.camera.position.set(centre.x, centre.y - distance * 0.002, centre.z + distance);
    this.controls.update();
    this.viewDirty = true;
  }

  /** Moves the view's centre to `point` (and closer, when far). */
  flyTo(point) {
    if (!this.ok) return;
    const to = new THREE.Vector3(...point);
    const offset = this.camera.position.clone().sub(this.controls.target);
    const len = offset.length();
    if (len > 30) offset.multiplyScalar(30 / len);
    this.userMoved = true;
    this.tween = {
      start: performance.now(),
      fromTarget: this.controls.target.clone(),
      toTarget: to,
      fromCamera: this.camera.position.clone(),
      toCamera: to.clone().add(offset),
    };
  }

  /** Hides what lies outside [zMin, zMax] (metres). */
  setClip(zMin, zMax) {
    if (!this.ok) return;
    this.clipTop.constant = zMax;
    this.clipBottom.constant = -zMin;
    this.zBand = [zMin, zMax];
    this.frontiers.setBand(zMin, zMax);
    this.agents.setZRange(zMin, zMax);
    this.requestRender();
  }

  setLayerVisible(name, on) {
    if (!this.ok) return;
    if (name === 'viewpoints') this.viewpoints.setEnabled(on, this.store);
    else {
      const layer = {
        graph: this.graph, trajectories: this.trajectories, frontiers: this.frontiers, areas: this.areas,
      }[name];
      if (layer) layer.group.visible = on;
    }
    this.requestRender();
  }

  setFrontierSizeMode(mode) {
    if (!this.ok) return;
    this.frontiers.setSizeMode(mode);
    this.requestRender();
  }

  setSelectedAgent(id) {
    if (!this.ok) return;
    this.agents.setSelected(id);
    this.requestRender();
  }

  setSelectedFrontier(key) {
    this.selectedFrontier = key;
    if (this.ok) this.refreshFrontierMarker();
    this.requestRender();
  }

  refreshFrontierMarker() {
    const f = this.selectedFrontier && this.frontiers.get(this.selectedFrontier);
    this.frontierMarker.visible = !!f;
    if (f) this.frontierMarker.position.set(...f.mean);
  }

  /** The selected agent's planned path, or null to hide it. */
  setRoute(waypoints) {
    if (this.ok) setPath(this.route, waypoints);
    this.requestRender();
  }

  /** The goto preview: a marker at `point` and the route to it (either may be null). */
  setPreview(point, waypoints) {
    if (!this.ok) return;
    this.previewMarker.visible = !!point;
    if (point) this.previewMarker.position.set(...point);
    this.previewRoutePoints = setPath(this.previewRoute, waypoints);
    this.requestRender();
  }

  /** The goto preview as drawn, for tests: {point: [x,y,z]|null, routePoints}. */
  previewInfo() {
    if (!this.ok) return { point: null, routePoints: 0 };
    return {
      point: this.previewMarker.visible ? this.previewMarker.position.toArray() : null,
      routePoints: this.previewRoute.visible ? this.previewRoutePoints : 0,
    };
  }

  listenForClicks(canvas) {
    let down = null;
    canvas.addEventListener('pointerdown', (e) => {
      down = e.button === 0 ? { x: e.clientX, y: e.clientY } : null;
    });
    canvas.addEventListener('pointerup', (e) => {
      if (!down || e.button !== 0) return;
      const moved = Math.hypot(e.clientX - down.x, e.clientY - down.y);
      down = null;
      if (moved <= CLICK_SLOP_PX) {
        this.dispatchEvent(new CustomEvent('click', { detail: { clientX: e.clientX, clientY: e.clientY } }));
      }
    });
  }

  /**
   * What lies under a client point, within the height band:
   * {agent: id|null, frontier: {key, frontier}|null,
   *  point: [x,y,z]|null, surface: 'viewpoint'|'node'|'plane'|null}.
   * The point is on a viewpoint mesh, else at a topometric node near the
   * cursor, else on the horizontal plane z = planeZ.
   */
  pickAt(clientX, clientY, planeZ = 0) {
    const none = { agent: null, frontier: null, point: null, surface: null };
    if (!this.ok) return none;
    const rect = this.renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(
      ((clientX - rect.left) / rect.width) * 2 - 1,
      -((clientY - rect.top) / rect.height) * 2 + 1,
    );
    const raycaster = new THREE.Raycaster();
    raycaster.setFromCamera(ndc, this.camera);
    const [zMin, zMax] = this.zBand;
    const inBand = (p) => p.z >= zMin && p.z <= zMax;
    const out = { ...none };

    const agentHit = raycaster.intersectObjects(this.agents.pickables(), false).find((h) => inBand(h.point));
    if (agentHit) out.agent = agentHit.object.userData.agent;

    let f = this.frontiers.pick(raycaster.ray, zMin, zMax);
    if (!f && this.frontiers.group.visible) {
      const near = this.nearestOnScreen(clientX, clientY, rect, (visit) => {
        this.frontiers.forEach((fr) => visit(fr.mean, fr));
      });
      if (near) f = { key: frontierKey(near.item.owner, near.item.uid), frontier: near.item };
    }
    if (f) out.frontier = { key: f.key, frontier: f.frontier };

    const meshHit = raycaster.intersectObjects(this.viewpoints.pickables(), false).find((h) => inBand(h.point));
    if (meshHit) {
      out.point = meshHit.point.toArray();
      out.surface = 'viewpoint';
      return out;
    }
    if (this.graph.group.visible) {
      const node = this.nearestOnScreen(clientX, clientY, rect, (visit) => {
        for (const n of this.store.nodes.values()) {
          const p = vec3(n.position);
          if (p) visit(p, n);
        }
      });
      if (node) {
        out.point = node.position;
        out.surface = 'node';
        return out;
      }
    }
    const plane = new THREE.Plane(new THREE.Vector3(0, 0, 1), -planeZ);
    const hit = raycaster.ray.intersectPlane(plane, new THREE.Vector3());
    if (hit) {
      out.point = hit.toArray();
      out.surface = 'plane';
    }
    return out;
  }

  // The item whose position projects nearest the cursor, within
  // PICK_RADIUS_PX and the height band; `each(visit)` calls visit(p, item).
  nearestOnScreen(clientX, clientY, rect, each) {
    const [zMin, zMax] = this.zBand;
    const v = new THREE.Vector3();
    let best = null;
    let bestD2 = PICK_RADIUS_PX * PICK_RADIUS_PX;
    each((p, item) => {
      if (p[2] < zMin || p[2] > zMax) return;
      v.set(p[0], p[1], p[2]).project(this.camera);
      if (v.z < -1 || v.z > 1) return;
      const x = rect.left + ((v.x + 1) / 2) * rect.width;
      const y = rect.top + ((1 - v.y) / 2) * rect.height;
      const d2 = (x - clientX) ** 2 + (y - clientY) ** 2;
      if (d2 < bestD2) {
        bestD2 = d2;
        best = { position: p.slice(), item };
      }
    });
    return best;
  }

  /** The client (CSS pixel) position of a world point, or null off screen. */
  worldToClient(p) {
    if (!this.ok || !vec3(p)) return null;
    const v = new THREE.Vector3(...p).project(this.camera);
    if (v.z < -1 || v.z > 1 || Math.abs(v.x) > 1 || Math.abs(v.y) > 1) return null;
    const rect = this.renderer.domElement.getBoundingClientRect();
    return { x: rect.left + ((v.x + 1) / 2) * rect.width, y: rect.top + ((1 - v.y) / 2) * rect.height };
  }

  setCursor(mode) {
    if (this.ok) this.renderer.domElement.style.cursor = mode;
  }
}

// Whether WebGL runs on a software rasteriser (as named by the driver).
function softwareRendering() {
  const gl = document.createElement('canvas').getContext('webgl2');
  if (!gl) return false;
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return /swiftshader|llvmpipe|softpipe|software/i.test(String(name));
}

function makePathLine(colour, widthPx, dashed) {
  const material = new LineMaterial({
    color: colour, linewidth: widthPx, transparent: true, depthTest: false, dashed,
    dashSize: 0.6, gapSize: 0.4,
  });
  const line = new Line2(new LineGeometry(), material);
  line.visible = false;
  line.renderOrder = 30;
  return line;
}

// Draws the path through `waypoints`; returns how many points it has.
function setPath(line, waypoints) {
  const points = (Array.isArray(waypoints) ? waypoints : []).map(vec3).filter(Boolean);
  line.visible = points.length >= 2;
  if (!line.visible) return points.length;
  const geometry = new LineGeometry();
  geometry.setPositions(points.flat());
  line.geometry.dispose();
  line.geometry = geometry;
  if (line.material.dashed) line.computeLineDistances();
  return points.length;
}

// A ring on the floor with a short pin: where a goto would go, or the
// selected frontier. Unit size; the scene scales it to MARKER_PX.
function makeMarker(colour) {
  const g = new THREE.Group();
  const material = new THREE.MeshBasicMaterial({
    color: colour, transparent: true, opacity: 0.95, depthTest: false, side: THREE.DoubleSide,
  });
  const ring = new THREE.Mesh(new THREE.RingGeometry(0.38, 0.5, 40), material);
  const pin = new THREE.Mesh(new THREE.CylinderGeometry(0.03, 0.03, 1.2, 8), material);
  pin.rotation.x = Math.PI / 2;  // the cylinder's axis is Y; stand it on Z
  pin.position.z = 0.6;
  const dot = new THREE.Mesh(new THREE.SphereGeometry(0.1, 12, 8), material);
  g.add(ring, pin, dot);
  for (const m of g.children) m.renderOrder = 31;
  g.visible = false;
  return g;
}
