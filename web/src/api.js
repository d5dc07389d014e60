// The REST client: JSON under /api/v1 with the bearer token. Every failure
// becomes an ApiError (status 0 for the network), so callers handle one
// kind of error; a 401 also asks the operator for the token again.

const TIMEOUT_MS = 15000;

export class ApiError extends Error {
  constructor(status, code, message) {
    super(message);
    this.status = status;
    this.code = code;
  }
}

export class Api {
  constructor(auth) {
    this.auth = auth;
  }

  /** GET `path` (under /api/v1) with `query` ({name: value}; null values left out). */
  get(path, query = {}) {
    const params = new URLSearchParams();
    for (const [k, v] of Object.entries(query)) {
      if (v !== null && v !== undefined && v !== '') params.set(k, String(v));
    }
    const qs = params.toString();
    return this.request('GET', `/api/v1${path}${qs ? `?${qs}` : ''}`);
  }

  post(path, body) {
    return this.request('POST', `/api/v1${path}`, body);
  }

  async request(method, url, body) {
    // Without a token (the login form is up) nothing is asked of the server.
    const token = this.auth.token;
    if (!token) throw new ApiError(401, 'unauthorized', 'no token yet');
    const headers = { Accept: 'application/json', Authorization: `Bearer ${token}` };
    if (body !== undefined) headers['Content-Type'] = 'application/json';
    // The timeout covers the body too: headers can arrive and the body stall.
    const abort = new AbortController();
    const timer = setTimeout(() => abort.abort(), TIMEOUT_MS);
    let response;
    let text;
    try {
      response = await fetch(url, {
        method,
        headers,
        body: body === undefined ? undefined : JSON.stringify(body),
        signal: abort.signal,
        cache: 'no-store',
      });
      text = await response.text();
    } catch {
      throw new ApiError(0, 'network', abort.signal.aborted ? 'the server did not answer in time'
        : 'the server is not reachable');
    } finally {
      clearTimeout(timer);
    }
    let json;
    try {
      json = JSON.parse(text);
    } catch {
      json = null;  // not JSON (a proxy's error page): reported by status below
    }
    if (response.ok) return json;
    const err = json && typeof json.error === 'object' && json.error ? json.error : {};
    const error = new ApiError(
      response.status,
      typeof err.code === 'string' ? err.code : 'http',
      typeof err.message === 'string' ? err.message : `HTTP ${response.status}`,
    );
    // (Unless the token was replaced while this request was out.)
    if (response.status === 401 && this.auth.token === token) {
      this.auth.ask('The server refused the token. Enter it again.');
    }
    throw error;
  }
}
