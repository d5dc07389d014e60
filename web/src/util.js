// Small helpers shared by the dashboard's modules: defensive readers for the
// server's JSON (a missing or malformed field becomes a default, never an
// exception), DOM construction, formatting and agent naming/colours.

/** A finite number, else `fallback`. */
export function num(v, fallback = null) {
  return typeof v === 'number' && Number.isFinite(v) ? v : fallback;
}

/** A non-negative integer (ids, uids), else `fallback`. */
export function uint(v, fallback = null) {
  return Number.isInteger(v) && v >= 0 ? v : fallback;
}

/** A string, else `fallback`. */
export function str(v, fallback = '') {
  return typeof v === 'string' ? v : fallback;
}

/** An [x, y, z] of finite numbers, else null. */
export function vec3(v) {
  if (!Array.isArray(v) || v.length !== 3) return null;
  const [x, y, z] = v;
  return num(x) !== null && num(y) !== null && num(z) !== null ? [x, y, z] : null;
}

/** An array, else an empty one. */
export function arr(v) {
  return Array.isArray(v) ? v : [];
}

/**
 * Creates an element: el('button', {class: 'btn', dataset: {testid: 'x'},
 * onclick: fn}, 'text', child). Children are text or nodes; text is never
 * parsed as HTML (server strings go in as they are).
 */
export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value === undefined || value === null || value === false) continue;
    if (key === 'class') node.className = value;
    else if (key === 'dataset') Object.assign(node.dataset, value);
    else if (key.startsWith('on') && typeof value === 'function') {
      node.addEventListener(key.slice(2), value);
    } else if (key in node && typeof value !== 'string') node[key] = value;
    else node.setAttribute(key, value === true ? '' : String(value));
  }
  for (const child of children.flat()) {
    if (child === null || child === undefined || child === false) continue;
    node.append(child instanceof Node ? child : String(child));
  }
  return node;
}

/** Sets textContent only when it changed (cards update ten times a second). */
export function setText(node, text) {
  const t = String(text);
  if (node.textContent !== t) node.textContent = t;
}

// x.toFixed(digits) without a minus on what rounds to zero ("-0.0").
function fixed(x, digits) {
  const s = x.toFixed(digits);
  return Number(s) === 0 && s.startsWith('-') ? s.slice(1) : s;
}

export function fmtNum(v, digits = 1) {
  const n = num(v);
  return n === null ? '–' : fixed(n, digits);
}

export function fmtPoint(p, digits = 1) {
  const v = vec3(p);
  return v ? `(${v.map((c) => fixed(c, digits)).join(', ')})` : '–';
}

/** "4 s", "3 min 20 s", "2 h 05 min". */
export function fmtAge(seconds) {
  const s = num(seconds);
  if (s === null) return '–';
  if (s < 1) return 'now';
  if (s < 60) return `${Math.floor(s)} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${String(Math.floor(s % 60)).padStart(2, '0')} s`;
  return `${Math.floor(s / 3600)} h ${String(Math.floor((s % 3600) / 60)).padStart(2, '0')} min`;
}

/** Local wall-clock time of a Unix time in seconds, "14:03:27". */
export function fmtClock(unixSeconds) {
  const s = num(unixSeconds);
  if (s === null) return '–';
  return new Date(s * 1000).toLocaleTimeString([], { hour12: false });
}

export function frontierKey(owner, uid) {
  return `${owner}/${uid}`;
}

/** "UGV 3", "UAV 1", "Agent 7" (kind unknown until its first status). */
export function agentName(agent) {
  const id = agent && agent.id !== undefined ? agent.id : '?';
  const kind = str(agent && agent.kind);
  return kind === 'ugv' || kind === 'uav' ? `${kind.toUpperCase()} ${id}` : `Agent ${id}`;
}

// Ten colours that stay apart on a dark background and from the scene's
// reserved ones (white graph, magenta frontiers, red path, amber preview).
const AGENT_COLOURS = [
  '#3fa7ff', '#37d67a', '#ffd23f', '#22d3ee', '#a78bfa',
  '#f97316', '#84cc16', '#14b8a6', '#f472b6', '#93c5fd',
];

export function agentColour(id) {
  const i = Number.isInteger(id) ? id : 0;
  return AGENT_COLOURS[((i % AGENT_COLOURS.length) + AGENT_COLOURS.length) % AGENT_COLOURS.length];
}

/** Seconds of the browser's clock (Unix), the clock of last_heard_s. */
export function nowSeconds() {
  return Date.now() / 1000;
}
