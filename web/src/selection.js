// What the operator has selected: one agent (its card, its planned path,
// the target of goto buttons) and one frontier (highlighted in the view and
// the table). Event 'change' (detail: {agent, frontier}) on every change.

export class Selection extends EventTarget {
  constructor() {
    super();
    this.agent = null;     // agent id
    this.frontier = null;  // "owner/uid"
  }

  selectAgent(id) {
    if (id === this.agent) return;
    this.agent = id;
    this.changed();
  }

  selectFrontier(key) {
    if (key === this.frontier) return;
    this.frontier = key;
    this.changed();
  }

  changed() {
    this.dispatchEvent(new CustomEvent('change', { detail: { agent: this.agent, frontier: this.frontier } }));
  }
}
