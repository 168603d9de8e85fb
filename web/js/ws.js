// The telemetry WebSocket (/ws): JSON messages with a "topic". Reconnects with back-off
// (0.5 s doubling to 5 s) whenever the connection drops, e.g. while the server restarts.

export class Live {
  // onMessage(msg) for every message; onState("connecting" | "open" | "closed").
  constructor({ onMessage, onState }) {
    this.onMessage = onMessage;
    this.onState = onState;
    this.retryMs = 500;
    this.ws = null;
    this.openedAt = 0;
    this.received = 0;
  }

  start() { this.connect(); }

  connect() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    this.onState("connecting");
    const ws = new WebSocket(`${proto}//${location.host}/ws`);
    this.ws = ws;
    ws.onopen = () => {
      this.retryMs = 500;
      this.openedAt = performance.now();
      this.onState("open");
    };
    ws.onmessage = (event) => {
      let msg;
      try { msg = JSON.parse(event.data); } catch { return; }
      this.received++;
      this.onMessage(msg);
    };
    ws.onclose = () => {
      if (this.ws !== ws) return;
      this.onState("closed");
      setTimeout(() => this.connect(), this.retryMs);
      this.retryMs = Math.min(this.retryMs * 2, 5000);
    };
    ws.onerror = () => ws.close();
  }
}
