// The goto flow: arm it for an agent, pick a target (a point in the 3D view
// or a frontier, there or in the table), see the preview (a marker and the
// route the merged map suggests), then confirm in a dialog that names the
// robot; only Confirm sends (the dialog opens with Cancel focused, so a
// stray Enter or Space does not send a robot). Cancel or Escape clears
// everything. A pair the server would refuse is shown as such, Confirm
// disabled (refusal()).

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
    this.okButton = dialog.querySelector('[data-testid=confirm-ok]');
    this.cancelButton = dialog.querySelector('[data-testid=confirm-cancel]');
    this.warning = dialog.querySelector('[data-testid=confirm-warning]');
    this.okButton.addEventListener('click', () => this.confirm());
    this.cancelButton.addEventListener('click', () => this.cancel());
    banner.querySelector('button').addEventListener('click', () => this.cancel());
    document.addEventListener('keydown', (e) => {
      if (e.key === 'Escape' && (this.armedFor !== null || this.pending)) this.cancel();
    });
    // An agent's kind arrives with its first status: the refusal may change.
    store.addEventListener('change', (e) => { if (this.pending && e.detail.agents.size) this.showRefusal(); });
  }

  /**
   * Why the server would refuse agent `id` a goto to `target`, or null. It
   * refuses (409) a UGV a UAV's frontier: a goto to a frontier leads to its
   * observer, which for a UAV's frontier is in the air (can_reach_observer
   * in server/src/team_planner.cpp). An agent of unknown kind is not refused.
   */
  refusal(id, target) {
    const frontier = target && target.frontier;
    if (!frontier) return null;
    const agent = this.store.agents.get(id);
    const owner = this.store.agents.get(frontier.owner);
    if (!agent || !owner || agent.kind !== 'ugv' || owner.kind !== 'uav') return null;
    return `${agentName(agent)} cannot go to frontier ${frontier.owner}/${frontier.uid}: `
      + `it is ${agentName(owner)}'s, and its observer is airborne.`;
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
    this.cancelButton.focus();
    this.scene.setPreview(target.point, null);
    if (this.showRefusal()) {
      setText(this.dialog.querySelector('.confirm-detail'), 'Choose another target, or send an agent that can reach it.');
      return;
    }

    const route = await this.routes.preview(id, target);
    if (seq !== this.seq) return;
    this.scene.setPreview(target.point, route ? route.waypoints : null);
    setText(this.dialog.querySelector('.confirm-detail'), route
      ? `Route on the merged map: ${fmtNum(route.length_m)} m (dashed amber)`
      : 'No route known on the merged map; the robot plans its own way.');
  }

  // Shows (and returns) why the pending goto would be refused, Confirm
  // disabled; clears both when it would not.
  showRefusal() {
    const why = this.refusal(this.pending.agent, this.pending.target);
    this.warning.hidden = !why;
    setText(this.warning, why || '');
    this.okButton.disabled = !!why;
    this.okButton.title = why || '';
    return why;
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
