// The selected frontier's details over the 3D view, with goto for the
// selected agent (through the confirm step; disabled, the reason as its
// title, for a pair the server refuses) and a close button.

import { agentName, fmtNum, fmtPoint, setText, vec3 } from './util.js';

export class FrontierInspector {
  constructor({ root, store, selection, goto }) {
    this.root = root;
    this.store = store;
    this.selection = selection;
    this.goto = goto;
    this.fields = {
      title: root.querySelector('.title'),
      reward: root.querySelector('[data-field=reward]'),
      area: root.querySelector('[data-field=area]'),
      mean: root.querySelector('[data-field=mean]'),
      observer: root.querySelector('[data-field=observer]'),
      updated: root.querySelector('[data-field=updated]'),
    };
    this.gotoButton = root.querySelector('[data-testid=inspector-goto]');
    this.gotoButton.addEventListener('click', () => {
      const f = this.current();
      if (f) goto.propose(selection.agent, { frontier: { owner: f.owner, uid: f.uid }, point: vec3(f.mean) });
    });
    root.querySelector('[data-testid=inspector-close]').addEventListener('click', () => selection.selectFrontier(null));
    selection.addEventListener('change', () => this.render());
    store.addEventListener('reset', () => this.render());
    store.addEventListener('change', (e) => {
      if (e.detail.frontiersUpserted.length || e.detail.frontiersRemoved.length || e.detail.agents.size) this.render();
    });
  }

  current() {
    return this.selection.frontier ? this.store.frontiers.get(this.selection.frontier) : null;
  }

  render() {
    const f = this.current();
    this.root.hidden = !f;
    if (!f) return;
    setText(this.fields.title, `Frontier ${f.owner}/${f.uid}`);
    setText(this.fields.reward, fmtNum(f.reward, 2));
    setText(this.fields.area, `${fmtNum(f.area_m2, 2)} m²`);
    setText(this.fields.mean, fmtPoint(f.mean));
    setText(this.fields.observer, f.observer ? fmtPoint(f.observer) : 'none');
    setText(this.fields.updated, `${fmtNum(f.updated_s, 1)} s`);
    const agent = this.store.agents.get(this.selection.agent);
    const refusal = agent && this.goto.refusal(agent.id, { frontier: f });
    this.gotoButton.disabled = !agent || !!refusal;
    this.gotoButton.title = refusal || '';
    setText(this.gotoButton, agent ? `Send ${agentName(agent)} here…` : 'Select an agent to send');
  }
}
