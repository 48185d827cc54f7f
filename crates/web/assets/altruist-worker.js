// altruist without a server, the worker's side: runs the simulator's WebAssembly module
// (altruist_web.wasm, beside this file) and speaks the viewer's protocol with the page over
// postMessage, exactly as `altruist serve` does over its WebSocket: the page posts JSON command
// strings; the worker posts JSON strings and binary frames (ArrayBuffers), plus two control
// objects of its own: {open: true} once the module runs, {close: reason} if it cannot.
// The scenario to start with is the `scenario` parameter of this script's URL (default: extractor).
'use strict';

const encoder = new TextEncoder();
const decoder = new TextDecoder();
let wasm = null;
let timer = null;
const early = []; // commands posted before the module was ready

function write(text) {
  const bytes = encoder.encode(text);
  const at = wasm.alt_input(bytes.length);
  new Uint8Array(wasm.memory.buffer, at, bytes.length).set(bytes);
}

// Posts every message the module has for the page, in order.
function drain() {
  for (;;) {
    const kind = wasm.alt_next();
    if (kind === 0) return;
    const bytes = new Uint8Array(wasm.memory.buffer, wasm.alt_output_ptr(), wasm.alt_output_len());
    if (kind === 1) {
      postMessage(decoder.decode(bytes));
    } else {
      const copy = bytes.slice().buffer;
      postMessage(copy, [copy]);
    }
  }
}

// Calls the module again when it says it has work.
function schedule() {
  clearTimeout(timer);
  timer = null;
  const wait = wasm.alt_wait_ms(performance.now());
  if (wait >= 0) timer = setTimeout(pump, wait);
}

function pump() {
  wasm.alt_tick(performance.now());
  drain();
  schedule();
}

function command(text) {
  if (typeof text !== 'string') return; // the page sends text only, as over the WebSocket
  write(text);
  wasm.alt_command(performance.now());
  drain();
  schedule();
}

onmessage = (ev) => {
  if (wasm) command(ev.data);
  else early.push(ev.data);
};

async function start() {
  const scenario = new URL(self.location.href).searchParams.get('scenario') || 'extractor';
  try {
    const response = await fetch(new URL('altruist_web.wasm', self.location.href));
    if (!response.ok) throw new Error(`altruist_web.wasm: HTTP ${response.status}`);
    const bytes = await response.arrayBuffer();
    const { instance } = await WebAssembly.instantiate(bytes, { env: { now_ms: () => performance.now() } });
    wasm = instance.exports;
  } catch (e) {
    postMessage({ close: `cannot load the simulator: ${e.message || e}` });
    return;
  }
  write(scenario);
  const started = wasm.alt_start(performance.now());
  postMessage({ open: true });
  drain();
  if (!started) {
    postMessage({ close: `cannot start scenario ${scenario}` });
    return;
  }
  while (early.length) command(early.shift());
  schedule();
}

start();
