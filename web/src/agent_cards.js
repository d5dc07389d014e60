// One card per agent: kind and name, mode (and explore-sync phase), goal,
// link and time since last heard, distance travelled, its mission area
// (geofence; the 3D view draws it as a box), and its commands
// (stop, explore, explore-sync for a duration, return home, goto, the
// autonomy switch). Cards are built once and updated in place.

import { missionArea } from './mission_area_layer.js';
import { agentColour, agentName, el, fmtAge, fmtNum, fmtPoint, nowSeconds, num, setText, str, vec3 } from './util.js';

const HEARD_WARN_S = 5;    // the assignment cycle's contact timeout
const HEARD_LOST_S = 30;

export class AgentCards {
  constructor({ root, count, store, selection, commands, goto, routes, scene }) {
    this.root = root;
    this.count = count;
    this.store = store;
    this.selection = selection;
    this.commands = commands;
    this.goto = goto;
    this.scene = scene;
    this.cards = new Map();  // id -> {card, fields}
    this.routeInfo = routes.info;
    store.addEventListener('reset', () => this.renderAll());
    store.addEventListener('change', (e) => {
      for (const id of e.detail.agents) this.render(id);
    });
    selection.addEventListener('change', () => this.markSelected());
    routes.addEventListener('change', (e) => {
      this.routeInfo = e.detail;
      for (const id of this.cards.keys()) this.renderRoute(id);
    });
    setInterval(() => this.tick(), 1000);
  }

  renderAll() {
    for (const id of [...this.cards.keys()]) {
      if (!this.store.agents.has(id)) {
        this.cards.get(id).card.remove();
        this.cards.delete(id);
      }
    }
    for (const id of [...this.store.agents.keys()].sort((a, b) => a - b)) this.render(id);
    if (!this.store.agents.size) {
      this.root.replaceChildren(el('p', { class: 'empty' }, 'No agents yet. They appear when their first status arrives.'));
    } else {
      this.root.querySelector('.empty')?.remove();
    }
    setText(this.count, this.cards.size);
    this.markSelected();
  }

  build(id) {
    const f = {};
    const button = (name, label, title, onclick, extra = {}) => {
      f[name] = el('button', { class: `btn ${extra.class || ''}`, title, dataset: { testid: `agent-${name}-${id}` }, onclick });
      f[name].textContent = label;
      return f[name];
    };
    f.duration = el('input', {
      type: 'number', min: '1', max: '86400', step: '10', value: '600', class: 'duration',
      title: 'Explore-sync duration (s): explore this long, return to sync, resume',
      dataset: { testid: `agent-sync-duration-${id}` },
    });
    const card = el('article', { class: 'agent-card', dataset: { testid: `agent-card-${id}`, agent: String(id) } },
      el('header', {},
        el('span', { class: 'swatch', style: `background:${agentColour(id)}` }),
        (f.name = el('span', { class: 'agent-name' })),
        (f.kind = el('span', { class: 'agent-kind' })),
        (f.mode = el('span', { class: 'badge mode' }))),
      el('dl', {},
        el('dt', {}, 'Link'), (f.link = el('dd', { class: 'link' })),
        el('dt', {}, 'Heard'), (f.heard = el('dd', {})),
        el('dt', {}, 'Goal'), (f.goal = el('dd', { class: 'goal' })),
        el('dt', {}, 'Travelled'), (f.distance = el('dd', {})),
        el('dt', {}, 'Area'), (f.area = el('dd', { class: 'area', dataset: { testid: `agent-area-${id}` } })),
        (f.routeLabel = el('dt', { hidden: true }, 'Route')), (f.route = el('dd', { hidden: true }))),
      el('div', { class: 'actions' },
        button('stop', 'Stop', 'Stop this robot now', () => this.commands.stop(id), { class: 'danger' }),
        button('explore', 'Explore', 'Explore on its own', () => this.commands.send(id, { kind: 'explore' })),
        el('span', { class: 'sync-group' },
          button('sync', 'Sync', 'Explore-sync for the duration given', () => this.sendSync(id, f.duration)),
          f.duration,
          el('span', { class: 'unit' }, 's')),
        button('home', 'Home', 'Return home', () => this.commands.send(id, { kind: 'return_home' })),
        button('goto', 'Goto…', 'Pick a point or frontier in the 3D view', () => this.goto.arm(id)),
        button('autonomy', 'Auto', 'Autonomous mode: the base station assigns its frontiers',
          () => this.commands.setAutonomy(id, f.autonomy.dataset.on !== 'true'), { class: 'toggle' })));
    card.addEventListener('click', (e) => {
      if (e.target.closest('button, input')) return;
      this.selection.selectAgent(id);
    });
    card.addEventListener('dblclick', (e) => {
      if (e.target.closest('button, input')) return;
      const p = vec3(this.store.agents.get(id)?.position);
      if (p) this.scene.flyTo(p);
    });
    return { card, f };
  }

  sendSync(id, input) {
    const d = Number(input.value);
    if (!(d > 0 && d <= 86400)) {
      input.classList.add('invalid');
      input.focus();
      return;
    }
    input.classList.remove('invalid');
    this.commands.send(id, { kind: 'explore_sync', duration_s: d });
  }

  render(id) {
    const a = this.store.agents.get(id);
    if (!a) return;
    let entry = this.cards.get(id);
    if (!entry) {
      entry = this.build(id);
      this.cards.set(id, entry);
      this.root.querySelector('.empty')?.remove();
      // Cards in id order.
      const next = [...this.cards.keys()].filter((k) => k > id).sort((x, y) => x - y)[0];
      const before = next !== undefined ? this.cards.get(next).card : null;
      this.root.insertBefore(entry.card, before && before.parentNode === this.root ? before : null);
      setText(this.count, this.cards.size);
    }
    const { card, f } = entry;
    const mode = str(a.mode, 'unknown');
    const link = a.reachable !== true ? 'unreachable' : str(a.link, 'unknown');
    card.dataset.mode = mode;
    card.dataset.link = link;
    card.dataset.reachable = String(a.reachable === true);
    card.dataset.autonomous = String(a.autonomous === true);
    setText(f.name, agentName(a));
    setText(f.kind, str(a.kind, 'unknown').toUpperCase());
    const phase = mode === 'explore_sync' && str(a.sync_phase) ? ` · ${a.sync_phase}` : '';
    setText(f.mode, `${mode.replace('_', ' ')}${phase}`);
    f.mode.dataset.mode = mode;
    f.link.dataset.link = link;
    const goalFrontier = a.goal_frontier && typeof a.goal_frontier === 'object'
      ? `frontier ${a.goal_frontier.owner}/${a.goal_frontier.uid} ` : '';
    setText(f.goal, vec3(a.goal) ? `${goalFrontier}${fmtPoint(a.goal)}` : goalFrontier || 'none');
    setText(f.distance, num(a.distance_m) !== null ? `${fmtNum(a.distance_m)} m` : '–');
    this.renderArea(a, f);
    f.autonomy.dataset.on = String(a.autonomous === true);
    f.autonomy.setAttribute('aria-pressed', String(a.autonomous === true));
    setText(f.autonomy, a.autonomous === true ? 'Auto on' : 'Auto off');
    this.renderHeard(a, f);
    this.renderRoute(id);
  }

  // The mission area's corners, its size and who shares it (the title).
  renderArea(a, f) {
    const area = missionArea(a);
    f.area.dataset.set = String(!!area);
    let title;
    if (!area) {
      // (No status yet: nothing known about it.)
      setText(f.area, a.mission_area === undefined ? '–' : 'none');
      title = a.mission_area === undefined ? '' : 'No mission area: the agent may choose frontiers anywhere';
    } else {
      setText(f.area, `${fmtPoint(area.min)} – ${fmtPoint(area.max)}`);
      const same = (b) => b && b.min.every((v, i) => v === area.min[i]) && b.max.every((v, i) => v === area.max[i]);
      const sharers = [...this.store.agents.values()].filter((b) => b.id !== a.id && same(missionArea(b)));
      const size = area.max.map((v, i) => fmtNum(v - area.min[i])).join(' × ');
      title = `Mission area (geofence): ${size} m, the box drawn in the view`
        + (sharers.length ? `; shared with ${sharers.map(agentName).join(', ')}` : '');
    }
    if (f.area.title !== title) f.area.title = title;
  }

  // "Heard" and the link line, which both age without a delta.
  renderHeard(a, f) {
    const heard = num(a.last_heard_s);
    // The server's clock against the browser's: clamp a small skew at "now".
    const age = heard === null ? null : Math.max(0, nowSeconds() - heard);
    if (age === null) setText(f.heard, 'never');
    else setText(f.heard, age < 1 ? 'just now' : `${fmtAge(age)} ago`);
    f.heard.dataset.age = age === null || age > HEARD_LOST_S ? 'lost' : age > HEARD_WARN_S ? 'late' : 'ok';
    const link = f.link.dataset.link;
    let text = `link ${link}`;
    if (link === 'unreachable') text = 'unreachable (no DDS writer)';
    else if (age === null || age > HEARD_WARN_S) text += ' (last report)';  // the agent's own, not heard since
    setText(f.link, text);
  }

  renderRoute(id) {
    const entry = this.cards.get(id);
    if (!entry) return;
    const info = this.routeInfo;
    const mine = info && info.agent === id && id === this.selection.agent && (info.length_m !== null || info.error);
    entry.f.route.hidden = !mine;
    entry.f.routeLabel.hidden = !mine;
    if (mine) setText(entry.f.route, info.error ? info.error : `${fmtNum(info.length_m)} m planned (red)`);
  }

  markSelected() {
    for (const [id, { card }] of this.cards) {
      card.classList.toggle('selected', id === this.selection.agent);
      card.dataset.selected = String(id === this.selection.agent);
      this.renderRoute(id);
    }
  }

  // Once a second: "heard 4 s ago" moves on without a delta.
  tick() {
    for (const [id, { f }] of this.cards) {
      const a = this.store.agents.get(id);
      if (a) this.renderHeard(a, f);
    }
  }
}
