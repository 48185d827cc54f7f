// altruist live viewer: draws the frames a server-side simulation streams over a WebSocket and
// sends the page's controls back as JSON commands. No framework, no build step, nothing fetched
// from the network. The protocol is documented in crates/viewer/src/protocol.rs and docs/VIEWER.md.
'use strict';

(() => {
  const $ = (id) => document.getElementById(id);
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
  const MAX_HISTORY = 4000;

  const canvas = $('world');
  const ctx = canvas.getContext('2d');

  const S = {
    ws: null,
    hello: null,
    names: [],
    colours: [],
    server: null, // last `state` message
    raster: null, // { epoch, w, h, cell, canvas }
    frame: null,
    z: null, // { epoch, step, cols, rows, canvas, maxAbs }
    robot: null, // last `robot` message
    selected: null,
    view: { cx: 0, cy: 0, zoom: 1, fitted: false },
    show: { z: false, rings: false, vectors: true },
    history: [],
    unacked: 0,
    dirty: true,
    chartsDirty: true,
    edits: {}, // slider values sent and not yet confirmed
    rateSamples: [],
    framesReceived: 0,
    dpr: window.devicePixelRatio || 1,
  };

  // ---------- small helpers ----------
  const fmt = (v, digits = 3) => {
    if (v === null || v === undefined || Number.isNaN(v)) return '–';
    const s = Number(v).toFixed(digits);
    return s.includes('.') ? s.replace(/0+$/, '').replace(/\.$/, '') : s;
  };
  const fmtFixed = (v, d) => {
    if (v === null || v === undefined || Number.isNaN(v)) return '–';
    const x = Math.abs(v) < 0.5 * 10 ** -d ? 0 : Number(v); // no "-0.000"
    return x.toFixed(d);
  };
  const rgb = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
  const rgba = (hex, a) => `rgba(${rgb(hex).join(', ')}, ${a})`;
  const magic = (buf) => String.fromCharCode(...new Uint8Array(buf, 0, 4));

  function send(obj) {
    if (S.ws && S.ws.readyState === WebSocket.OPEN) {
      S.ws.send(JSON.stringify(obj));
      return true;
    }
    return false;
  }

  let errorTimer = null;
  function showError(message) {
    $('error-text').textContent = message;
    $('error').hidden = false;
    clearTimeout(errorTimer);
    errorTimer = setTimeout(() => { $('error').hidden = true; }, 15000);
  }
  $('error-close').addEventListener('click', () => { $('error').hidden = true; });

  // ---------- connection ----------
  function connect() {
    const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const ws = new WebSocket(`${proto}//${location.host}/ws`);
    ws.binaryType = 'arraybuffer';
    S.ws = ws;
    setConn('connecting', 'connecting…');
    ws.onopen = () => setConn('open', 'connected');
    ws.onclose = () => {
      setConn('closed', 'disconnected · click to reconnect');
      if (S.ws === ws) showError('The connection to the server closed. Click “disconnected” (top right) to start a new simulation.');
    };
    ws.onerror = () => {};
    ws.onmessage = (ev) => {
      if (typeof ev.data === 'string') onText(ev.data);
      else onBinary(ev.data);
    };
  }
  function setConn(cls, text) {
    const el = $('conn');
    el.className = `conn ${cls}`;
    el.textContent = text;
  }
  $('conn').addEventListener('click', () => {
    if (!S.ws || S.ws.readyState === WebSocket.CLOSED) {
      $('error').hidden = true;
      S.history = [];
      connect();
    }
  });

  function onText(text) {
    let m;
    try { m = JSON.parse(text); } catch (e) { return; }
    switch (m.type) {
      case 'hello': onHello(m); break;
      case 'state': onState(m); break;
      case 'robot': S.robot = m; renderInspector(); S.dirty = true; break;
      case 'error':
        showError(m.message);
        if (m.code === 'out_of_range' || m.code === 'malformed') { S.edits = {}; if (S.server) syncControls(S.server); }
        break;
      default: break;
    }
  }

  function onBinary(buf) {
    if (buf.byteLength < 4) return;
    const kind = magic(buf);
    if (kind === MAGIC.frame) onFrame(decodeFrame(buf));
    else if (kind === MAGIC.raster) { S.raster = decodeRaster(buf); S.dirty = true; }
    else if (kind === MAGIC.z) { S.z = decodeZ(buf); S.dirty = true; }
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

  function onState(st) {
    const previous = S.server;
    S.server = st;
    if (!previous || previous.epoch !== st.epoch) {
      S.history = [];
      S.chartsDirty = true;
      const w = st.world.width * st.world.cell_size;
      const h = st.world.height * st.world.cell_size;
      if (!previous || previous.world.width !== st.world.width || previous.world.height !== st.world.height) fitView(w, h);
    }
    for (const k of LIVE_PARAMS) {
      if (S.edits[k] !== undefined && Math.abs(st.params[k] - S.edits[k]) < 1e-4) delete S.edits[k];
    }
    syncControls(st);
    if (st.note) {
      const note = $('note');
      note.textContent = st.note.text;
      note.className = `note ${st.note.applied.replace('+', '-')}`;
    }
    if (st.selected === null && S.selected !== null) { S.selected = null; S.robot = null; renderInspector(); }
    S.dirty = true;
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
    $('scenario-desc').title = st.description;
    $('show-z').checked = st.z;
    S.show.z = st.z;
    $('z-scale').hidden = !st.z;
  }

  function onFrame(f) {
    S.framesReceived++;
    S.unacked++;
    S.frame = f;
    if (!S.server || f.epoch === S.server.epoch) {
      const last = S.history[S.history.length - 1];
      if (last && f.step < last.step) S.history = [];
      if (!last || f.step > last.step) {
        S.history.push({ step: f.step, delivered: f.delivered, p: f.meanP, i: f.meanI, acts: f.activities, n: f.n });
        if (S.history.length > MAX_HISTORY) S.history = S.history.filter((_, k) => k % 2 === 0 || k === S.history.length - 1);
        S.chartsDirty = true;
      }
    }
    const now = performance.now();
    S.rateSamples.push([now, f.step]);
    while (S.rateSamples.length > 2 && now - S.rateSamples[0][0] > 1500) S.rateSamples.shift();
    S.dirty = true;
  }

  // ---------- view ----------
  function worldSize() {
    if (S.raster) return [S.raster.w * S.raster.cell, S.raster.h * S.raster.cell];
    if (S.server) return [S.server.world.width * S.server.world.cell_size, S.server.world.height * S.server.world.cell_size];
    return [1, 1];
  }
  // The area the world is fitted into (the HUD and the legend float over the canvas).
  function fitBox() {
    const d = S.dpr;
    const top = 52 * d;
    const bottom = 56 * d;
    const side = 14 * d;
    return { x: side, y: top, w: Math.max(10, canvas.width - 2 * side), h: Math.max(10, canvas.height - top - bottom) };
  }
  function baseScale() {
    const [w, h] = worldSize();
    const b = fitBox();
    return Math.min(b.w / w, b.h / h);
  }
  function scale() { return baseScale() * S.view.zoom; }
  function screenCentre() { const b = fitBox(); return [b.x + b.w / 2, b.y + b.h / 2]; }
  function fitView(w, h) {
    const [ww, wh] = w === undefined ? worldSize() : [w, h];
    S.view.cx = ww / 2;
    S.view.cy = wh / 2;
    S.view.zoom = 1;
    S.dirty = true;
  }
  function toWorld(px, py) {
    const s = scale();
    const [sx, sy] = screenCentre();
    return [S.view.cx + (px - sx) / s, S.view.cy - (py - sy) / s];
  }
  function toScreen(x, y) {
    const s = scale();
    const [sx, sy] = screenCentre();
    return [sx + (x - S.view.cx) * s, sy - (y - S.view.cy) * s];
  }
  function zoomAt(px, py, factor) {
    const [wx, wy] = toWorld(px, py);
    S.view.zoom = Math.max(0.3, Math.min(400, S.view.zoom * factor));
    const s = scale();
    const [sx, sy] = screenCentre();
    S.view.cx = wx - (px - sx) / s;
    S.view.cy = wy + (py - sy) / s;
    S.dirty = true;
  }

  function resize() {
    S.dpr = window.devicePixelRatio || 1;
    const r = canvas.getBoundingClientRect();
    const w = Math.max(1, Math.round(r.width * S.dpr));
    const h = Math.max(1, Math.round(r.height * S.dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    for (const c of document.querySelectorAll('.charts canvas')) {
      const cr = c.getBoundingClientRect();
      c.width = Math.max(1, Math.round(cr.width * S.dpr));
      c.height = Math.max(1, Math.round(cr.height * S.dpr));
    }
    S.dirty = true;
    S.chartsDirty = true;
  }
  const observer = new ResizeObserver(resize);
  observer.observe($('stage'));
  for (const c of document.querySelectorAll('.charts canvas')) observer.observe(c);
  window.addEventListener('resize', resize);

  // ---------- drawing ----------
  function draw() {
    const W = canvas.width;
    const H = canvas.height;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = COLOURS.background;
    ctx.fillRect(0, 0, W, H);
    const f = S.frame;
    if (!S.raster) return;
    const [ww, wh] = worldSize();
    const s = scale();
    const [ox, oy] = toScreen(0, 0);
    const px = 1 / s; // one canvas pixel in world units
    const d = S.dpr;
    ctx.setTransform(s, 0, 0, -s, ox, oy);
    ctx.fillStyle = COLOURS.free;
    ctx.fillRect(0, 0, ww, wh);
    if (S.show.z && S.z && S.server && S.z.epoch === S.server.epoch) {
      ctx.imageSmoothingEnabled = true;
      ctx.drawImage(S.z.canvas, 0, 0, ww, wh);
    }
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(S.raster.canvas, 0, 0, ww, wh);
    ctx.lineWidth = px * d;
    ctx.strokeStyle = COLOURS.border;
    ctx.strokeRect(0, 0, ww, wh);
    if (!f || (S.server && f.epoch !== S.server.epoch)) return;

    // Visible world rectangle, for culling.
    const [vx0, vy1] = toWorld(0, 0);
    const [vx1, vy0] = toWorld(W, H);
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

    // Robots, one path per task colour.
    const tiny = r * s < 1.5 * d;
    const paths = S.colours.map(() => new Path2D());
    const vectors = new Path2D();
    const emitPlus = new Path2D();
    const emitMinus = new Path2D();
    const half = Math.max(r, 0.9 * px * d);
    for (let i = 0; i < f.n; i++) {
      const x = f.pos[2 * i];
      const y = f.pos[2 * i + 1];
      if (!visible(x, y, r + 2)) continue;
      const p = paths[f.activity[i]] || paths[paths.length - 1];
      if (tiny) {
        p.rect(x - half, y - half, 2 * half, 2 * half);
        continue;
      }
      p.moveTo(x + r, y);
      p.arc(x, y, r, 0, 2 * Math.PI);
      if (f.flags[i] & 1) {
        const e = f.intensity[i] >= 0 ? emitPlus : emitMinus;
        e.moveTo(x + r * 1.45, y);
        e.arc(x, y, r * 1.45, 0, 2 * Math.PI);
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
    const sel = S.selected;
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
      // Keep the inspector card off the robot.
      const [rx] = toScreen(x, y);
      $('inspector-card').classList.toggle('left', rx > W * 0.55);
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
    const [sbx, sby] = toScreen(bx, by - br);
    label('base', sbx, sby + 3 * d, COLOURS.baseOutline);
    // Mine labels only where they are legible: a mine at least 14 px across, 80 labels at most.
    let labels = 0;
    for (let k = 0; k < f.m && labels < 80; k++) {
      const [x, y, radius, volume] = f.mines.subarray(5 * k, 5 * k + 4);
      if (radius * s < 7 * d || !visible(x, y, radius)) continue;
      labels++;
      const [sx, sy] = toScreen(x, y - radius);
      label(`mine ${fmtFixed(volume, 1)}`, sx, sy + 3 * d, COLOURS.mine);
    }
  }

  // ---------- charts ----------
  function lineChart(c, key, colour, fixed) {
    const g = c.getContext('2d');
    const W = c.width;
    const H = c.height;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.clearRect(0, 0, W, H);
    const h = S.history;
    if (h.length === 0) return;
    let lo = fixed ? fixed[0] : 0;
    let hi = fixed ? fixed[1] : 0;
    for (const e of h) { lo = Math.min(lo, e[key]); hi = Math.max(hi, e[key]); }
    if (hi - lo < 1e-9) hi = lo + 1;
    const pad = 4 * S.dpr;
    const x0 = h[0].step;
    const x1 = Math.max(h[h.length - 1].step, x0 + 1);
    const X = (st) => pad + ((st - x0) / (x1 - x0)) * (W - 2 * pad);
    const Y = (v) => H - pad - ((v - lo) / (hi - lo)) * (H - 2 * pad);
    if (lo < 0 && hi > 0) {
      g.strokeStyle = '#d8d4ca';
      g.lineWidth = S.dpr;
      g.beginPath();
      g.moveTo(pad, Y(0));
      g.lineTo(W - pad, Y(0));
      g.stroke();
    }
    g.strokeStyle = colour;
    g.lineWidth = 1.6 * S.dpr;
    g.lineJoin = 'round';
    g.beginPath();
    const stride = Math.max(1, Math.floor(h.length / W));
    for (let k = 0; k < h.length; k += stride) {
      const e = h[k];
      if (k === 0) g.moveTo(X(e.step), Y(e[key]));
      else g.lineTo(X(e.step), Y(e[key]));
    }
    const e = h[h.length - 1];
    g.lineTo(X(e.step), Y(e[key]));
    g.stroke();
    g.fillStyle = '#8a8f96';
    g.font = `${9 * S.dpr}px system-ui, sans-serif`;
    g.textBaseline = 'top';
    g.fillText(fmt(hi, 2), pad, pad / 2);
    g.textBaseline = 'bottom';
    g.fillText(fmt(lo, 2), pad, H - pad / 2);
  }

  function taskChart(c) {
    const g = c.getContext('2d');
    const W = c.width;
    const H = c.height;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.clearRect(0, 0, W, H);
    const h = S.history;
    if (h.length === 0) return;
    const x0 = h[0].step;
    const x1 = Math.max(h[h.length - 1].step, x0 + 1);
    const X = (st) => ((st - x0) / (x1 - x0)) * W;
    const stride = Math.max(1, Math.floor(h.length / W));
    const samples = [];
    for (let k = 0; k < h.length; k += stride) samples.push(h[k]);
    if (samples[samples.length - 1] !== h[h.length - 1]) samples.push(h[h.length - 1]);
    if (samples.length === 1) samples.push({ ...samples[0], step: samples[0].step + 1 });
    const below = new Float32Array(samples.length);
    for (let a = 0; a < S.colours.length; a++) {
      g.beginPath();
      samples.forEach((e, k) => {
        const top = below[k] + (e.n > 0 ? e.acts[a] / e.n : 0);
        const px = X(e.step);
        const py = H - top * H;
        if (k === 0) g.moveTo(px, py);
        else g.lineTo(px, py);
      });
      for (let k = samples.length - 1; k >= 0; k--) g.lineTo(X(samples[k].step), H - below[k] * H);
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
    const last = S.history[S.history.length - 1];
    $('v-delivered').textContent = last ? fmtFixed(last.delivered, 2) : '';
    $('v-p').textContent = last ? fmtFixed(last.p, 3) : '';
    $('v-i').textContent = last ? fmtFixed(last.i, 3) : '';
  }

  function updateHud() {
    const f = S.frame;
    if (!f) return;
    $('step').textContent = String(f.step);
    const playing = S.server ? S.server.playing : f.playing;
    const rs = $('run-state');
    rs.textContent = playing ? 'playing' : 'paused';
    rs.className = playing ? 'playing' : 'paused';
    const a = S.rateSamples[0];
    const b = S.rateSamples[S.rateSamples.length - 1];
    const rate = a && b && b[0] > a[0] ? ((b[1] - a[1]) * 1000) / (b[0] - a[0]) : 0;
    $('rate').textContent = playing ? `≈ ${rate < 10 ? rate.toFixed(1) : Math.round(rate)} steps/s` : '';
    $('robots-count').textContent = `${f.n} robots · ${f.emitting} emitting`;
    f.activities.forEach((count, k) => {
      const el = $(`count-${k}`);
      if (el) el.textContent = String(count);
    });
  }

  function renderInspector() {
    const box = $('inspector');
    const r = S.robot;
    $('inspector-card').hidden = S.selected === null;
    if (S.selected === null) {
      box.replaceChildren();
      return;
    }
    if (!r || r.id !== S.selected) {
      box.innerHTML = `<p class="muted">Robot #${S.selected}…</p>`;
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
      const dt = document.createElement('dt');
      dt.textContent = k;
      if (title) dt.title = title;
      const dd = document.createElement('dd');
      dd.textContent = v;
      grid.append(dt, dd);
    }
    const foot = document.createElement('p');
    foot.className = 'muted';
    foot.textContent = `at (${fmtFixed(r.position[0], 1)}, ${fmtFixed(r.position[1], 1)}) · step ${r.step}`;
    box.replaceChildren(head, grid, foot);
  }

  function frameLoop() {
    if (S.dirty) {
      draw();
      updateHud();
      S.dirty = false;
    }
    if (S.chartsDirty) {
      drawCharts();
      S.chartsDirty = false;
    }
    // Acknowledge the frames drawn: the server sends the next ones only then.
    while (S.unacked > 0) {
      S.unacked--;
      send({ cmd: 'ack' });
    }
    requestAnimationFrame(frameLoop);
  }

  // ---------- picking, zoom, pan ----------
  let drag = null;
  canvas.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY, cx: S.view.cx, cy: S.view.cy, moved: false };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x;
    const dy = e.clientY - drag.y;
    if (!drag.moved && Math.hypot(dx, dy) < 4) return;
    drag.moved = true;
    canvas.classList.add('dragging');
    const s = scale() / S.dpr;
    S.view.cx = drag.cx - dx / s;
    S.view.cy = drag.cy + dy / s;
    S.dirty = true;
  });
  canvas.addEventListener('pointerup', (e) => {
    if (drag && !drag.moved) pick(e);
    drag = null;
    canvas.classList.remove('dragging');
  });
  canvas.addEventListener('pointercancel', () => { drag = null; canvas.classList.remove('dragging'); });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    const rect = canvas.getBoundingClientRect();
    zoomAt((e.clientX - rect.left) * S.dpr, (e.clientY - rect.top) * S.dpr, Math.exp(-e.deltaY * 0.0015));
  }, { passive: false });
  canvas.addEventListener('dblclick', () => fitView());

  function pick(e) {
    const f = S.frame;
    if (!f) return;
    const rect = canvas.getBoundingClientRect();
    const [wx, wy] = toWorld((e.clientX - rect.left) * S.dpr, (e.clientY - rect.top) * S.dpr);
    const reach = Math.max(f.robotRadius * 1.6, (8 * S.dpr) / scale());
    let best = null;
    let bestD = reach * reach;
    for (let i = 0; i < f.n; i++) {
      const dx = f.pos[2 * i] - wx;
      const dy = f.pos[2 * i + 1] - wy;
      const d2 = dx * dx + dy * dy;
      if (d2 <= bestD) { bestD = d2; best = i; }
    }
    select(best);
  }

  function select(id) {
    S.selected = id;
    S.robot = null;
    send({ cmd: 'inspect', robot: id });
    renderInspector();
    S.dirty = true;
  }

  $('inspector-close').addEventListener('click', () => select(null));
  $('zoom-in').addEventListener('click', () => zoomAt(...screenCentre(), 1.4));
  $('zoom-out').addEventListener('click', () => zoomAt(...screenCentre(), 1 / 1.4));
  $('fit').addEventListener('click', () => fitView());

  // ---------- controls ----------
  $('play').addEventListener('click', () => send({ cmd: 'play' }));
  $('pause').addEventListener('click', () => send({ cmd: 'pause' }));
  $('step-once').addEventListener('click', () => send({ cmd: 'step' }));
  $('reset').addEventListener('click', () => send({ cmd: 'reset' }));
  $('speed').addEventListener('change', () => {
    const v = $('speed').value;
    send({ cmd: 'speed', steps_per_second: v === 'max' ? null : Number(v) });
  });

  for (const k of LIVE_PARAMS) {
    const input = $(k);
    let timer = null;
    const push = () => {
      timer = null;
      const v = Number(input.value);
      if (!Number.isFinite(v)) return;
      S.edits[k] = v;
      send({ cmd: 'set', [k]: v });
    };
    // While dragging, at most ten changes a second; the last one always goes.
    input.addEventListener('input', () => { if (timer === null) timer = setTimeout(push, 100); });
    input.addEventListener('change', () => { clearTimeout(timer); push(); });
  }
  $('robot-type').addEventListener('change', () => {
    const v = $('robot-type').value;
    if (v !== 'custom') send({ cmd: 'set', robot_type: v });
  });
  function integerInput(id, key, lo, hi) {
    $(id).addEventListener('change', () => {
      const raw = $(id).value.trim();
      const v = Number(raw);
      const max = hi();
      if (!/^\d+$/.test(raw) || !Number.isSafeInteger(v) || v < lo || v > max) {
        showError(`${key} must be a whole number from ${lo} to ${max}`);
        if (S.server) syncControls(S.server);
        return;
      }
      send({ cmd: 'set', [key]: v });
    });
  }
  integerInput('robots', 'robots', 1, () => (S.hello ? S.hello.caps.max_robots : 20000));
  integerInput('seed', 'seed', 0, () => Number.MAX_SAFE_INTEGER);

  $('scenario').addEventListener('change', () => {
    const name = $('scenario').value;
    const builtin = S.hello && S.hello.scenarios.includes(name);
    if (builtin) send({ cmd: 'scenario', name });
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
    reader.onload = () => send({ cmd: 'load_scenario', toml: String(reader.result) });
    reader.onerror = () => showError(`cannot read ${file.name}`);
    reader.readAsText(file);
    input.value = '';
  });

  $('show-z').addEventListener('change', () => {
    S.show.z = $('show-z').checked;
    $('z-scale').hidden = !S.show.z;
    send({ cmd: 'overlay', z: S.show.z });
    S.dirty = true;
  });
  $('show-rings').addEventListener('change', () => { S.show.rings = $('show-rings').checked; S.dirty = true; });
  $('show-vectors').addEventListener('change', () => { S.show.vectors = $('show-vectors').checked; S.dirty = true; });

  $('save-png').addEventListener('click', () => {
    draw();
    const name = `altruist-${S.server ? S.server.scenario : 'view'}-step${S.frame ? S.frame.step : 0}.png`;
    canvas.toBlob((blob) => {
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

  document.addEventListener('keydown', (e) => {
    const t = e.target;
    if (t instanceof HTMLInputElement || t instanceof HTMLSelectElement || t instanceof HTMLButtonElement) return;
    if (e.key === ' ') { e.preventDefault(); send({ cmd: S.server && S.server.playing ? 'pause' : 'play' }); }
    else if (e.key === '.' || e.key === 's') send({ cmd: 'step' });
    else if (e.key === 'f') fitView();
    else if (e.key === 'Escape') select(null);
  });

  // For tests and the console: the decoded state, and a way to select a robot.
  window.altruist = {
    state: S,
    send,
    select,
    fit: () => fitView(),
    // Where robot `id` is drawn, in viewport (CSS) pixels.
    screenOf: (id) => {
      const f = S.frame;
      if (!f || id < 0 || id >= f.n) return null;
      const [sx, sy] = toScreen(f.pos[2 * id], f.pos[2 * id + 1]);
      const rect = canvas.getBoundingClientRect();
      return { x: rect.left + sx / S.dpr, y: rect.top + sy / S.dpr };
    },
  };

  resize();
  connect();
  requestAnimationFrame(frameLoop);
})();
