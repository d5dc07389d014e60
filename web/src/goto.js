// The goto flow: arm it for an agent, pick a target (a point in the 3D view
// or a frontier, there or in the table), see the preview (a marker and the
// route the merged map suggests), then confirm in a dialog that names the
// robot; only Confirm sends. Cancel or Escape clears everything.

import { agentName, fmtNum, fmtPoint, setText, vec3 } from './util.js';

export class GotoFlow {
  constructor({ store, selection, scene, routes, commands, banner, dialog, toast }) {
    this.store = store;
    this.selection = selection;
    this.scene = scene;
    this.routes = routes;
    this.commands = commands;
    this.banner = banner;  // the "click a target" hint over the view
    this.dialog = dialog;  // #confirm-dialog
    this.toast = toast;
    this.armedFor = null;  // agent id while picking
    this.pending = null;   // {agent, target} awaiting confirmation
    this.seq = 0;          // drops previews of an abandoned proposal
    dialog.querySelector('[data-testid=confirm-ok]').addEventListener('click', () => this.confirm());
    dialog.querySelector('[data-testid=confirm-cancel]').addEventListener('click', () => this.cancel());
    banner.querySelector('button').addEventListener('click', () => this.cancel());
    document.addEventListener('keydown', (e) => {
      if (e.key === 'Escape' && (this.armedFor !== null || this.pending)) this.cancel();
    });
  }

  get armed() {
    return this.armedFor !== null;
  }

  /** Picking mode: the next click in the view chooses agent `id`'s target. */
  arm(id) {
    const agent = this.store.agents.get(id);
    if (!agent) return;
    this.clearProposal();
    this.armedFor = id;
    this.selection.selectAgent(id);
    setText(this.banner.querySelector('.text'), `Goto for ${agentName(agent)}: click a point or a frontier in the view`);
    this.banner.hidden = false;
    this.scene.setCursor('crosshair');
  }

  /** A click in the view while armed. */
  pickAt(clientX, clientY) {
    const id = this.armedFor;
    const agent = this.store.agents.get(id);
    const z = vec3(agent && agent.position);
    const hit = this.scene.pickAt(clientX, clientY, z ? z[2] : 0);
    if (hit.frontier) {
      const f = hit.frontier.frontier;
      this.propose(id, { frontier: { owner: f.owner, uid: f.uid }, point: vec3(f.mean) });
    } else if (hit.point) {
      this.propose(id, { point: hit.point, surface: hit.surface });
    }
  }

  /**
   * Shows the preview and the confirm dialog for agent `id` going to
   * `target` ({frontier: {owner, uid}, point} or {point}).
   */
  async propose(id, target) {
    const agent = this.store.agents.get(id);
    if (!agent) {
      this.toast('Select an agent first (its card), then choose the goto target', 'warning');
      return;
    }
    this.armedFor = null;
    this.banner.hidden = true;
    this.scene.setCursor('');
    this.seq += 1;
    const seq = this.seq;
    this.pending = { agent: id, target };
    const where = target.frontier
      ? `frontier ${target.frontier.owner}/${target.frontier.uid}`
      : fmtPoint(target.point);
    setText(this.dialog.querySelector('.confirm-message'), `Send ${agentName(agent)} to ${where}?`);
    setText(this.dialog.querySelector('.confirm-detail'), 'Planning a route on the merged map…');
    this.dialog.dataset.agent = String(id);
    this.dialog.dataset.target = target.frontier ? `frontier:${target.frontier.owner}/${target.frontier.uid}`
      : `point:${target.point.map((c) => c.toFixed(2)).join(',')}`;
    this.dialog.hidden = false;
    this.dialog.querySelector('[data-testid=confirm-ok]').focus();
    this.scene.setPreview(target.point, null);

    const route = await this.routes.preview(id, target);
    if (seq !== this.seq) return;
    this.scene.setPreview(target.point, route ? route.waypoints : null);
    setText(this.dialog.querySelector('.confirm-detail'), route
      ? `Route on the merged map: ${fmtNum(route.length_m)} m (dashed amber)`
      : 'No route known on the merged map; the robot plans its own way.');
  }

  async confirm() {
    if (!this.pending) return;
    const { agent, target } = this.pending;
    const body = target.frontier
      ? { kind: 'goto', frontier: { owner: target.frontier.owner, uid: target.frontier.uid } }
      : { kind: 'goto', point: target.point.map((c) => Math.round(c * 1000) / 1000) };
    this.clearProposal();
    await this.commands.send(agent, body);
  }

  cancel() {
    this.armedFor = null;
    this.banner.hidden = true;
    this.scene.setCursor('');
    this.clearProposal();
  }

  clearProposal() {
    this.seq += 1;
    this.pending = null;
    this.dialog.hidden = true;
    this.scene.setPreview(null, null);
  }
}
