// The live feed: /api/v1/stream as a WebSocket, the token as the
// subprotocol "bearer.<token>" (a browser's WebSocket cannot set headers).
// Reconnects by itself with backoff (0.5 s doubling to 5 s); every
// connection starts with a snapshot that replaces the state.
//
// Events: 'state' (detail: {state: 'connecting'|'connected'|'reconnecting'|
// 'unauthorized', retryInMs, attempt}), 'message' (detail: the parsed JSON).

const BACKOFF_FIRST_MS = 500;
const BACKOFF_MAX_MS = 5000;

export class Stream extends EventTarget {
  constructor(auth, api) {
    super();
    this.auth = auth;
    this.api = api;
    this.socket = null;
    this.timer = null;
    this.backoffMs = BACKOFF_FIRST_MS;
    this.attempt = 0;        // failed attempts since the last good connection
    this.opens = 0;          // connections opened, the first included
    this.state = 'connecting';
    this.stopped = true;
  }

  start() {
    this.stopped = false;
    this.connect();
  }

  /** Closes for good (until start()), e.g. while the login form is up. */
  stop() {
    this.stopped = true;
    clearTimeout(this.timer);
    this.timer = null;
    if (this.socket) {
      const s = this.socket;
      this.socket = null;
      s.close();
    }
  }

  /** Closes the socket as if the network had dropped (for tests). */
  drop() {
    if (this.socket) this.socket.close(4000, 'dropped by the operator page');
  }

  url() {
    const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
    return `${scheme}//${location.host}/api/v1/stream`;
  }

  setState(state, extra = {}) {
    this.state = state;
    this.dispatchEvent(new CustomEvent('state', { detail: { state, attempt: this.attempt, ...extra } }));
  }

  connect() {
    clearTimeout(this.timer);
    this.timer = null;
    if (this.stopped || !this.auth.token) return;
    this.setState(this.opens === 0 ? 'connecting' : 'reconnecting', { retryInMs: 0 });
    let socket;
    try {
      socket = new WebSocket(this.url(), [`bearer.${this.auth.token}`]);
    } catch {
      // A token that is not a valid subprotocol token (e.g. a space in it).
      this.auth.ask('That token cannot be used. Enter it again.');
      return;
    }
    this.socket = socket;
    let opened = false;
    socket.onopen = () => {
      opened = true;
      this.opens += 1;
      this.setState('connected');
    };
    socket.onmessage = (e) => {
      let msg;
      try {
        msg = JSON.parse(e.data);
      } catch {
        console.warn('stream: a message that is not JSON was ignored');
        return;
      }
      if (msg && typeof msg === 'object') {
        if (msg.type === 'snapshot') {
          // A good connection: the next outage starts from the first delay.
          this.attempt = 0;
          this.backoffMs = BACKOFF_FIRST_MS;
        }
        this.dispatchEvent(new CustomEvent('message', { detail: msg }));
      }
    };
    // onerror is always followed by onclose, which does the work.
    socket.onclose = () => {
      if (this.socket !== socket) return;  // stop() or a newer socket
      this.socket = null;
      if (this.stopped) return;
      if (!opened) this.checkToken();
      this.scheduleRetry();
    };
  }

  scheduleRetry() {
    const delay = this.backoffMs;
    this.backoffMs = Math.min(this.backoffMs * 2, BACKOFF_MAX_MS);
    this.attempt += 1;
    this.setState('reconnecting', { retryInMs: delay });
    this.timer = setTimeout(() => this.connect(), delay);
  }

  // A refused handshake looks like any network failure from a browser; one
  // plain GET of the stream tells a wrong token apart: 401 (which asks for
  // it) without it, 426 (ignored) with it, also on a server with open reads.
  checkToken() {
    this.api.get('/stream').catch(() => {});
  }
}
