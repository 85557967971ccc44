// The panel's link to vagusd's HTTP side (docs/HTTP.md): one WebSocket on /ws carries
// everything the panel sends (one BML document or instruction per text message) and
// everything it hears (status JSON, `state` JSON at kStateRate, the feedback lines of what
// this socket sent). Without a WebSocket, documents go through POST /bml, whose answer holds
// the feedback lines once the block has ended.
//
// A daemon with a token (docs/HTTP.md, "Who may ask") is opened as /?token=TOKEN: the panel
// reads it from its own URL and passes it on everything it asks for (the WebSocket URL, the
// POST fallback, /status, the image and stream URLs through withToken).

export const kStateRate = 20;           // state messages per second asked of the daemon
export const kReconnectSeconds = 2;     // wait before reopening a closed WebSocket

// The token in the page's URL (?token=...), or '' without one.
export function pageToken() {
  if (typeof window === 'undefined' || !window.location) return '';
  return new URLSearchParams(window.location.search).get('token') || '';
}

// `url` with the page's token added to its query (unchanged without a token).
export function withToken(url, token = pageToken()) {
  if (!token) return url;
  return url + (url.includes('?') ? '&' : '?') + 'token=' + encodeURIComponent(token);
}

export class Connection {
  constructor(base = '', { onLine, onStatus, onState, onOpen, onClose, token = pageToken() } = {}) {
    this.base = base;  // '' = the page's own origin
    this.token = token;
    this.handlers = { onLine, onStatus, onState, onOpen, onClose };
    this.ws = null;
    this.open = false;
    this.closed = false;
    this.sent = 0;
  }

  wsUrl() {
    const origin = this.base || window.location.origin;
    return withToken(origin.replace(/^http/, 'ws') + `/ws?state=${kStateRate}`, this.token);
  }

  connect() {
    this.closed = false;
    const ws = new WebSocket(this.wsUrl());
    this.ws = ws;
    ws.onopen = () => { this.open = true; this.handlers.onOpen?.(); };
    ws.onclose = () => {
      const was = this.open;
      this.open = false;
      if (this.ws === ws) this.ws = null;
      this.handlers.onClose?.(was);
      if (!this.closed) setTimeout(() => { if (!this.closed && !this.ws) this.connect(); }, kReconnectSeconds * 1000);
    };
    ws.onmessage = (ev) => this.receive(String(ev.data));
  }

  close() {
    this.closed = true;
    this.ws?.close();
  }

  receive(text) {
    const t = text.trim();
    if (t.startsWith('{')) {
      let json;
      try { json = JSON.parse(t); } catch { this.handlers.onLine?.(t); return; }
      if (json.type === 'state') this.handlers.onState?.(json);
      else this.handlers.onStatus?.(json);
      return;
    }
    for (const line of t.split('\n')) if (line.trim()) this.handlers.onLine?.(line.trim());
  }

  // Sends one document or instruction. Returns true when it went out on the WebSocket; the
  // POST fallback resolves with the answer's lines (also handed to onLine).
  async send(text) {
    this.sent += 1;
    if (this.ws && this.open) {
      this.ws.send(text);
      return true;
    }
    // text/xml: the daemon refuses the types a foreign page could send without a preflight.
    const r = await fetch(`${this.base}/bml`, { method: 'POST', body: text, headers: this.headers({ 'Content-Type': 'text/xml' }) });
    const body = await r.text();
    for (const line of body.split('\n')) if (line.trim()) this.handlers.onLine?.(line.trim());
    if (!r.ok) throw new Error(`POST /bml: HTTP ${r.status}`);
    return false;
  }

  headers(extra = {}) {
    return this.token ? { ...extra, 'X-Vagus-Token': this.token } : extra;
  }

  async status() {
    const r = await fetch(`${this.base}/status`, { cache: 'no-store', headers: this.headers() });
    if (!r.ok) throw new Error(`GET /status: HTTP ${r.status}`);
    return r.json();
  }
}
