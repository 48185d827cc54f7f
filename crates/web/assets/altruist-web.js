// altruist without a server, the page's side: AltruistWorkerSocket is a transport with the
// WebSocket's shape (readyState, send, close, onopen, onmessage, onclose, onerror) whose other
// end is a Web Worker running the simulator compiled to WebAssembly (altruist-worker.js), so the
// viewer's page works unchanged on any static file host.
//
// Until the page picks its transport itself, this script, loaded before viewer.js, stands in for
// `new WebSocket(…/ws)`: other URLs still get a real WebSocket.
// The page's own `scenario` URL parameter (index.html?scenario=corridor) picks the first scenario.
(function () {
  'use strict';
  const base = document.currentScript ? document.currentScript.src : location.href;
  const NativeWebSocket = window.WebSocket;

  class AltruistWorkerSocket {
    constructor() {
      this.readyState = AltruistWorkerSocket.CONNECTING;
      this.binaryType = 'arraybuffer';
      this.onopen = null;
      this.onmessage = null;
      this.onclose = null;
      this.onerror = null;
      // The latest frame and `state` message received, for tests and tools.
      this.lastFrame = null;
      this.lastState = null;
      const url = new URL('altruist-worker.js', base);
      const scenario = new URLSearchParams(location.search).get('scenario');
      if (scenario) url.searchParams.set('scenario', scenario);
      this.worker = new Worker(url);
      this.worker.onmessage = (ev) => this.receive(ev.data);
      this.worker.onerror = (ev) => {
        ev.preventDefault();
        this.finish(`the simulator stopped: ${ev.message || 'worker error'}`);
      };
      AltruistWorkerSocket.current = this;
    }

    receive(data) {
      if (this.readyState === AltruistWorkerSocket.CLOSED) return;
      if (data instanceof ArrayBuffer) {
        if (data.byteLength >= 4 && String.fromCharCode(...new Uint8Array(data, 0, 4)) === 'ALTF') this.lastFrame = data;
        if (this.onmessage) this.onmessage({ data });
      } else if (typeof data === 'string') {
        if (data.startsWith('{"type":"state"')) this.lastState = JSON.parse(data);
        if (this.onmessage) this.onmessage({ data });
      } else if (data && data.open) {
        this.readyState = AltruistWorkerSocket.OPEN;
        if (this.onopen) this.onopen({});
      } else if (data && data.close) {
        this.finish(data.close);
      }
    }

    send(text) {
      if (this.readyState !== AltruistWorkerSocket.OPEN) throw new Error('the simulator is not running');
      this.worker.postMessage(String(text));
    }

    close() {
      this.finish('closed by the page');
    }

    finish(reason) {
      if (this.readyState === AltruistWorkerSocket.CLOSED) return;
      this.readyState = AltruistWorkerSocket.CLOSED;
      this.worker.terminate();
      this.reason = reason;
      if (this.onerror) this.onerror({ message: reason });
      if (this.onclose) this.onclose({ code: 1011, reason });
    }
  }
  AltruistWorkerSocket.CONNECTING = 0;
  AltruistWorkerSocket.OPEN = 1;
  AltruistWorkerSocket.CLOSING = 2;
  AltruistWorkerSocket.CLOSED = 3;
  AltruistWorkerSocket.current = null;
  window.AltruistWorkerSocket = AltruistWorkerSocket;

  // The stand-in: `new WebSocket(url)` for the viewer's /ws endpoint opens the worker instead.
  function WebSocketOrWorker(url, protocols) {
    if (/\/ws$/.test(String(url))) return new AltruistWorkerSocket();
    return protocols === undefined ? new NativeWebSocket(url) : new NativeWebSocket(url, protocols);
  }
  for (const k of ['CONNECTING', 'OPEN', 'CLOSING', 'CLOSED']) WebSocketOrWorker[k] = NativeWebSocket[k];
  window.WebSocket = WebSocketOrWorker;
})();
