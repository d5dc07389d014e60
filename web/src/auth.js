// The operator's bearer token: from the URL fragment (#token=<hex>, removed
// from the address bar at once so it does not stay in history or get
// copied with the URL), else this tab's sessionStorage, else the login form.
// Events: 'token' (a new token to use), 'unauthorized' (the form is up).

const STORAGE_KEY = 'sightline.token';

export class Auth extends EventTarget {
  constructor(form) {
    super();
    this.form = form;  // the #login overlay (index.html)
    this.token = null;
    this.form.addEventListener('submit', (e) => {
      e.preventDefault();
      const input = this.form.querySelector('input[name=token]');
      const token = input.value.trim();
      if (!token) return;
      input.value = '';
      this.form.hidden = true;
      this.set(token);
    });
  }

  /**
   * The token at start-up, or null when there is none: the login form then
   * asks for it.
   */
  initial() {
    // A link with a token opened in this tab later replaces the token.
    window.addEventListener('hashchange', () => {
      if (this.fromFragment() === 'set') this.form.hidden = true;
    });
    const fragment = this.fromFragment();
    if (fragment === 'set') return this.token;
    if (fragment === 'unusable') return null;  // the form is up, saying why
    try {
      this.token = sessionStorage.getItem(STORAGE_KEY);
    } catch {
      this.token = null;  // storage disabled: the form asks every load
    }
    if (!this.token) {
      this.ask('Enter the operator token (printed by sightline-server at the mission\'s first start).');
    }
    return this.token;
  }

  /**
   * Takes #token=... from the address (and removes it): 'none' when there
   * was none, 'set' when its token is now the one in use, 'unusable' when
   * it could not be decoded (a malformed %-escape such as "%zz"; the login
   * form then asks for the token).
   */
  fromFragment() {
    const match = /(?:^|[#&])token=([^&]+)/.exec(location.hash);
    if (!match) return 'none';
    history.replaceState(null, '', location.pathname + location.search);
    let token;
    try {
      token = decodeURIComponent(match[1]);
    } catch {
      this.ask('That token cannot be used: the link\'s #token= is not a valid URL escape. Enter the token.');
      return 'unusable';
    }
    this.set(token);
    return 'set';
  }

  set(token) {
    this.token = token;
    try {
      sessionStorage.setItem(STORAGE_KEY, token);
    } catch {
      // Storage disabled: the token lives in memory only.
    }
    this.dispatchEvent(new CustomEvent('token', { detail: token }));
  }

  /**
   * Forgets the token and shows the form (with `message`); a token entered
   * there comes as the 'token' event. Several callers at once (a 401 from
   * REST and from the stream) share the one form.
   */
  ask(message) {
    this.token = null;
    try {
      sessionStorage.removeItem(STORAGE_KEY);
    } catch {
      // Nothing stored.
    }
    this.form.querySelector('.login-message').textContent = message || '';
    this.form.hidden = false;
    this.form.querySelector('input[name=token]').focus();
    this.dispatchEvent(new Event('unauthorized'));
  }
}
