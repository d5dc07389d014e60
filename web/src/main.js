// Sightline's operator dashboard: wires the token, the REST client, the
// stream, the mission store and the panels together, and exposes
// window.sightline for browser tests (no pixel reading needed).

import { AgentCards } from './agent_cards.js';
import { Api } from './api.js';
import { Auth } from './auth.js';
import { CommandCenter } from './commands.js';
import { CoveragePlot } from './coverage_plot.js';
import { EventTimeline } from './event_timeline.js';
import { FrontierInspector } from './inspector.js';
import { FrontierTable } from './frontier_table.js';
import { GotoFlow } from './goto.js';
import { RouteTracker } from './routes.js';
import { SceneView } from './scene.js';
import { Selection } from './selection.js';
import { MissionStore } from './store.js';
import { Stream } from './stream.js';
import { el, setText } from './util.js';
import { ViewToolbar } from './view_toolbar.js';

const $ = (id) => document.getElementById(id);

function toast(message, level = 'info') {
  const box = $('toasts');
  const t = el('div', { class: `toast toast-${level}`, role: 'status' }, message);
  box.append(t);
  while (box.children.length > 4) box.firstElementChild.remove();
  setTimeout(() => t.remove(), level === 'error' ? 8000 : 4000);
}

const auth = new Auth($('login'));
const api = new Api(auth);
const store = new MissionStore();
const stream = new Stream(auth, api);
const selection = new Selection();

const scene = new SceneView($('viewport'), store, api);
new ViewToolbar({ root: $('view-toolbar'), scene });
const routes = new RouteTracker(api, store, selection, scene);
const commands = new CommandCenter({ api, store, list: $('command-list'), toast });
const goto = new GotoFlow({
  store, selection, scene, routes, commands, banner: $('goto-banner'), dialog: $('confirm-dialog'), toast,
});
new AgentCards({
  root: $('agent-list'), count: $('agent-count'), store, selection, commands, goto, routes, scene,
});
const table = new FrontierTable({
  panel: $('frontier-panel'), api, store, selection, scene, goto,
  onRows: (shown, total) => { state.frontierRows = shown; state.frontierTotal = total; },
});
new FrontierInspector({ root: $('inspector'), store, selection, goto });
new EventTimeline({
  list: $('event-list'), more: $('event-more'), severity: $('event-severity'), api, store,
});
new CoveragePlot({
  panel: $('coverage-panel'), canvas: $('coverage-plot'), readout: $('coverage-readout'), store, api,
});

/**
 * What a test reads (window.sightline.state). Stream facts are kept here as
 * they happen; the rest are getters over the live objects.
 */
const state = {
  connected: false,
  streamState: 'connecting',  // connecting | connected | reconnecting | unauthorized
  reconnects: 0,              // connections opened after the first
  lastSnapshotAt: 0,          // Date.now() of the latest snapshot, 0 before any
  frontierRows: 0,            // rows on the frontier table's page
  frontierTotal: 0,           // frontiers matching the table's filters (REST total)
  webgl: scene.ok,
  softwareRendering: scene.software === true,  // no GPU: no antialiasing, pixel ratio 1
  get agents() { return store.agents.size; },
  get frontiers() { return store.frontiers.size; },
  get frontiersInScene() { return scene.ok ? scene.frontiers.count : 0; },  // instances drawn
  get revision() { return store.revision; },
  get commands() { return store.commands.size; },
  get events() { return store.events.size; },
  get coverageSamples() { return store.coverage.length; },
  get selectedAgent() { return selection.agent; },
  get selectedFrontier() { return selection.frontier; },
  get gotoArmed() { return goto.armed; },
  // The goto preview as drawn: {point: [x,y,z]|null, routePoints}.
  get gotoPreview() { return scene.ok ? scene.previewInfo() : { point: null, routePoints: 0 }; },
  // The mission areas drawn, one per distinct area: [{min, max, agents}];
  // missionAreasShown is their count while the layer is on.
  get missionAreas() { return scene.ok ? scene.areas.describe() : []; },
  get missionAreasShown() { return scene.ok && scene.areas.group.visible ? scene.areas.count : 0; },
};

// -- selection and clicks in the view ---------------------------------------

selection.addEventListener('change', (e) => {
  scene.setSelectedAgent(e.detail.agent);
  scene.setSelectedFrontier(e.detail.frontier);
});

scene.addEventListener('click', (e) => {
  const { clientX, clientY } = e.detail;
  if (goto.armed) {
    goto.pickAt(clientX, clientY);
    return;
  }
  const hit = scene.pickAt(clientX, clientY);
  if (hit.agent !== null) {
    selection.selectAgent(hit.agent);
  } else if (hit.frontier) {
    selection.selectFrontier(hit.frontier.key);
    table.reveal(hit.frontier.key);
  } else {
    selection.selectFrontier(null);
  }
});

$('stop-all').addEventListener('click', () => commands.stopAll());

// -- the stream -------------------------------------------------------------

const indicator = $('connection');
const LABELS = {
  connecting: 'Connecting…',
  connected: 'Live',
  reconnecting: 'Reconnecting',
  unauthorized: 'Token needed',
};

stream.addEventListener('state', (e) => {
  const { state: s, retryInMs, attempt } = e.detail;
  state.streamState = s;
  state.connected = s === 'connected';
  if (s === 'connected') state.reconnects = Math.max(0, stream.opens - 1);
  indicator.dataset.state = s;
  const retry = s === 'reconnecting' && retryInMs > 0
    ? ` in ${(retryInMs / 1000).toFixed(1)} s (attempt ${attempt})` : '';
  setText(indicator.querySelector('.label'), `${LABELS[s] || s}${retry}`);
  indicator.title = s === 'connected' ? 'Receiving the live stream' : 'Showing the last state received';
  document.body.classList.toggle('offline', s !== 'connected');
});

stream.addEventListener('message', (e) => {
  try {
    store.apply(e.detail);
  } catch (err) {
    // A message the store could not fold must not stop the feed.
    console.warn('stream: a message could not be applied:', err);
  }
  if (e.detail.type === 'snapshot') state.lastSnapshotAt = Date.now();
});

// -- header and window.sightline --------------------------------------------

let statsQueued = false;
function refreshStats() {
  if (statsQueued) return;
  statsQueued = true;
  requestAnimationFrame(() => {
    statsQueued = false;
    setText($('stat-agents'), store.agents.size);
    setText($('stat-frontiers'), store.frontiers.size);
    setText($('stat-nodes'), store.nodes.size);
    setText($('stat-revision'), store.revision);
  });
}
store.addEventListener('reset', refreshStats);
store.addEventListener('change', refreshStats);

window.sightline = {
  state,
  /** Closes the socket as if the network dropped; the page reconnects by itself. */
  dropStream: () => stream.drop(),
  selectAgent: (id) => selection.selectAgent(id),
  selectFrontier: (key) => selection.selectFrontier(key),
  /** Client (CSS px) coordinates of a world point [x, y, z], or null off screen. */
  worldToClient: (p) => scene.worldToClient(p),
  resetView: () => scene.fitView(),
  store,
};

// -- the token --------------------------------------------------------------

auth.addEventListener('unauthorized', () => {
  stream.stop();
  indicator.dataset.state = 'unauthorized';
  state.streamState = 'unauthorized';
  state.connected = false;
  setText(indicator.querySelector('.label'), LABELS.unauthorized);
  document.body.classList.add('offline');
});

// Without a token at start-up the login form is up (initial() asked).
if (auth.initial()) stream.start();

// A token from the form (initial() has run: this is a new one): start over.
auth.addEventListener('token', () => {
  stream.stop();
  stream.start();
});
