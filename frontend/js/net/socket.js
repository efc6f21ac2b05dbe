// A websocket that reconnects by itself, with exponential backoff and jitter.
//
// Messages are JSON with a "type". Sends while the socket is down are dropped, never queued:
// an input typed during an outage must not fire seconds later, and a reconnect must not replay
// old inputs (the server resumes the trial from its own state and sends a fresh frame).

export const SocketState = Object.freeze({
  CONNECTING: "connecting",
  OPEN: "open",
  RECONNECTING: "reconnecting",
  CLOSED: "closed",
});

/** The server's "try again shortly" close code (docs/websocket.md). */
export const RETRY_CODE = 4503;

/** ws(s)://host/path for a path on this page's origin. */
export function wsUrl(path) {
  const scheme = location.protocol === "https:" ? "wss:" : "ws:";
  return `${scheme}//${location.host}${path}`;
}

export class ReconnectingSocket {
  /**
   * @param {string} url
   * @param {object} handlers onMessage(msg), onState(state, info), onGiveUp(reason)
   * @param {object} options baseMs, maxMs, maxAttempts (consecutive failures before giving up),
   *   pingMs (keep-alive, also detects half-open connections), staleMs (no message for this
   *   long while open = treat as dead and reconnect)
   */
  constructor(url, handlers = {}, options = {}) {
    this.url = url;
    this.handlers = handlers;
    this.baseMs = options.baseMs ?? 300;
    this.maxMs = options.maxMs ?? 5000;
    this.maxAttempts = options.maxAttempts ?? 40;
    this.pingMs = options.pingMs ?? 5000;
    this.staleMs = options.staleMs ?? 0;
    this.state = SocketState.CLOSED;
    this.failures = 0;
    this.ws = null;
    this.timer = 0;
    this.pinger = 0;
    this.lastMessageAt = 0;
    this.closedByUs = false;
  }

  connect() {
    this.closedByUs = false;
    this.open(this.failures > 0 ? SocketState.RECONNECTING : SocketState.CONNECTING);
  }

  open(state) {
    this.setState(state);
    let ws;
    try {
      ws = new WebSocket(this.url);
    } catch (err) {
      this.scheduleReconnect(String(err));
      return;
    }
    this.ws = ws;
    ws.onopen = () => {
      if (ws !== this.ws) return;
      this.failures = 0;
      this.lastMessageAt = performance.now();
      this.setState(SocketState.OPEN);
      this.startPing();
    };
    ws.onmessage = (event) => {
      if (ws !== this.ws) return;
      this.lastMessageAt = performance.now();
      let msg;
      try {
        msg = JSON.parse(event.data);
      } catch {
        return; // not ours to act on; the server only sends JSON
      }
      this.handlers.onMessage?.(msg);
    };
    ws.onclose = (event) => {
      if (ws !== this.ws) return;
      this.stopPing();
      this.ws = null;
      if (this.closedByUs) {
        this.setState(SocketState.CLOSED);
        return;
      }
      // 4503 says "try again shortly" (another server instance owns the trial for now, or the
      // database is briefly unreachable): back off and retry the same URL.
      if (event.code === RETRY_CODE) {
        this.scheduleReconnect(event.reason || "the server asked to retry");
        return;
      }
      // 1008 (policy) and the other 4xxx application codes say "this will not work": do not hammer.
      if (event.code === 1008 || (event.code >= 4000 && event.code < 5000)) {
        this.setState(SocketState.CLOSED, { code: event.code, reason: event.reason });
        this.handlers.onGiveUp?.(event.reason || `closed by the server (code ${event.code})`, event.code);
        return;
      }
      this.scheduleReconnect(event.reason || `connection lost (code ${event.code})`);
    };
    ws.onerror = () => {
      // onclose follows; the reconnect is scheduled there.
    };
  }

  scheduleReconnect(reason) {
    this.failures += 1;
    if (this.failures > this.maxAttempts) {
      this.setState(SocketState.CLOSED, { reason });
      this.handlers.onGiveUp?.(reason);
      return;
    }
    const delay = Math.min(this.maxMs, this.baseMs * 2 ** (this.failures - 1));
    const jittered = delay / 2 + Math.random() * (delay / 2);
    this.setState(SocketState.RECONNECTING, { reason, attempt: this.failures, delayMs: Math.round(jittered) });
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.open(SocketState.RECONNECTING), jittered);
  }

  startPing() {
    this.stopPing();
    this.pinger = setInterval(() => {
      if (this.staleMs && performance.now() - this.lastMessageAt > this.staleMs) {
        // A half-open connection: the browser still thinks it is open but nothing arrives.
        this.dropAndReconnect("no data from the server");
        return;
      }
      this.send({ type: "ping" });
    }, this.pingMs);
  }

  stopPing() {
    clearInterval(this.pinger);
    this.pinger = 0;
  }

  dropAndReconnect(reason) {
    const ws = this.ws;
    this.ws = null;
    this.stopPing();
    if (ws) {
      ws.onclose = null;
      try {
        ws.close();
      } catch {
        // already closing
      }
    }
    this.scheduleReconnect(reason);
  }

  /** Send now if open; returns false (and drops the message) otherwise. */
  send(msg) {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return false;
    this.ws.send(JSON.stringify(msg));
    return true;
  }

  /** Close for good (browsers may only send 1000 or 3000-4999). */
  close(code = 1000, reason = "done") {
    this.closedByUs = true;
    clearTimeout(this.timer);
    this.stopPing();
    if (this.ws) this.ws.close(code, reason);
    else this.setState(SocketState.CLOSED);
  }

  setState(state, info = {}) {
    this.state = state;
    this.handlers.onState?.(state, info);
  }
}
