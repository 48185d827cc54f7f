// altruist live viewer: draws the frames a simulation streams and sends the page's controls back
// as JSON commands. No framework, no build step, nothing fetched from the network. The protocol is
// documented in crates/protocol/src/messages.rs and docs/VIEWER.md.
'use strict';

(() => {
  const $ = (id) => document.getElementById(id);

  // ---------- transport ----------
  // The one place that reaches the simulation. `open(handlers)` starts one simulation and returns
  // `{ send(cmd), close() }`; `handlers.onmessage(data)` gets each message (a JSON string or an
  // ArrayBuffer), `onopen()` and `onclose()` the connection's life. To drive the page from
  // elsewhere (a Web Worker), assign another object with the same `open` to `Transport`.
  const WebSocketTransport = {
    open(handlers) {
      const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
      const token = new URLSearchParams(location.search).get('token');
      const path = location.pathname.replace(/[^/]*$/, '');
      const query = token ? `?token=${encodeURIComponent(token)}` : '';
      const ws = new WebSocket(`${proto}//${location.host}${path}ws${query}`);
      ws.binaryType = 'arraybuffer';
      ws.onopen = () => handlers.onopen();
      ws.onclose = () => handlers.onclose();
      ws.onerror = () => {};
      ws.onmessage = (ev) => handlers.onmessage(ev.data);
      return {
        send(cmd) {
          if (ws.readyState !== WebSocket.OPEN) return false;
          ws.send(typeof cmd === 'string' ? cmd : JSON.stringify(cmd));
          return true;
        },
        close() { ws.close(); },
      };
    },
  };
  const Transport = window.altruistTransport || WebSocketTransport;

  const FRAME_HEADER = 152;
  const MAGIC = { frame: 'ALTF', raster: 'ALTR', z: 'ALTZ' };
  // Map colours: replaced by the server's palette (the pictures' one) from its `hello` message.
  const COLOURS = {
    background: '#e4e1d9',
    free: '#f4f3ee',
    obstacle: '#3a3a42',
    border: '#9c978c',
    base: '#c4d6f0',
    baseOutline: '#28468c',
    mine: '#965f28',
    mineEmpty: '#ecdec8',
    attract: '#0072b2',
    repel: '#d55e00',
    select: '#111111',
    neighbour: '#111111',
    vector: 'rgba(20, 20, 20, 0.6)',
  };
  let SURFACE = [[-1, '#2166ac'], [0, '#f7f7f7'], [1, '#b2182b']];
  const VECTOR_SCALE = 4; // velocity = displacement per step; drawn ×4
  const LIVE_PARAMS = ['alpha', 'k_altruism', 'gamma_goal', 'gamma_obstacle', 'gamma_altruism'];
  const SYMBOLS = { alpha: 'α', k_altruism: 'k', gamma_goal: 'γ1', gamma_obstacle: 'γ2', gamma_altruism: 'γ3' };
  const MAX_WHOLE = 4000; // samples of the whole run (halved when full)
  const MAX_RECENT = 8000; // samples of the recent steps (oldest dropped)

  // One simulation shown in one canvas.
  function makePane(name, canvas) {
    return {
      name,
      canvas,
      ctx: canvas.getContext('2d'),
      conn: null,
      open: false,
      closeReason: null,
      server: null, // last `state` message
      raster: null, // { epoch, w, h, cell, canvas }
      frame: null,
      z: null, // { epoch, step, cols, rows, canvas, maxAbs }
      robot: null, // last `robot` message
      selected: null,
      view: { cx: 0, cy: 0, zoom: 1 },
      whole: [],
      recent: [],
      unacked: 0,
      dirty: true,
      rateSamples: [],
      framesReceived: 0,
    };
  }

  const A = makePane('A', $('world'));
  const B = makePane('B', $('world-b'));
  const S = {
    hello: null,
    names: [],
    colours: [],
    show: { z: false, rings: false, vectors: true },
    chartsDirty: true,
    edits: {}, // slider values sent and not yet confirmed
    dpr: window.devicePixelRatio || 1,
    compare: false,
    lastToml: null, // the last scenario file loaded, for the second pane
    lastExport: null,
    inspected: A, // the pane whose robot the inspector shows
  };

  // ---------- small helpers ----------
  const fmt = (v, digits = 3) => {
    if (v === null || v === undefined || Number.isNaN(v)) return '–';
    const s = Number(v).toFixed(digits);
    const t = s.includes('.') ? s.replace(/0+$/, '').replace(/\.$/, '') : s;
    return t === '-0' ? '0' : t;
  };
  const fmtFixed = (v, d) => {
    if (v === null || v === undefined || Number.isNaN(v)) return '–';
    const x = Math.abs(v) < 0.5 * 10 ** -d ? 0 : Number(v); // no "-0.000"
    if (Math.abs(x) >= 1e6) return x.toExponential(2).replace('e+', 'e'); // 1.00e9, not 1000000000.0
    return x.toFixed(d);
  };
  // A short axis label: 1200 → "1.2k", 650000 → "650k".
  const fmtStep = (v) => {
    if (v >= 1e6) return `${fmt(v / 1e6, 2)}M`;
    if (v >= 1e3) return `${fmt(v / 1e3, 1)}k`;
    return String(Math.round(v));
  };
  const rgb = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
  const rgba = (hex, a) => `rgba(${rgb(hex).join(', ')}, ${a})`;
  const magic = (buf) => String.fromCharCode(...new Uint8Array(buf, 0, 4));

  function sendTo(pane, cmd) { return pane.conn ? pane.conn.send(cmd) : false; }
  // A command for the run: to both panes when comparing.
  function sendRun(cmd) {
    const ok = sendTo(A, cmd);
    if (S.compare) sendTo(B, cmd);
    return ok;
  }
  // A parameter change: to both panes, except what the second run varies.
  function sendSet(change) {
    const ok = sendTo(A, { cmd: 'set', ...change });
    if (S.compare) {
      const rest = { ...change };
      delete rest[varied()];
      if (Object.keys(rest).length > 0) sendTo(B, { cmd: 'set', ...rest });
    }
    return ok;
  }
  const varied = () => $('compare-vary').value;

  let errorTimer = null;
  function showError(message) {
    $('error-text').textContent = message;
    $('error').hidden = false;
    clearTimeout(errorTimer);
    errorTimer = setTimeout(() => { $('error').hidden = true; }, 15000);
  }
  $('error-close').addEventListener('click', () => { $('error').hidden = true; });

  // ---------- connection ----------
  function connect(pane) {
    pane.closeReason = null;
    pane.server = null;
    pane.frame = null;
    pane.raster = null;
    pane.whole = [];
    pane.recent = [];
    pane.unacked = 0;
    const handlers = {
      onopen: () => { pane.open = true; if (pane === A) setConn('open', 'connected'); },
      onclose: () => {
        if (pane.conn !== conn) return;
        pane.open = false;
        if (pane === A) setConn('closed', 'disconnected · click to reconnect');
        const why = pane.closeReason
          ? `${pane === B ? 'Second run: ' : ''}${pane.closeReason}`
          : `The connection to the server closed${pane === B ? ' (second run)' : ''}. Click “disconnected” (top right) to start a new simulation.`;
        if (pane === A || S.compare) showError(why);
      },
      onmessage: (data) => {
        if (pane.conn !== conn) return;
        if (typeof data === 'string') onText(pane, data);
        else onBinary(pane, data);
      },
    };
    if (pane === A) setConn('connecting', 'connecting…');
    const conn = Transport.open(handlers);
    pane.conn = conn;
  }
  function setConn(cls, text) {
    const el = $('conn');
    el.className = `conn ${cls}`;
    el.textContent = text;
  }
  $('conn').addEventListener('click', () => {
    if (!A.open) {
      $('error').hidden = true;
      connect(A);
    }
  });

  function onText(pane, text) {
    let m;
    try { m = JSON.parse(text); } catch (e) { return; }
    switch (m.type) {
      case 'hello': if (pane === A) onHello(m); break;
      case 'state': onState(pane, m); break;
      case 'robot': pane.robot = m; if (S.inspected === pane) renderInspector(); pane.dirty = true; break;
      case 'export': onExport(m); break;
      case 'error':
        // `busy` and `internal` come just before the server closes: they are the reason.
        if (m.code === 'busy' || m.code === 'internal') pane.closeReason = m.message;
        showError(pane === B ? `Second run: ${m.message}` : m.message);
        if (m.code === 'out_of_range' || m.code === 'malformed') { S.edits = {}; if (A.server) syncControls(A.server); }
        break;
      default: break;
    }
  }

  function onBinary(pane, buf) {
    if (buf.byteLength < 4) return;
    const kind = magic(buf);
    if (kind === MAGIC.frame) onFrame(pane, decodeFrame(buf));
    else if (kind === MAGIC.raster) { pane.raster = decodeRaster(buf); pane.dirty = true; }
    else if (kind === MAGIC.z) { pane.z = decodeZ(buf); pane.dirty = true; }
  }

  function onExport(m) {
    S.lastExport = m;
    const blob = new Blob([m.text], { type: m.mime });
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = m.file_name;
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 5000);
  }

  // ---------- decoding ----------
  function decodeFrame(buf) {
    const dv = new DataView(buf);
    const n = dv.getUint32(16, true);
    const m = dv.getUint32(20, true);
    const f = {
      epoch: dv.getUint32(4, true),
      step: Number(dv.getBigUint64(8, true)),
      n, m,
      base: [dv.getFloat32(24, true), dv.getFloat32(28, true), dv.getFloat32(32, true)],
      robotRadius: dv.getFloat32(36, true),
      signalRange: dv.getFloat32(40, true),
      meanP: dv.getFloat32(44, true),
      meanI: dv.getFloat32(48, true),
      emitting: dv.getUint32(52, true),
      delivered: dv.getFloat64(56, true),
      extracted: dv.getFloat64(64, true),
      carried: dv.getFloat64(72, true),
      left: dv.getFloat64(80, true),
      overlaps: Number(dv.getBigUint64(88, true)),
      firstArrival: Number(dv.getBigInt64(96, true)),
      atMines: dv.getUint32(104, true),
      exhausted: dv.getUint32(108, true),
      activities: [],
      playing: (dv.getUint32(148, true) & 1) !== 0,
      pixel: (dv.getUint32(148, true) & 2) !== 0,
    };
    for (let k = 0; k < 9; k++) f.activities.push(dv.getUint32(112 + 4 * k, true));
    let o = FRAME_HEADER;
    f.mines = new Float32Array(buf, o, 5 * m); o += 20 * m;
    f.pos = new Float32Array(buf, o, 2 * n); o += 8 * n;
    f.vel = new Float32Array(buf, o, 2 * n); o += 8 * n;
    f.intensity = new Float32Array(buf, o, n); o += 4 * n;
    f.activity = new Uint8Array(buf, o, n); o += n;
    f.flags = new Uint8Array(buf, o, n);
    return f;
  }

  function decodeRaster(buf) {
    const dv = new DataView(buf);
    const epoch = dv.getUint32(4, true);
    const w = dv.getUint32(8, true);
    const h = dv.getUint32(12, true);
    const cell = dv.getFloat32(16, true);
    const encoding = dv.getUint32(20, true);
    const count = dv.getUint32(24, true);
    const image = new ImageData(w, h);
    const px = new Uint32Array(image.data.buffer);
    const [r, g, b] = rgb(COLOURS.obstacle);
    const blockedPx = ((255 << 24) | (b << 16) | (g << 8) | r) >>> 0; // little-endian RGBA
    const total = w * h;
    if (encoding === 1) {
      let i = 0;
      let blocked = false;
      for (let k = 0; k < count && i < total; k++) {
        const run = dv.getUint32(28 + 4 * k, true);
        if (blocked) px.fill(blockedPx, i, Math.min(total, i + run));
        i += run;
        blocked = !blocked;
      }
    } else {
      const bits = new Uint8Array(buf, 28, count);
      for (let i = 0; i < total; i++) if ((bits[i >> 3] >> (i & 7)) & 1) px[i] = blockedPx;
    }
    // Image row y is raster row y (row 0 at the bottom); the world transform flips y.
    const c = document.createElement('canvas');
    c.width = w;
    c.height = h;
    c.getContext('2d').putImageData(image, 0, 0);
    return { epoch, w, h, cell, canvas: c };
  }

  function decodeZ(buf) {
    const dv = new DataView(buf);
    const epoch = dv.getUint32(4, true);
    const step = Number(dv.getBigUint64(8, true));
    const cols = dv.getUint32(16, true);
    const rows = dv.getUint32(20, true);
    const values = new Float32Array(buf, 32, cols * rows);
    let maxAbs = 0;
    for (const v of values) maxAbs = Math.max(maxAbs, Math.abs(v));
    const scale = Math.max(maxAbs, 0.5);
    const image = new ImageData(cols, rows);
    const d = image.data;
    const stops = SURFACE.map(([t, hex]) => [t, rgb(hex)]);
    for (let i = 0; i < values.length; i++) {
      const t = Math.max(-1, Math.min(1, values[i] / scale));
      let k = 1;
      while (k < stops.length - 1 && t > stops[k][0]) k++;
      const [t0, c0] = stops[k - 1];
      const [t1, c1] = stops[k];
      const u = t1 > t0 ? (t - t0) / (t1 - t0) : 0;
      for (let j = 0; j < 3; j++) d[4 * i + j] = Math.round(c0[j] + (c1[j] - c0[j]) * u);
      d[4 * i + 3] = Math.round(215 * Math.min(1, Math.sqrt(Math.abs(t)) * 1.1));
    }
    const c = document.createElement('canvas');
    c.width = cols;
    c.height = rows;
    c.getContext('2d').putImageData(image, 0, 0);
    return { epoch, step, cols, rows, canvas: c, maxAbs };
  }

  // ---------- messages ----------
  function onHello(m) {
    S.hello = m;
    S.names = m.activity_names;
    S.colours = m.activity_colours;
    const mc = m.map_colours || {};
    const names = { obstacle: 'obstacle', free: 'free', base: 'base', base_outline: 'baseOutline', mine: 'mine',
      mine_empty: 'mineEmpty', ring_attractive: 'attract', ring_repulsive: 'repel' };
    for (const [k, v] of Object.entries(names)) if (mc[k]) COLOURS[v] = mc[k];
    if (Array.isArray(m.surface_stops) && m.surface_stops.length >= 2) SURFACE = m.surface_stops;
    $('z-gradient').style.background = `linear-gradient(90deg, ${SURFACE.map(([t, c]) => `${c} ${((t + 1) * 50).toFixed(0)}%`).join(', ')})`;
    document.documentElement.style.setProperty('--attract', COLOURS.attract);
    document.documentElement.style.setProperty('--repel', COLOURS.repel);
    const sel = $('scenario');
    sel.replaceChildren(...m.scenarios.map((name) => new Option(name, name)));
    $('robots').max = String(m.caps.max_robots);
    $('robots').title = `Number of robots, 1 to ${m.caps.max_robots} (applies on reset)`;
    buildLegend();
  }

  function buildLegend() {
    const legend = $('legend');
    legend.replaceChildren();
    S.names.forEach((name, k) => {
      const span = document.createElement('span');
      const chip = document.createElement('i');
      chip.style.background = S.colours[k];
      const count = document.createElement('b');
      count.id = `count-${k}`;
      count.textContent = '0';
      span.append(chip, document.createTextNode(name), count);
      legend.append(span);
    });
  }

  function onState(pane, st) {
    const previous = pane.server;
    pane.server = st;
    if (!previous || previous.epoch !== st.epoch) {
      pane.whole = [];
      pane.recent = [];
      S.chartsDirty = true;
      const w = st.world.width * st.world.cell_size;
      const h = st.world.height * st.world.cell_size;
      if (!previous || previous.world.width !== st.world.width || previous.world.height !== st.world.height) fitView(pane, w, h);
    }
    // A new scenario: the selected robot belonged to the old world.
    if (previous && previous.scenario !== st.scenario && pane.selected !== null) {
      pane.selected = null;
      pane.robot = null;
    }
    // The server let the robot go on a rebuild (fewer robots, another scenario). Other states may
    // predate the page's last `inspect`, so they do not deselect.
    if (st.selected === null && pane.selected !== null && previous && previous.epoch !== st.epoch) {
      pane.selected = null;
      pane.robot = null;
    }
    if (pane === A) {
      for (const k of LIVE_PARAMS) {
        if (S.edits[k] !== undefined && Math.abs(st.params[k] - S.edits[k]) < 1e-4) delete S.edits[k];
      }
      syncControls(st);
      if (st.note) {
        const note = $('note');
        note.textContent = st.note.text;
        note.className = `note ${st.note.applied.replace('+', '-')}`;
      }
    }
    renderStop();
    renderHeads();
    renderInspector();
    pane.dirty = true;
  }

  function syncControls(st) {
    for (const k of LIVE_PARAMS) {
      $(`${k}-value`).textContent = fmt(st.params[k]);
      if (S.edits[k] === undefined) $(k).value = String(st.params[k]);
    }
    $('robots-value').textContent = String(st.robots);
    $('seed-value').textContent = String(st.seed);
    if (document.activeElement !== $('robots')) $('robots').value = String(st.pending.robots ?? st.robots);
    if (document.activeElement !== $('seed')) $('seed').value = String(st.pending.seed ?? st.seed);
    $('robot-type').value = st.robot_type ?? 'custom';
    const pending = [];
    if (st.pending.robots !== null) pending.push(`${st.pending.robots} robots`);
    if (st.pending.seed !== null) pending.push(`seed ${st.pending.seed}`);
    $('pending').hidden = pending.length === 0;
    $('pending').textContent = `Waiting for a reset: ${pending.join(', ')}. Press ↺ Reset to apply.`;
    $('play').classList.toggle('active', st.playing);
    $('pause').classList.toggle('active', !st.playing);
    $('quick-play').textContent = st.playing ? '❚❚' : '▶';
    const speed = st.steps_per_second === null ? 'max' : String(st.steps_per_second);
    if ([...$('speed').options].some((o) => o.value === speed)) $('speed').value = speed;
    const sel = $('scenario');
    if (![...sel.options].some((o) => o.value === st.scenario)) {
      [...sel.options].filter((o) => o.dataset.custom).forEach((o) => o.remove());
      const o = new Option(`${st.scenario} (file)`, st.scenario);
      o.dataset.custom = '1';
      sel.append(o);
    }
    sel.value = st.scenario;
    $('scenario-desc').textContent = st.description;
    $('scenario-desc').title = st.about ? `${st.description}\n${st.about}` : st.description;
    $('horizon').textContent = ` / ${st.horizon}`;
    $('show-z').checked = st.z;
    S.show.z = st.z;
    $('z-scale').hidden = !st.z;
  }

  // The stop banner: the run stopped by itself (horizon, out of energy, mines empty).
  function renderStop() {
    const stops = [A, B].filter((p) => (p === A || S.compare) && p.server && p.server.stop);
    $('stop-banner').hidden = stops.length === 0;
    $('stop-text').textContent = stops.map((p) => `${S.compare ? `${p.name}: ` : ''}Stopped: ${p.server.stop.text}.`).join(' ');
  }

  // What each pane runs, when comparing.
  function variantText(st) {
    if (!st) return '…';
    return varied() === 'alpha' ? `α = ${fmt(st.params.alpha)}` : `robot type ${st.robot_type ?? 'custom'}`;
  }
  function renderHeads() {
    $('pane-a-head').hidden = !S.compare;
    $('pane-b').hidden = !S.compare;
    if (!S.compare) return;
    $('pane-a-head').textContent = `A · ${variantText(A.server)}`;
    $('pane-b-head').textContent = `B · ${variantText(B.server)} · same scenario and seed`;
  }

  function onFrame(pane, f) {
    pane.framesReceived++;
    pane.unacked++;
    pane.frame = f;
    if (!pane.server || f.epoch === pane.server.epoch) {
      const last = pane.recent[pane.recent.length - 1];
      if (last && f.step < last.step) { pane.recent = []; pane.whole = []; }
      if (!last || f.step > last.step) {
        const e = { step: f.step, delivered: f.delivered, p: f.meanP, i: f.meanI, acts: f.activities, n: f.n };
        pane.recent.push(e);
        if (pane.recent.length > MAX_RECENT) pane.recent.splice(0, pane.recent.length - MAX_RECENT);
        pane.whole.push(e);
        if (pane.whole.length > MAX_WHOLE) pane.whole = pane.whole.filter((_, k) => k % 2 === 0 || k === pane.whole.length - 1);
        S.chartsDirty = true;
      }
    }
    const now = performance.now();
    const previous = pane.rateSamples[pane.rateSamples.length - 1];
    if (previous && f.step < previous[1]) pane.rateSamples = []; // a new run: no negative rates
    pane.rateSamples.push([now, f.step]);
    while (pane.rateSamples.length > 2 && now - pane.rateSamples[0][0] > 1500) pane.rateSamples.shift();
    pane.dirty = true;
  }

  // ---------- view ----------
  function worldSize(pane) {
    if (pane.raster) return [pane.raster.w * pane.raster.cell, pane.raster.h * pane.raster.cell];
    if (pane.server) return [pane.server.world.width * pane.server.world.cell_size, pane.server.world.height * pane.server.world.cell_size];
    return [1, 1];
  }
  // The area the world is fitted into: the canvas, less a small margin (nothing floats over it).
  function fitBox(pane) {
    const m = 8 * S.dpr;
    const c = pane.canvas;
    return { x: m, y: m, w: Math.max(10, c.width - 2 * m), h: Math.max(10, c.height - 2 * m) };
  }
  function baseScale(pane) {
    const [w, h] = worldSize(pane);
    const b = fitBox(pane);
    return Math.min(b.w / w, b.h / h);
  }
  function scale(pane) { return baseScale(pane) * pane.view.zoom; }
  function screenCentre(pane) { const b = fitBox(pane); return [b.x + b.w / 2, b.y + b.h / 2]; }
  function fitView(pane, w, h) {
    const [ww, wh] = w === undefined ? worldSize(pane) : [w, h];
    pane.view.cx = ww / 2;
    pane.view.cy = wh / 2;
    pane.view.zoom = 1;
    pane.dirty = true;
  }
  function fitAll() { fitView(A); if (S.compare) fitView(B); }
  function toWorld(pane, px, py) {
    const s = scale(pane);
    const [sx, sy] = screenCentre(pane);
    return [pane.view.cx + (px - sx) / s, pane.view.cy - (py - sy) / s];
  }
  function toScreen(pane, x, y) {
    const s = scale(pane);
    const [sx, sy] = screenCentre(pane);
    return [sx + (x - pane.view.cx) * s, sy - (y - pane.view.cy) * s];
  }
  function zoomAt(pane, px, py, factor) {
    const [wx, wy] = toWorld(pane, px, py);
    pane.view.zoom = Math.max(0.3, Math.min(400, pane.view.zoom * factor));
    const s = scale(pane);
    const [sx, sy] = screenCentre(pane);
    pane.view.cx = wx - (px - sx) / s;
    pane.view.cy = wy + (py - sy) / s;
    pane.dirty = true;
  }

  // Two panes side by side or one above the other, whichever shows the world larger.
  function arrangePanes() {
    const stage = $('panes').getBoundingClientRect();
    const [ww, wh] = worldSize(A);
    const sideBySide = Math.min(stage.width / 2 / ww, stage.height / wh);
    const stacked = Math.min(stage.width / ww, stage.height / 2 / wh);
    $('panes').classList.toggle('stacked', S.compare && stacked > sideBySide);
  }

  function resize() {
    S.dpr = window.devicePixelRatio || 1;
    arrangePanes();
    for (const pane of [A, B]) {
      const r = pane.canvas.getBoundingClientRect();
      const w = Math.max(1, Math.round(r.width * S.dpr));
      const h = Math.max(1, Math.round(r.height * S.dpr));
      if (pane.canvas.width !== w || pane.canvas.height !== h) { pane.canvas.width = w; pane.canvas.height = h; }
      pane.dirty = true;
    }
    for (const c of document.querySelectorAll('.charts canvas')) {
      const cr = c.getBoundingClientRect();
      c.width = Math.max(1, Math.round(cr.width * S.dpr));
      c.height = Math.max(1, Math.round(cr.height * S.dpr));
    }
    S.chartsDirty = true;
  }
  const observer = new ResizeObserver(resize);
  observer.observe($('stage'));
  observer.observe($('panes'));
  for (const c of document.querySelectorAll('.charts canvas')) observer.observe(c);
  window.addEventListener('resize', resize);

  // ---------- drawing ----------
  function draw(pane) {
    const canvas = pane.canvas;
    const ctx = pane.ctx;
    const W = canvas.width;
    const H = canvas.height;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = COLOURS.background;
    ctx.fillRect(0, 0, W, H);
    const f = pane.frame;
    if (!pane.raster) return;
    const [ww, wh] = worldSize(pane);
    const s = scale(pane);
    const [ox, oy] = toScreen(pane, 0, 0);
    const px = 1 / s; // one canvas pixel in world units
    const d = S.dpr;
    ctx.setTransform(s, 0, 0, -s, ox, oy);
    ctx.fillStyle = COLOURS.free;
    ctx.fillRect(0, 0, ww, wh);
    if (S.show.z && pane.z && pane.server && pane.z.epoch === pane.server.epoch) {
      ctx.imageSmoothingEnabled = true;
      ctx.drawImage(pane.z.canvas, 0, 0, ww, wh);
    }
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(pane.raster.canvas, 0, 0, ww, wh);
    ctx.lineWidth = px * d;
    ctx.strokeStyle = COLOURS.border;
    ctx.strokeRect(0, 0, ww, wh);
    if (!f || (pane.server && f.epoch !== pane.server.epoch)) return;

    // Visible world rectangle, for culling.
    const [vx0, vy1] = toWorld(pane, 0, 0);
    const [vx1, vy0] = toWorld(pane, W, H);
    const r = f.robotRadius;
    const range = f.signalRange;
    const visible = (x, y, m) => x > vx0 - m && x < vx1 + m && y > vy0 - m && y < vy1 + m;

    // Base.
    const [bx, by, br] = f.base;
    ctx.beginPath();
    ctx.arc(bx, by, br, 0, 2 * Math.PI);
    ctx.fillStyle = COLOURS.base;
    ctx.fill();
    ctx.lineWidth = 2 * px * d;
    ctx.strokeStyle = COLOURS.baseOutline;
    ctx.stroke();

    // Mines: the outline is the mine, the filled disc what is left.
    for (let k = 0; k < f.m; k++) {
      const [x, y, radius, volume, initial] = f.mines.subarray(5 * k, 5 * k + 5);
      if (!visible(x, y, radius)) continue;
      ctx.beginPath();
      ctx.arc(x, y, radius, 0, 2 * Math.PI);
      ctx.fillStyle = COLOURS.mineEmpty;
      ctx.fill();
      const left = initial > 0 ? Math.max(0, Math.min(1, volume / initial)) : 0;
      if (left > 0) {
        ctx.beginPath();
        ctx.arc(x, y, radius * Math.sqrt(left), 0, 2 * Math.PI);
        ctx.fillStyle = COLOURS.mine;
        ctx.fill();
      }
      ctx.beginPath();
      ctx.arc(x, y, radius, 0, 2 * Math.PI);
      ctx.lineWidth = 1.5 * px * d;
      ctx.strokeStyle = COLOURS.mine;
      ctx.stroke();
    }

    // Signal ranges of the emitters.
    if (S.show.rings) {
      const plus = new Path2D();
      const minus = new Path2D();
      let drawn = 0;
      for (let i = 0; i < f.n && drawn < 5000; i++) {
        if (!(f.flags[i] & 1)) continue;
        const x = f.pos[2 * i];
        const y = f.pos[2 * i + 1];
        if (!visible(x, y, range)) continue;
        const p = f.intensity[i] >= 0 ? plus : minus;
        p.moveTo(x + range, y);
        p.arc(x, y, range, 0, 2 * Math.PI);
        drawn++;
      }
      ctx.lineWidth = px * d;
      ctx.fillStyle = rgba(COLOURS.attract, 0.05);
      ctx.fill(plus);
      ctx.strokeStyle = rgba(COLOURS.attract, 0.5);
      ctx.stroke(plus);
      ctx.fillStyle = rgba(COLOURS.repel, 0.05);
      ctx.fill(minus);
      ctx.strokeStyle = rgba(COLOURS.repel, 0.5);
      ctx.stroke(minus);
    }

    // Robots, one path per task colour; on the pixel world each robot is its cell.
    const cell = pane.raster ? pane.raster.cell : pane.server ? pane.server.world.cell_size : 1;
    const body = f.pixel ? 0.5 * cell : r;
    const tiny = body * s < 1.5 * d;
    const paths = S.colours.map(() => new Path2D());
    const vectors = new Path2D();
    const emitPlus = new Path2D();
    const emitMinus = new Path2D();
    const half = Math.max(body, 0.9 * px * d);
    for (let i = 0; i < f.n; i++) {
      const x = f.pos[2 * i];
      const y = f.pos[2 * i + 1];
      if (!visible(x, y, r + 2)) continue;
      const p = paths[f.activity[i]] || paths[paths.length - 1];
      if (!p) continue;
      if (tiny) {
        p.rect(x - half, y - half, 2 * half, 2 * half);
        continue;
      }
      if (f.pixel) {
        p.rect(x - body, y - body, 2 * body, 2 * body);
      } else {
        p.moveTo(x + r, y);
        p.arc(x, y, r, 0, 2 * Math.PI);
      }
      if (f.flags[i] & 1) {
        const e = f.intensity[i] >= 0 ? emitPlus : emitMinus;
        e.moveTo(x + body * 1.45, y);
        e.arc(x, y, body * 1.45, 0, 2 * Math.PI);
      }
      if (S.show.vectors) {
        const vx = f.vel[2 * i];
        const vy = f.vel[2 * i + 1];
        if (vx * vx + vy * vy > 1e-6) {
          vectors.moveTo(x, y);
          vectors.lineTo(x + VECTOR_SCALE * vx, y + VECTOR_SCALE * vy);
        }
      }
    }
    if (S.show.vectors && !tiny) {
      ctx.lineWidth = 1.2 * px * d;
      ctx.lineCap = 'round';
      ctx.strokeStyle = COLOURS.vector;
      ctx.stroke(vectors);
    }
    paths.forEach((p, k) => { ctx.fillStyle = S.colours[k]; ctx.fill(p); });
    if (!tiny) {
      ctx.lineWidth = 1.4 * px * d;
      ctx.strokeStyle = COLOURS.attract;
      ctx.stroke(emitPlus);
      ctx.strokeStyle = COLOURS.repel;
      ctx.stroke(emitMinus);
    }

    // The selected robot, its signal range and its neighbours.
    const sel = pane.selected;
    if (sel !== null && sel < f.n) {
      const x = f.pos[2 * sel];
      const y = f.pos[2 * sel + 1];
      const ring = new Path2D();
      for (let j = 0; j < f.n; j++) {
        if (j === sel) continue;
        const dx = f.pos[2 * j] - x;
        const dy = f.pos[2 * j + 1] - y;
        if (dx * dx + dy * dy <= range * range) {
          ring.moveTo(f.pos[2 * j] + r * 1.9, f.pos[2 * j + 1]);
          ring.arc(f.pos[2 * j], f.pos[2 * j + 1], r * 1.9, 0, 2 * Math.PI);
        }
      }
      ctx.lineWidth = 1.6 * px * d;
      ctx.strokeStyle = COLOURS.neighbour;
      ctx.stroke(ring);
      ctx.beginPath();
      ctx.arc(x, y, range, 0, 2 * Math.PI);
      ctx.setLineDash([6 * px * d, 4 * px * d]);
      ctx.lineWidth = 1.5 * px * d;
      ctx.strokeStyle = 'rgba(17, 17, 17, 0.7)';
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.beginPath();
      ctx.arc(x, y, Math.max(r * 2.4, 6 * px * d), 0, 2 * Math.PI);
      ctx.lineWidth = 3.5 * px * d;
      ctx.strokeStyle = COLOURS.select;
      ctx.stroke();
    }

    // Labels, in screen space.
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.font = `${11 * d}px system-ui, sans-serif`;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    const label = (text, x, y, colour) => {
      ctx.lineWidth = 3 * d;
      ctx.strokeStyle = 'rgba(251, 250, 246, 0.9)';
      ctx.strokeText(text, x, y);
      ctx.fillStyle = colour;
      ctx.fillText(text, x, y);
    };
    const [sbx, sby] = toScreen(pane, bx, by - br);
    label('base', sbx, sby + 3 * d, COLOURS.baseOutline);
    // Mine labels only where they are legible: a mine at least 14 px across, 80 labels at most.
    let labels = 0;
    for (let k = 0; k < f.m && labels < 80; k++) {
      const [x, y, radius, volume] = f.mines.subarray(5 * k, 5 * k + 4);
      if (radius * s < 7 * d || !visible(x, y, radius)) continue;
      labels++;
      const [sx, sy] = toScreen(pane, x, y - radius);
      label(`mine ${fmtFixed(volume, 1)}`, sx, sy + 3 * d, COLOURS.mine);
    }
  }

  // ---------- charts ----------
  // The samples the charts show: the last `window` steps, or the whole run.
  function chartSamples(pane) {
    if ($('chart-whole').checked) return pane.whole;
    const h = pane.recent;
    if (h.length === 0) return h;
    const from = h[h.length - 1].step - Number($('chart-window').value);
    let k = h.length - 1;
    while (k > 0 && h[k - 1].step >= from) k--;
    return h.slice(k);
  }
  // The step range of the charts, for the axis (both panes share it).
  function chartRange(series) {
    let x0 = Infinity;
    let x1 = -Infinity;
    for (const h of series) {
      if (h.length === 0) continue;
      x0 = Math.min(x0, h[0].step);
      x1 = Math.max(x1, h[h.length - 1].step);
    }
    if (!Number.isFinite(x0)) return null;
    if (!$('chart-whole').checked) x0 = Math.min(x0, Math.max(0, x1 - Number($('chart-window').value)));
    return [x0, Math.max(x1, x0 + 1)];
  }
  // Ticks at round steps between x0 and x1, at most `most` of them.
  function ticks(x0, x1, most) {
    const span = x1 - x0;
    const raw = span / Math.max(1, most);
    const p = 10 ** Math.floor(Math.log10(Math.max(raw, 1)));
    const step = [1, 2, 5, 10].map((m) => m * p).find((v) => v >= raw) || 10 * p;
    const out = [];
    for (let t = Math.ceil(x0 / step) * step; t <= x1; t += step) out.push(t);
    return out;
  }
  // Plot area and axes: the labels sit in gutters, never under the lines.
  function plotFrame(g, W, H, range, lo, hi, yLabels) {
    const d = S.dpr;
    g.font = `${10 * d}px system-ui, sans-serif`;
    const left = yLabels ? Math.ceil(Math.max(g.measureText(fmt(hi, 2)).width, g.measureText(fmt(lo, 2)).width)) + 6 * d : 3 * d;
    const box = { x: left, y: 5 * d, w: Math.max(4, W - left - 5 * d), h: Math.max(4, H - 5 * d - 14 * d) };
    const [x0, x1] = range;
    const X = (st) => box.x + ((st - x0) / (x1 - x0)) * box.w;
    const Y = (v) => box.y + box.h - ((v - lo) / (hi - lo)) * box.h;
    g.strokeStyle = '#d8d4ca';
    g.lineWidth = d;
    g.strokeRect(box.x, box.y, box.w, box.h);
    g.fillStyle = '#5d6168';
    g.textBaseline = 'top';
    g.textAlign = 'center';
    const marks = ticks(x0, x1, Math.max(2, Math.floor(box.w / (48 * d))));
    for (const t of marks) {
      const x = X(t);
      g.beginPath();
      g.moveTo(x, box.y + box.h);
      g.lineTo(x, box.y + box.h + 3 * d);
      g.stroke();
      const text = fmtStep(t);
      const half = g.measureText(text).width / 2;
      g.fillText(text, Math.min(W - half - 1, Math.max(half + 1, x)), box.y + box.h + 3 * d);
    }
    if (yLabels) {
      g.textAlign = 'right';
      g.textBaseline = 'top';
      g.fillText(fmt(hi, 2), box.x - 3 * d, box.y);
      g.textBaseline = 'bottom';
      g.fillText(fmt(lo, 2), box.x - 3 * d, box.y + box.h);
    }
    return { box, X, Y };
  }

  function lineChart(c, key, colour, fixed) {
    const g = c.getContext('2d');
    const W = c.width;
    const H = c.height;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.clearRect(0, 0, W, H);
    const series = [chartSamples(A)];
    if (S.compare) series.push(chartSamples(B));
    const range = chartRange(series);
    if (!range) return;
    let lo = fixed ? fixed[0] : 0;
    let hi = fixed ? fixed[1] : 0;
    for (const h of series) for (const e of h) { lo = Math.min(lo, e[key]); hi = Math.max(hi, e[key]); }
    if (hi - lo < 1e-9) hi = lo + 1;
    const { box, X, Y } = plotFrame(g, W, H, range, lo, hi, true);
    if (lo < 0 && hi > 0) {
      g.strokeStyle = '#d8d4ca';
      g.beginPath();
      g.moveTo(box.x, Y(0));
      g.lineTo(box.x + box.w, Y(0));
      g.stroke();
    }
    series.forEach((h, k) => {
      if (h.length === 0) return;
      g.strokeStyle = colour;
      g.lineWidth = 1.6 * S.dpr;
      g.lineJoin = 'round';
      g.setLineDash(k === 1 ? [4 * S.dpr, 3 * S.dpr] : []);
      g.beginPath();
      const stride = Math.max(1, Math.floor(h.length / box.w));
      for (let j = 0; j < h.length; j += stride) {
        if (j === 0) g.moveTo(X(h[j].step), Y(h[j][key]));
        else g.lineTo(X(h[j].step), Y(h[j][key]));
      }
      const e = h[h.length - 1];
      g.lineTo(X(e.step), Y(e[key]));
      g.stroke();
      g.setLineDash([]);
    });
  }

  function taskChart(c) {
    const g = c.getContext('2d');
    const W = c.width;
    const H = c.height;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.clearRect(0, 0, W, H);
    const h = chartSamples(A);
    const range = chartRange([h]);
    if (!range || h.length === 0) return;
    const { box, X, Y } = plotFrame(g, W, H, range, 0, 1, false);
    const stride = Math.max(1, Math.floor(h.length / box.w));
    const samples = [];
    for (let k = 0; k < h.length; k += stride) samples.push(h[k]);
    if (samples[samples.length - 1] !== h[h.length - 1]) samples.push(h[h.length - 1]);
    if (samples.length === 1) samples.push({ ...samples[0], step: samples[0].step + 1 });
    const below = new Float32Array(samples.length);
    for (let a = 0; a < S.colours.length; a++) {
      g.beginPath();
      samples.forEach((e, k) => {
        const top = below[k] + (e.n > 0 ? e.acts[a] / e.n : 0);
        if (k === 0) g.moveTo(X(e.step), Y(top));
        else g.lineTo(X(e.step), Y(top));
      });
      for (let k = samples.length - 1; k >= 0; k--) g.lineTo(X(samples[k].step), Y(below[k]));
      g.closePath();
      g.fillStyle = S.colours[a];
      g.fill();
      samples.forEach((e, k) => { below[k] += e.n > 0 ? e.acts[a] / e.n : 0; });
    }
  }

  function drawCharts() {
    lineChart($('chart-delivered'), 'delivered', '#1b7a43');
    lineChart($('chart-p'), 'p', '#2f6fde');
    lineChart($('chart-i'), 'i', '#b2182b', [-0.05, 0.05]);
    taskChart($('chart-tasks'));
    const last = A.recent[A.recent.length - 1];
    const lastB = S.compare ? B.recent[B.recent.length - 1] : null;
    const both = (key, d) => (last ? fmtFixed(last[key], d) : '') + (lastB ? ` · B ${fmtFixed(lastB[key], d)}` : '');
    $('v-delivered').textContent = both('delivered', 2);
    $('v-p').textContent = both('p', 3);
    $('v-i').textContent = both('i', 3);
  }
  $('chart-whole').addEventListener('change', () => { S.chartsDirty = true; });
  $('chart-window').addEventListener('change', () => { S.chartsDirty = true; });

  function updateHud() {
    const f = A.frame;
    if (!f) return;
    $('step').textContent = String(f.step);
    const playing = A.server ? A.server.playing : f.playing;
    const rs = $('run-state');
    rs.textContent = playing ? 'playing' : 'paused';
    rs.className = playing ? 'playing' : 'paused';
    const a = A.rateSamples[0];
    const b = A.rateSamples[A.rateSamples.length - 1];
    const rate = a && b && b[0] > a[0] ? ((b[1] - a[1]) * 1000) / (b[0] - a[0]) : 0;
    $('rate').textContent = playing ? `≈ ${rate < 10 ? rate.toFixed(1) : Math.round(rate)} steps/s` : '';
    $('robots-count').textContent = `${f.n} robots · ${f.emitting} emitting`;
    // End-of-life states, as they come.
    const life = [];
    if (f.exhausted > 0) life.push(`${f.exhausted} of ${f.n} out of energy`);
    const initial = Array.from({ length: f.m }, (_, k) => f.mines[5 * k + 4]).reduce((s, v) => s + v, 0);
    if (f.m > 0 && initial > 0 && f.left <= 0) life.push('mines empty');
    $('life').hidden = life.length === 0;
    $('life').textContent = life.join(' · ');
    f.activities.forEach((count, k) => {
      const el = $(`count-${k}`);
      if (el) el.textContent = String(count);
    });
  }

  function renderInspector() {
    const pane = S.inspected;
    const box = $('inspector');
    const r = pane.robot;
    const shown = pane.selected !== null;
    const card = $('inspector-card');
    if (card.hidden === shown) { card.hidden = !shown; resize(); }
    if (!shown) {
      box.replaceChildren();
      return;
    }
    $('inspector-title').textContent = S.compare ? `Robot · run ${pane.name}` : 'Robot';
    if (!r || r.id !== pane.selected) {
      box.innerHTML = `<p class="muted">Robot #${pane.selected}…</p>`;
      return;
    }
    const sign = r.sign > 0 ? 'attractive' : r.sign < 0 ? 'repulsive' : '–';
    const head = document.createElement('div');
    head.className = 'robot-head';
    const chip = document.createElement('i');
    chip.className = 'chip';
    chip.style.background = S.colours[r.activity] || '#000';
    const id = document.createElement('b');
    id.textContent = `#${r.id}`;
    head.append(id, chip, document.createTextNode(r.task));
    const cells = [
      ['P', fmtFixed(r.personal, 3), 'personal satisfaction'],
      ['I', fmtFixed(r.intensity, 3), 'interactive satisfaction'],
      ['ΔI', fmtFixed(r.variation, 4), 'variation of I'],
      ['S(ΔI)', sign, 'sign of the variation'],
      ['energy', fmtFixed(r.energy, 1), ''],
      ['load', fmtFixed(r.load, 3), ''],
      ['emitting', r.emitting ? 'yes' : 'no', 'whether I is broadcast'],
      ['neighbours', String(r.neighbour_count), 'robots within signal range'],
    ];
    const grid = document.createElement('dl');
    for (const [k, v, title] of cells) {
      const item = document.createElement('div');
      const dt = document.createElement('dt');
      dt.textContent = k;
      if (title) dt.title = title;
      const dd = document.createElement('dd');
      dd.textContent = v;
      dd.title = v;
      item.append(dt, dd);
      grid.append(item);
    }
    const foot = document.createElement('p');
    foot.className = 'muted';
    foot.textContent = `at (${fmtFixed(r.position[0], 1)}, ${fmtFixed(r.position[1], 1)}) · step ${r.step}`;
    box.replaceChildren(head, grid, foot);
  }

  function frameLoop() {
    let hud = false;
    for (const pane of [A, B]) {
      if (pane.dirty) {
        draw(pane);
        pane.dirty = false;
        hud = true;
      }
      // Acknowledge the frames drawn: the server sends the next ones only then.
      while (pane.unacked > 0) {
        pane.unacked--;
        sendTo(pane, { cmd: 'ack' });
      }
    }
    if (hud) updateHud();
    if (S.chartsDirty) {
      drawCharts();
      S.chartsDirty = false;
    }
    requestAnimationFrame(frameLoop);
  }

  // ---------- picking, zoom, pan ----------
  for (const pane of [A, B]) {
    const canvas = pane.canvas;
    let drag = null;
    canvas.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY, cx: pane.view.cx, cy: pane.view.cy, moved: false };
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener('pointermove', (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x;
      const dy = e.clientY - drag.y;
      if (!drag.moved && Math.hypot(dx, dy) < 4) return;
      drag.moved = true;
      canvas.classList.add('dragging');
      const s = scale(pane) / S.dpr;
      pane.view.cx = drag.cx - dx / s;
      pane.view.cy = drag.cy + dy / s;
      pane.dirty = true;
    });
    canvas.addEventListener('pointerup', (e) => {
      if (drag && !drag.moved) pick(pane, e);
      drag = null;
      canvas.classList.remove('dragging');
    });
    canvas.addEventListener('pointercancel', () => { drag = null; canvas.classList.remove('dragging'); });
    canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      const rect = canvas.getBoundingClientRect();
      zoomAt(pane, (e.clientX - rect.left) * S.dpr, (e.clientY - rect.top) * S.dpr, Math.exp(-e.deltaY * 0.0015));
    }, { passive: false });
    canvas.addEventListener('dblclick', () => fitView(pane));
  }

  function pick(pane, e) {
    const f = pane.frame;
    if (!f) return;
    const rect = pane.canvas.getBoundingClientRect();
    const [wx, wy] = toWorld(pane, (e.clientX - rect.left) * S.dpr, (e.clientY - rect.top) * S.dpr);
    const reach = Math.max(f.robotRadius * 1.6, (8 * S.dpr) / scale(pane));
    let best = null;
    let bestD = reach * reach;
    for (let i = 0; i < f.n; i++) {
      const dx = f.pos[2 * i] - wx;
      const dy = f.pos[2 * i + 1] - wy;
      const d2 = dx * dx + dy * dy;
      if (d2 <= bestD) { bestD = d2; best = i; }
    }
    select(best, pane);
  }

  function select(id, pane = A) {
    // One robot at a time, in one pane.
    for (const p of [A, B]) {
      if (p !== pane && p.selected !== null) { p.selected = null; p.robot = null; sendTo(p, { cmd: 'inspect', robot: null }); p.dirty = true; }
    }
    pane.selected = id;
    pane.robot = null;
    S.inspected = pane;
    sendTo(pane, { cmd: 'inspect', robot: id });
    renderInspector();
    pane.dirty = true;
  }

  $('inspector-close').addEventListener('click', () => select(null, S.inspected));
  $('zoom-in').addEventListener('click', () => { for (const p of [A, B]) zoomAt(p, ...screenCentre(p), 1.4); });
  $('zoom-out').addEventListener('click', () => { for (const p of [A, B]) zoomAt(p, ...screenCentre(p), 1 / 1.4); });
  $('fit').addEventListener('click', fitAll);
  $('drawer-toggle').addEventListener('click', () => {
    const open = document.body.classList.toggle('drawer-open');
    $('drawer-toggle').setAttribute('aria-expanded', String(open));
  });

  // ---------- controls ----------
  const togglePlay = () => sendRun({ cmd: A.server && A.server.playing ? 'pause' : 'play' });
  $('play').addEventListener('click', () => sendRun({ cmd: 'play' }));
  $('pause').addEventListener('click', () => sendRun({ cmd: 'pause' }));
  $('quick-play').addEventListener('click', togglePlay);
  $('step-once').addEventListener('click', () => sendRun({ cmd: 'step' }));
  $('reset').addEventListener('click', () => sendRun({ cmd: 'reset' }));
  $('run-again').addEventListener('click', () => { sendRun({ cmd: 'reset' }); sendRun({ cmd: 'play' }); });
  $('continue').addEventListener('click', () => sendRun({ cmd: 'continue' }));
  $('speed').addEventListener('change', () => {
    const v = $('speed').value;
    sendRun({ cmd: 'speed', steps_per_second: v === 'max' ? null : Number(v) });
  });
  $('export-csv').addEventListener('click', () => sendTo(A, { cmd: 'export', what: 'metrics_csv' }));
  $('export-toml').addEventListener('click', () => sendTo(A, { cmd: 'export', what: 'scenario_toml' }));

  for (const k of LIVE_PARAMS) {
    const input = $(k);
    let timer = null;
    const push = () => {
      timer = null;
      const v = Number(input.value);
      if (!Number.isFinite(v)) return;
      S.edits[k] = v;
      sendSet({ [k]: v });
    };
    // While dragging, at most ten changes a second; the last one always goes.
    input.addEventListener('input', () => { if (timer === null) timer = setTimeout(push, 100); });
    input.addEventListener('change', () => { clearTimeout(timer); push(); });
  }
  $('robot-type').addEventListener('change', () => {
    const v = $('robot-type').value;
    if (v !== 'custom') sendSet({ robot_type: v });
  });
  function integerInput(id, key, lo, hi) {
    $(id).addEventListener('change', () => {
      const raw = $(id).value.trim();
      const v = Number(raw);
      const max = hi();
      if (!/^\d+$/.test(raw) || !Number.isSafeInteger(v) || v < lo || v > max) {
        showError(`${key} must be a whole number from ${lo} to ${max}`);
        if (A.server) syncControls(A.server);
        return;
      }
      sendSet({ [key]: v });
    });
  }
  integerInput('robots', 'robots', 1, () => (S.hello ? S.hello.caps.max_robots : 20000));
  integerInput('seed', 'seed', 0, () => Number.MAX_SAFE_INTEGER);

  $('scenario').addEventListener('change', () => {
    const name = $('scenario').value;
    const builtin = S.hello && S.hello.scenarios.includes(name);
    if (!builtin) return;
    S.lastToml = null;
    sendRun({ cmd: 'scenario', name });
    if (S.compare) sendVariation();
  });
  $('scenario-file').addEventListener('change', () => {
    const input = $('scenario-file');
    const file = input.files && input.files[0];
    if (!file) return;
    const limit = S.hello ? S.hello.caps.max_message_bytes - 256 : 65000;
    if (file.size > limit) {
      showError(`${file.name} is ${file.size} bytes; the server accepts scenario files up to about ${limit} bytes`);
      input.value = '';
      return;
    }
    const reader = new FileReader();
    reader.onload = () => {
      S.lastToml = String(reader.result);
      sendRun({ cmd: 'load_scenario', toml: S.lastToml });
      if (S.compare) sendVariation();
    };
    reader.onerror = () => showError(`cannot read ${file.name}`);
    reader.readAsText(file);
    input.value = '';
  });

  $('show-z').addEventListener('change', () => {
    S.show.z = $('show-z').checked;
    $('z-scale').hidden = !S.show.z;
    sendRun({ cmd: 'overlay', z: S.show.z });
    A.dirty = B.dirty = true;
  });
  $('show-rings').addEventListener('change', () => { S.show.rings = $('show-rings').checked; A.dirty = B.dirty = true; });
  $('show-vectors').addEventListener('change', () => { S.show.vectors = $('show-vectors').checked; A.dirty = B.dirty = true; });

  $('save-png').addEventListener('click', () => {
    draw(A);
    const name = `altruist-${A.server ? A.server.scenario : 'view'}-step${A.frame ? A.frame.step : 0}.png`;
    A.canvas.toBlob((blob) => {
      if (!blob) { showError('the browser could not encode the view as PNG'); return; }
      const a = document.createElement('a');
      a.href = URL.createObjectURL(blob);
      a.download = name;
      document.body.append(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 5000);
    }, 'image/png');
  });

  // ---------- side by side ----------
  // What the second run differs in, sent after anything that resets its parameters.
  function sendVariation() {
    if (varied() === 'alpha') {
      const v = Number($('compare-alpha').value);
      if (Number.isFinite(v) && v >= 0 && v <= 1) sendTo(B, { cmd: 'set', alpha: v });
      else showError('B\'s α must be a number from 0 to 1');
    } else {
      sendTo(B, { cmd: 'set', robot_type: $('compare-type').value });
    }
  }
  // Brings the second run to the first one's scenario, parameters and seed, then restarts both.
  function syncSecond() {
    const st = A.server;
    if (!st || !B.open) return;
    if (S.lastToml) sendTo(B, { cmd: 'load_scenario', toml: S.lastToml });
    else sendTo(B, { cmd: 'scenario', name: st.scenario });
    const change = { robots: st.pending.robots ?? st.robots, seed: st.pending.seed ?? st.seed };
    for (const k of LIVE_PARAMS) change[k] = st.params[k];
    if (st.robot_type) change.robot_type = st.robot_type;
    sendTo(B, { cmd: 'set', ...change });
    sendVariation();
    sendTo(B, { cmd: 'overlay', z: S.show.z });
    sendTo(B, { cmd: 'speed', steps_per_second: st.steps_per_second });
    sendRun({ cmd: 'reset' });
    sendTo(B, { cmd: st.playing ? 'play' : 'pause' });
  }
  function setCompare(on) {
    S.compare = on;
    $('compare').checked = on;
    if (on) {
      connect(B);
      const waitOpen = () => {
        if (!S.compare) return;
        if (B.open && B.server) syncSecond();
        else setTimeout(waitOpen, 30);
      };
      waitOpen();
    } else if (B.conn) {
      const conn = B.conn;
      B.conn = null;
      B.open = false;
      conn.close();
      if (S.inspected === B) select(null, A);
    }
    renderHeads();
    renderStop();
    resize();
    fitAll();
    S.chartsDirty = true;
  }
  $('compare').addEventListener('change', () => setCompare($('compare').checked));
  const showVary = () => {
    $('compare-type').hidden = varied() !== 'robot_type';
    $('compare-alpha').hidden = varied() !== 'alpha';
  };
  $('compare-vary').addEventListener('change', () => { showVary(); if (S.compare) syncSecond(); renderHeads(); });
  $('compare-type').addEventListener('change', () => { if (S.compare) syncSecond(); });
  $('compare-alpha').addEventListener('change', () => { if (S.compare) syncSecond(); });
  showVary();

  // ---------- keys ----------
  // Shortcuts work wherever the focus is, except where keys type text. A focused button must not
  // also act on space: the page handles the key, and the button's own activation is cancelled.
  const typing = (t) => t instanceof HTMLTextAreaElement
    || (t instanceof HTMLInputElement && !['range', 'checkbox', 'radio', 'button', 'file'].includes(t.type))
    || (t instanceof HTMLElement && t.isContentEditable);
  const SHORTCUTS = [' ', 's', '.', 'f', 'Escape'];
  document.addEventListener('keydown', (e) => {
    if (e.ctrlKey || e.metaKey || e.altKey || typing(e.target) || !SHORTCUTS.includes(e.key)) return;
    e.preventDefault();
    if (e.repeat && e.key === ' ') return;
    if (e.key === ' ') togglePlay();
    else if (e.key === '.' || e.key === 's') sendRun({ cmd: 'step' });
    else if (e.key === 'f') fitAll();
    else if (e.key === 'Escape') { select(null, S.inspected); document.body.classList.remove('drawer-open'); }
  }, true);
  document.addEventListener('keyup', (e) => {
    if (e.key === ' ' && !typing(e.target)) e.preventDefault();
  }, true);
  // A clicked button gives the focus back, so a select does not keep the arrow keys either.
  document.addEventListener('click', (e) => {
    const b = e.target instanceof Element ? e.target.closest('button') : null;
    if (b) b.blur();
  });

  // For tests and the console: the decoded state, and a way to select a robot.
  window.altruist = {
    state: A,
    panes: [A, B],
    page: S,
    send: (cmd) => sendTo(A, cmd),
    select: (id) => select(id, A),
    fit: fitAll,
    compare: setCompare,
    // The step range the charts show.
    chartRange: () => chartRange(S.compare ? [chartSamples(A), chartSamples(B)] : [chartSamples(A)]),
    // Where robot `id` of a pane is drawn, in viewport (CSS) pixels.
    screenOf: (id, pane = A) => {
      const f = pane.frame;
      if (!f || id < 0 || id >= f.n) return null;
      const [sx, sy] = toScreen(pane, f.pos[2 * id], f.pos[2 * id + 1]);
      const rect = pane.canvas.getBoundingClientRect();
      return { x: rect.left + sx / S.dpr, y: rect.top + sy / S.dpr };
    },
  };

  resize();
  connect(A);
  requestAnimationFrame(frameLoop);
})();
