// The live view's page logic: one websocket (/ws) in, four canvas plots and the panels out. Everything on the
// wire is SI (m, s, V); this file converts to um and nm for the labelled axes and read-outs only.
// window.liveView exposes counters for the headless-browser test (pointsDrawn grows while samples arrive; imageFrames
// lists the scan image frames received, imageDraws counts the image redraws).
"use strict";
const UM = 1e6, NM = 1e9, MAX_WINDOW = 10.0;
const MODES = {FEEDBACK: "FB", FEEDFORWARD_FEEDBACK: "FF+FB", FEEDFORWARD: "FF"};
const lv = window.liveView = {bucketsReceived: 0, pointsDrawn: 0, draws: 0, visiblePoints: 0, last: null,
                              gains: null, replies: [], connected: false};
const $ = (id) => document.getElementById(id);
let cols = null, undrawn = 0, redraw = false;
const rows = [];
lv.column = (name) => rows.map((r) => r[cols[name]]);   // the buckets kept (last 10 s of loop time)

const PLOTS = [
  {id: "plot-pos-x", title: "X position and reference (µm)", scale: UM, minSpan: 0.02,
   band: ["pos_min_x", "pos_max_x", "rgba(59,111,212,0.25)"],
   lines: [["pos_x", "#3b6fd4", "position"], ["ref_x", "#e08a00", "reference", [5, 4]]]},
  {id: "plot-err-x", title: "X error = reference − position (nm)", scale: NM, minSpan: 2,
   band: ["err_min_x", "err_max_x", "rgba(179,38,30,0.22)"], lines: [["err_x", "#b3261e", "error (mean)"]],
   zero: true},
  {id: "plot-pos-y", title: "Y position and reference (µm)", scale: UM, minSpan: 0.02,
   band: ["pos_min_y", "pos_max_y", "rgba(59,111,212,0.25)"],
   lines: [["pos_y", "#3b6fd4", "position"], ["ref_y", "#e08a00", "reference", [5, 4]]]},
  {id: "plot-err-y", title: "Y error = reference − position (nm)", scale: NM, minSpan: 2,
   band: ["err_min_y", "err_max_y", "rgba(179,38,30,0.22)"], lines: [["err_y", "#b3261e", "error (mean)"]],
   zero: true},
];

function connect() {
  const ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
  lv.ws = ws;
  ws.onopen = () => setConnected(true);
  ws.onclose = () => { setConnected(false); setTimeout(connect, 1000); };
  ws.onmessage = (event) => handle(JSON.parse(event.data));
}

function setConnected(up) {
  lv.connected = up;
  $("conn").textContent = up ? "connected" : "disconnected";
  $("conn").className = up ? "up" : "";
}

function handle(m) {
  if (m.type === "hello") {
    $("ns").textContent = m.ns;
    rows.length = 0;
    addSamples(m.samples);
    showTopics(m.topics);
    if (m.gains) showGains(m.gains);
  } else if (m.type === "update") {
    addSamples(m.samples);
    showTopics(m.topics);
  } else if (m.type === "gains") {
    showGains(m.gains);
  } else if (m.type === "reply") {
    lv.replies.push(m);
    const box = m.request === "set_gains" ? $("gains-msg") : $("command-msg");
    showMessage(box, m.ok, m.message);
    if (m.request === "set_gains" && lv.gains) showGains(lv.gains, true);
  }
}

function addSamples(s) {
  if (!s || !s.rows || !s.rows.length) return;
  cols = {};
  s.columns.forEach((c, i) => { cols[c] = i; });
  const t = cols.t;
  if (rows.length && s.rows[0][t] < rows[rows.length - 1][t]) rows.length = 0;   // the stack restarted
  for (const r of s.rows) rows.push(r);
  lv.bucketsReceived += s.rows.length;
  undrawn += s.rows.length;
  const end = rows[rows.length - 1][t];
  let cut = 0;
  while (cut < rows.length && rows[cut][t] < end - MAX_WINDOW) cut++;
  if (cut) rows.splice(0, cut);
  const last = rows[rows.length - 1];
  lv.last = Object.fromEntries(Object.entries(cols).map(([name, i]) => [name, last[i]]));
}

// ---- plots ----
function niceStep(span, count) {
  const raw = span / count, p = Math.pow(10, Math.floor(Math.log10(raw)));
  return [1, 2, 5, 10].map((k) => k * p).find((s) => s >= raw);
}

function fmt(v, step) {
  const d = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
  return v.toFixed(Math.min(d, 6));
}

function drawPlot(spec, visible, t0, t1) {
  const canvas = $(spec.id), dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (canvas.width !== Math.round(w * dpr)) { canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr); }
  const g = canvas.getContext("2d");
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, w, h);
  const L = 62, R = 10, T = 20, B = 22, pw = w - L - R, ph = h - T - B;
  const val = (r, name) => { const v = r[cols[name]]; return v === null ? NaN : v * spec.scale; };
  let lo = Infinity, hi = -Infinity;
  for (const r of visible) {
    for (const name of [spec.band[0], spec.band[1], ...spec.lines.map((l) => l[0])]) {
      const v = val(r, name);
      if (isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    }
  }
  if (spec.zero && isFinite(lo)) { lo = Math.min(lo, 0); hi = Math.max(hi, 0); }
  if (!isFinite(lo)) { lo = 0; hi = 1; }
  if (hi - lo < spec.minSpan) { const c = (hi + lo) / 2; lo = c - spec.minSpan / 2; hi = c + spec.minSpan / 2; }
  const pad = 0.08 * (hi - lo);
  lo -= pad; hi += pad;
  const X = (t) => L + (t - t0) / (t1 - t0) * pw, Y = (v) => T + (hi - v) / (hi - lo) * ph;
  g.font = "11px sans-serif"; g.fillStyle = "#1d2430"; g.strokeStyle = "#e3e6ec"; g.lineWidth = 1;
  const ys = niceStep(hi - lo, 5);
  g.textAlign = "right"; g.textBaseline = "middle";
  for (let v = Math.ceil(lo / ys) * ys; v <= hi; v += ys) {
    g.beginPath(); g.moveTo(L, Y(v)); g.lineTo(L + pw, Y(v)); g.stroke();
    g.fillText(fmt(v, ys), L - 4, Y(v));
  }
  const xs = niceStep(t1 - t0, 6);
  g.textAlign = "center"; g.textBaseline = "top";
  for (let t = Math.ceil(t0 / xs) * xs; t <= t1; t += xs) {
    g.beginPath(); g.moveTo(X(t), T); g.lineTo(X(t), T + ph); g.stroke();
    g.fillText(fmt(t, xs), X(t), T + ph + 4);
  }
  g.textAlign = "left"; g.fillText("loop time (s)", 4, T + ph + 4);
  g.strokeStyle = "#99a"; g.strokeRect(L, T, pw, ph);
  g.textAlign = "left"; g.textBaseline = "alphabetic"; g.font = "bold 12px sans-serif";
  g.fillText(spec.title, L, T - 6);
  g.save();
  g.beginPath(); g.rect(L, T, pw, ph); g.clip();
  drawBand(g, visible, X, Y, (r) => val(r, spec.band[0]), (r) => val(r, spec.band[1]), spec.band[2]);
  for (const [name, colour, , dash] of spec.lines) {
    g.strokeStyle = colour; g.lineWidth = 1.5; g.setLineDash(dash || []); g.beginPath();
    let pen = false;
    for (const r of visible) {
      const v = val(r, name);
      if (!isFinite(v)) { pen = false; continue; }
      if (pen) g.lineTo(X(r[cols.t]), Y(v)); else g.moveTo(X(r[cols.t]), Y(v));
      pen = true;
    }
    g.stroke();
  }
  g.setLineDash([]);
  g.restore();
  g.font = "11px sans-serif"; g.textAlign = "right";
  let x = L + pw - 4;
  const legend = [...spec.lines].reverse().map(([, c, label]) => [c, label]);
  legend.push([spec.band[2], "full-rate min/max"]);
  for (const [colour, label] of legend) {
    g.fillStyle = "#1d2430"; g.fillText(label, x, T - 6);
    x -= g.measureText(label).width + 4;
    g.fillStyle = colour; g.fillRect(x - 14, T - 12, 14, 6);
    x -= 24;
  }
}

function drawBand(g, visible, X, Y, low, high, colour) {
  g.fillStyle = colour;
  let run = [];
  const flush = () => {
    if (run.length) {
      g.beginPath();
      run.forEach((r, i) => (i ? g.lineTo : g.moveTo).call(g, X(r[cols.t]), Y(high(r))));
      for (let i = run.length - 1; i >= 0; i--) g.lineTo(X(run[i][cols.t]), Y(low(run[i])));
      g.closePath(); g.fill();
      // a band one pixel thin still shows: outline it too
      g.strokeStyle = colour; g.lineWidth = 1; g.stroke();
    }
    run = [];
  };
  for (const r of visible) { if (isFinite(low(r)) && isFinite(high(r))) run.push(r); else flush(); }
  flush();
}

function draw() {
  drawImage();
  if (!cols || !rows.length || (!undrawn && !redraw)) return;
  const span = Number($("window").value), t1 = rows[rows.length - 1][cols.t], t0 = t1 - span;
  let first = rows.length - 1;
  while (first > 0 && rows[first - 1][cols.t] >= t0) first--;
  const visible = rows.slice(first);
  for (const spec of PLOTS) drawPlot(spec, visible, t0, t1);
  lv.visiblePoints = visible.length;
  lv.pointsDrawn += undrawn;
  lv.draws += 1;
  undrawn = 0;
  redraw = false;
}

// ---- panels ----
const num = (v, scale, digits) => (v === null || v === undefined ? "—" : (v * scale).toFixed(digits));

function showMessage(box, ok, text) {
  box.textContent = text;
  box.className = "msg " + (ok ? "ok" : "bad");
}

function showTopics(topics) {
  if (!topics) return;
  const s = topics.state;
  if (s) {
    ["x", "y"].forEach((a, i) => {
      $("pos-" + a).textContent = num(s.position[i], UM, 4);
      $("ref-" + a).textContent = num(s.reference[i], UM, 4);
      $("err-" + a).textContent = num(s.error[i], NM, 2);
      $("cmd-" + a).textContent = num(s.command[i], 1, 3) + (s.saturated[i] ? " SAT" : "");
      $("mode-" + a).textContent = MODES[s.mode[i]] || s.mode[i];
    });
    $("faults").textContent = s.faults.length ? s.faults.join(", ") : "none";
    $("faults").className = s.faults.length ? "bad" : "ok";
    $("loop").textContent = `sample ${s.sample_index}, loop time ${s.t.toFixed(3)} s, missed deadlines ` +
      `${s.missed_deadlines}, lost samples ${s.lost_samples}`;
    lv.state = s;
  }
  if (topics.aux) showAux(topics.aux);
  if (s && lv.aux) {
    lv.aux.names.forEach((name, j) => {
      const k = (s.aux_names || []).indexOf(name);
      $("aux-value-" + j).textContent = k < 0 ? "—" : auxText(s.aux[k]);
    });
  }
  if (topics.goal) lv.goal = topics.goal;
  if (topics.status) {
    lv.status = topics.status;
    noteImageGoalEnds();
  }
  if (topics.feedback) lv.feedback = topics.feedback;
  if (topics.result) lv.result = topics.result;
  showGoal();
  for (const part of IMAGE_PARTS) if (topics["image_" + part]) addImage(topics["image_" + part]);
}

// The auxiliary inputs (names and units from the sample blocks): a plot and a read-out row each.
const AUX_COLOURS = ["#2a7d3b", "#7b3fb3", "#b36b00", "#1f7f8c"];
const auxText = (v) => (v === null || v === undefined ? "—" : Number(v).toPrecision(6));

function showAux(aux) {
  if (lv.aux && JSON.stringify(lv.aux) === JSON.stringify(aux)) return;
  for (let i = PLOTS.length - 1; i >= 0; i--) if (PLOTS[i].aux !== undefined) PLOTS.splice(i, 1);
  document.querySelectorAll("canvas.aux").forEach((c) => c.remove());
  const table = $("aux");
  table.textContent = "";
  aux.names.forEach((name, j) => {
    const unit = aux.units[j] || "1", colour = AUX_COLOURS[j % AUX_COLOURS.length];
    const canvas = document.createElement("canvas");
    canvas.id = "plot-aux-" + j;
    canvas.className = "aux";
    document.querySelector(".plots").appendChild(canvas);
    PLOTS.push({id: canvas.id, aux: j, title: `${name} (${unit})`, scale: 1, minSpan: 1e-9,
                band: [`aux_min_${j}`, `aux_max_${j}`, colour + "40"], lines: [[`aux_${j}`, colour, name]]});
    const row = table.insertRow();
    row.insertCell().textContent = name;
    const value = row.insertCell();
    value.className = "num";
    value.id = "aux-value-" + j;
    value.textContent = "—";
    row.insertCell().textContent = unit;
  });
  $("aux-section").hidden = aux.names.length === 0;
  lv.aux = aux;
  redraw = true;
}

function describeGoal(g) {
  const um = (v) => (v * UM).toFixed(3) + " µm";
  let text = `${g.type} ${g.axes} ${MODES[g.mode] || g.mode}`;
  if (g.type === "STEP") text += ` to (${um(g.target[0])}, ${um(g.target[1])})`;
  else if (g.type === "STAIRCASE") text += ` ${g.step_count} × ${(g.step_height * NM).toFixed(1)} nm`;
  else if (g.type === "RASTER") {
    text += ` ${g.raster_lines} lines at ${g.raster_line_rate} Hz, ${g.raster_fast_axis} fast, ` +
      `${(g.raster_size[0] * UM).toFixed(2)} × ${(g.raster_size[1] * UM).toFixed(2)} µm from ` +
      `(${(g.raster_origin[0] * UM).toFixed(2)}, ${(g.raster_origin[1] * UM).toFixed(2)}) µm`;
  } else if (g.type === "PATH") text += ` ${g.path_samples} path points`;
  else {
    text += ` ${g.type === "CIRCLE" ? "radius" : "amplitude"} ${um(g.amplitude)}`;
    text += g.speed > 0 ? `, ${(g.speed * UM).toFixed(1)} µm/s` : `, ${g.frequency} Hz`;
    text += `, ${g.cycles || "default"} cycles`;
  }
  if (g.image_input) text += `; image of ${g.image_input}, ${g.image_pixels[0]} × ${g.image_pixels[1]} pixels`;
  return text + (g.label ? ` — ${g.label}` : "");
}

function showGoal() {
  const active = (lv.status || []).filter((s) => s.state === "ACTIVE" || s.state === "PENDING");
  const g = lv.goal;
  if (active.length && g && active.some((s) => s.id === g.id)) {
    $("goal").textContent = `${active.find((s) => s.id === g.id).state}: ${describeGoal(g)}`;
  } else {
    $("goal").textContent = "idle" + (g ? ` (last: ${describeGoal(g)})` : "");
  }
  const f = lv.feedback, running = f && active.some((s) => s.id === f.id);
  $("progress").style.width = running ? (100 * f.progress).toFixed(1) + "%" : "0";
  const metrics = running ? f : lv.result;
  let html = "";
  if (metrics) {
    html = `<tr><th>${running ? "running, " + f.elapsed.toFixed(3) + " s" : "last result"}</th><th>X</th><th>Y</th></tr>`;
    html += `<tr><td>max |error| (nm)</td><td class="num">${num(metrics.mte[0], NM, 2)}</td>` +
            `<td class="num">${num(metrics.mte[1], NM, 2)}</td></tr>`;
    html += `<tr><td>rms error (nm)</td><td class="num">${num(metrics.rmste[0], NM, 2)}</td>` +
            `<td class="num">${num(metrics.rmste[1], NM, 2)}</td></tr>`;
  }
  $("metrics").innerHTML = html;
  const r = lv.result;
  $("result").textContent = r ? `last result ${r.state} ${r.code}${r.reason ? ": " + r.reason : ""}` +
    (r.max_contour ? `, contour error max ${num(r.max_contour, NM, 2)} nm, rms ${num(r.rms_contour, NM, 2)} nm` : "") : "";
}

// ---- scan image ----
// The latest frame of each part (trace, retrace) of the image a scan goal builds: 8-bit codes from the server
// (0 = no sample fell in the pixel, 1..255 = lo..hi linearly), row 0 = the lowest y. Drawn with viridis (a perceptual
// map: dark purple = lo, yellow = hi); empty pixels as a grey checker, a colour viridis never takes, not as lo.
const IMAGE_PARTS = ["trace", "retrace"], IMAGE_FRAMES_KEPT = 2000, EMPTY_CODE = 0, TOP_CODE = 255;
const VIRIDIS = [[68, 1, 84], [72, 40, 120], [62, 73, 137], [49, 104, 142], [38, 130, 142], [31, 158, 137],
                 [53, 183, 121], [110, 206, 88], [253, 231, 37]];   // at 0, 1/8, .. 1
const CHECKER = ["#b9bec7", "#eceef2"], CHECKER_PX = 4;
const imageCodes = {};   // part -> Uint8Array of the latest frame's codes
let imagePart = "trace", imageDirty = false, drawnCodes = null;
lv.images = {};          // part -> the latest frame's description (everything but its codes)
lv.imageFrames = [];     // every frame received: part, goal_id, filled, complete, size, goal state on arrival
lv.imageDraws = 0;
lv.imageDrawn = null;    // the frame on the canvas: {part, goal_id, filled, complete, shown_width, shown_height}
lv.imageLayout = null;   // where its pixels are on the canvas (CSS px): x, y, w, h

function viridis(u) {
  const f = Math.min(Math.max(u, 0), 1) * (VIRIDIS.length - 1), i = Math.min(Math.floor(f), VIRIDIS.length - 2);
  const a = VIRIDIS[i], b = VIRIDIS[i + 1], w = f - i;
  return a.map((v, k) => Math.round(v + (b[k] - v) * w));
}
const CODE_COLOURS = Array.from({length: TOP_CODE + 1}, (_, c) => viridis((c - 1) / (TOP_CODE - 1)));

// The value the page shows for each pixel of a part's latest frame (null: no sample), row 0 = the lowest y.
lv.imageValues = (part) => {
  const f = lv.images[part], codes = imageCodes[part];
  if (!f || !codes) return null;
  return Array.from(codes, (c) => (c === EMPTY_CODE || f.lo === null ? null :
    f.hi > f.lo ? f.lo + (c - 1) * (f.hi - f.lo) / (TOP_CODE - 1) : f.lo));
};
lv.imageDrawnCodes = () => drawnCodes;   // the codes of the frame on the canvas
// The canvas colour at the centre of each image pixel [column, row] of the frame on the canvas (row 0 at the bottom).
lv.imageCanvasColours = (pixels) => {
  const d = lv.imageDrawn, l = lv.imageLayout, dpr = window.devicePixelRatio || 1;
  const g = $("image-canvas").getContext("2d");
  return pixels.map(([c, r]) => {
    const x = l.x + (c + 0.5) * l.w / d.shown_width, y = l.y + (d.shown_height - 1 - r + 0.5) * l.h / d.shown_height;
    return Array.from(g.getImageData(Math.floor(x * dpr), Math.floor(y * dpr), 1, 1).data.slice(0, 3));
  });
};

function addImage(frame) {
  const bytes = atob(frame.codes), codes = new Uint8Array(bytes.length);
  for (let i = 0; i < bytes.length; i++) codes[i] = bytes.charCodeAt(i);
  if (codes.length !== frame.shown_width * frame.shown_height) return;   // not a whole frame: keep the last one
  const meta = Object.assign({}, frame);
  delete meta.codes;
  const status = (lv.status || []).find((s) => s.id === frame.goal_id);
  meta.goal_state = status ? status.state : null;
  if (status && GOAL_ENDS.includes(status.state)) meta.goal_ended = status.state;
  lv.images[frame.part] = meta;
  imageCodes[frame.part] = codes;
  lv.imageFrames.push({part: meta.part, goal_id: meta.goal_id, filled: meta.filled, complete: meta.complete,
                       width: meta.width, height: meta.height, pixel_size: meta.pixel_size, origin: meta.origin,
                       goal_state: meta.goal_state, stamp: meta.stamp});
  if (lv.imageFrames.length > IMAGE_FRAMES_KEPT) lv.imageFrames.shift();
  $("image-section").hidden = false;
  if (frame.part === imagePart) imageDirty = true;
}

function drawImage() {
  if (!imageDirty) return;
  imageDirty = false;
  const f = lv.images[imagePart], codes = imageCodes[imagePart];
  const canvas = $("image-canvas"), dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (!w || !h) return;
  if (canvas.width !== Math.round(w * dpr)) { canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr); }
  const g = canvas.getContext("2d");
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, w, h);
  showImageInfo(f);
  if (!f) { lv.imageDrawn = null; lv.imageLayout = null; return; }
  // the image keeps its physical aspect ratio (pixels may be oblong) inside the room the axes leave
  const L = 50, R = 92, T = 22, B = 36, room_w = w - L - R, room_h = h - T - B;
  const ex = f.shown_width * f.shown_pixel_size[0] * UM, ey = f.shown_height * f.shown_pixel_size[1] * UM;
  const s = Math.min(room_w / ex, room_h / ey), dw = ex * s, dh = ey * s, x0 = L, y0 = T;
  const ox = f.origin[0] * UM, oy = f.origin[1] * UM;
  // empty pixels: the checker shows through the transparent ones
  for (let y = 0; y < dh; y += CHECKER_PX) {
    for (let x = 0; x < dw; x += CHECKER_PX) {
      g.fillStyle = CHECKER[((x + y) / CHECKER_PX) % 2];
      g.fillRect(x0 + x, y0 + y, Math.min(CHECKER_PX, dw - x), Math.min(CHECKER_PX, dh - y));
    }
  }
  const pixels = new ImageData(f.shown_width, f.shown_height);
  for (let r = 0; r < f.shown_height; r++) {
    const out = (f.shown_height - 1 - r) * f.shown_width;   // row 0 (lowest y) at the bottom
    for (let c = 0; c < f.shown_width; c++) {
      const code = codes[r * f.shown_width + c], o = 4 * (out + c);
      if (code === EMPTY_CODE) continue;   // transparent
      const rgb = CODE_COLOURS[code];
      pixels.data[o] = rgb[0]; pixels.data[o + 1] = rgb[1]; pixels.data[o + 2] = rgb[2]; pixels.data[o + 3] = 255;
    }
  }
  const sprite = document.createElement("canvas");
  sprite.width = f.shown_width; sprite.height = f.shown_height;
  sprite.getContext("2d").putImageData(pixels, 0, 0);
  g.imageSmoothingEnabled = false;   // one block per pixel, no blur into the empty ones
  g.drawImage(sprite, x0, y0, dw, dh);
  g.strokeStyle = "#99a"; g.lineWidth = 1; g.strokeRect(x0, y0, dw, dh);
  // axes in um from the origin and the pixel size
  g.font = "11px sans-serif"; g.fillStyle = "#1d2430"; g.strokeStyle = "#1d2430";
  const xs = niceStep(ex, 5), ys = niceStep(ey, 5);
  g.textAlign = "center"; g.textBaseline = "top";
  for (let v = Math.ceil(ox / xs - 1e-9) * xs; v <= ox + ex + 1e-9 * xs; v += xs) {
    const x = x0 + (v - ox) / ex * dw;
    g.beginPath(); g.moveTo(x, y0 + dh); g.lineTo(x, y0 + dh + 4); g.stroke();
    g.fillText(fmt(v, xs), x, y0 + dh + 5);
  }
  g.fillText("x (µm)", x0 + dw / 2, y0 + dh + 20);
  g.textAlign = "right"; g.textBaseline = "middle";
  for (let v = Math.ceil(oy / ys - 1e-9) * ys; v <= oy + ey + 1e-9 * ys; v += ys) {
    const y = y0 + dh - (v - oy) / ey * dh;
    g.beginPath(); g.moveTo(x0 - 4, y); g.lineTo(x0, y); g.stroke();
    g.fillText(fmt(v, ys), x0 - 6, y);
  }
  g.save(); g.translate(12, y0 + dh / 2); g.rotate(-Math.PI / 2);
  g.textAlign = "center"; g.fillText("y (µm)", 0, 0); g.restore();
  g.textAlign = "left"; g.textBaseline = "alphabetic"; g.font = "bold 12px sans-serif";
  g.fillText(`${f.input_name} (${f.input_unit || "1"}), ${f.part}`, x0, T - 9);
  drawColourBar(g, f, x0 + dw + 12, y0, dh);
  lv.imageLayout = {x: x0, y: y0, w: dw, h: dh};
  lv.imageDrawn = {part: f.part, goal_id: f.goal_id, filled: f.filled, complete: f.complete,
                   shown_width: f.shown_width, shown_height: f.shown_height};
  drawnCodes = codes;
  lv.imageDraws += 1;
}

// The value range of the frame as a bar of the colour map beside the image, labelled in the input's unit (its ends:
// the frame's min and max), and the key of the empty pixels below it.
function drawColourBar(g, f, x, y, dh) {
  const bw = 12, unit = f.input_unit || "1", short = (v) => String(Number(v.toPrecision(4)));
  for (let j = 0; j < dh; j++) {
    const rgb = viridis(1 - j / Math.max(dh - 1, 1));
    g.fillStyle = `rgb(${rgb[0]},${rgb[1]},${rgb[2]})`;
    g.fillRect(x, y + j, bw, 1);
  }
  g.strokeStyle = "#99a"; g.strokeRect(x, y, bw, dh);
  g.font = "11px sans-serif"; g.fillStyle = "#1d2430"; g.textAlign = "left"; g.textBaseline = "middle";
  if (f.lo === null) {
    g.fillText("no value", x + bw + 4, y + dh / 2);
  } else if (f.hi > f.lo) {
    const step = niceStep(f.hi - f.lo, 6), at = (v) => y + (f.hi - v) / (f.hi - f.lo) * (dh - 1);
    for (let v = Math.ceil(f.lo / step - 1e-9) * step; v <= f.hi + 1e-9 * step; v += step) {
      g.fillRect(x + bw, at(v), 4, 1);
      if (at(v) > y + 10 && at(v) < y + dh - 10) g.fillText(fmt(v, step), x + bw + 6, at(v));
    }
    g.font = "bold 11px sans-serif";
    g.fillText(`${short(f.hi)} ${unit}`, x - 2, y - 9);
    g.fillText(`${short(f.lo)} ${unit}`, x - 2, y + dh + 10);
  } else {
    g.fillText(`${short(f.lo)} ${unit}`, x + bw + 6, y + dh / 2);
  }
  const ky = y + dh + 22;
  for (let k = 0; k < 4; k++) {
    g.fillStyle = CHECKER[(k % 2) ^ (k >> 1)];
    g.fillRect(x + 5 * (k % 2), ky + 5 * (k >> 1), 5, 5);
  }
  g.strokeStyle = "#99a"; g.strokeRect(x, ky, 10, 10);
  g.font = "11px sans-serif"; g.fillStyle = "#1d2430"; g.fillText("no sample", x + 14, ky + 5);
}

// A frame that is not complete when its goal was stopped, replaced or aborted stays so: the panel says so instead of
// "building". (A goal that succeeded sends its complete frame, which may follow the status.) The goal's end state is
// kept once seen: actionlib drops old goals from its status.
const GOAL_ENDS = ["PREEMPTED", "ABORTED", "REJECTED", "RECALLED"];
function noteImageGoalEnds() {
  let changed = false;
  for (const f of Object.values(lv.images)) {
    const s = (lv.status || []).find((e) => e.id === f.goal_id);
    if (!f.goal_ended && s && GOAL_ENDS.includes(s.state)) { f.goal_ended = s.state; changed = true; }
  }
  if (changed) showImageInfo(lv.images[imagePart]);
}

function showImageInfo(f) {
  const tag = $("image-state");
  if (!f) {
    tag.textContent = "";
    tag.className = "tag";
    $("image-info").textContent = "no image of this part yet";
    return;
  }
  const state = f.complete ? "complete" : f.goal_ended ? "incomplete: goal " + f.goal_ended : "building";
  tag.textContent = state;
  tag.className = "tag " + (f.complete ? "complete" : f.goal_ended ? "incomplete" : "building");
  const nm = (v) => (v * NM).toFixed(1);
  let text = `${f.input_name} (${f.input_unit || "1"}): ${(100 * f.filled).toFixed(1)} % of ` +
    `${f.width} × ${f.height} pixels filled; pixel ` +
    `${nm(f.pixel_size[0])} × ${nm(f.pixel_size[1])} nm; binned by ${f.binning}`;
  if (f.reduction > 1) text += `; shown averaged over ${f.reduction} × ${f.reduction} pixels`;
  if (f.lo !== null) text += `; range ${Number(f.lo.toPrecision(5))} .. ${Number(f.hi.toPrecision(5))} ${f.input_unit}`;
  $("image-info").textContent = text + `; goal ${f.goal_id}`;
}

for (const el of document.querySelectorAll("input[name=image-part]")) {
  el.addEventListener("change", () => { if (el.checked) { imagePart = el.value; imageDirty = true; drawImage(); } });
}

// ---- gains ----
function showGains(gains, force) {
  lv.gains = gains;
  const table = $("gains");
  if (!table.rows.length) {
    const keys = gains.descriptions.filter((d) => d.name.startsWith("x_")).map((d) => d.name.slice(2));
    let html = "<tr><th>gain</th><th>X</th><th>Y</th><th>unit</th></tr>";
    for (const key of keys) {
      const d = gains.descriptions.find((e) => e.name === "x_" + key);
      const unit = d.description.includes(",") ? d.description.split(",").pop().trim() : "";
      html += `<tr><td>${key}</td>${["x", "y"].map((a) => `<td>${gainInput(a + "_" + key, d)}</td>`).join("")}` +
              `<td class="hint">${unit}</td></tr>`;
    }
    table.innerHTML = html;
    for (const el of table.querySelectorAll("[data-gain]")) {
      el.addEventListener("input", () => el.classList.add("edited"));
      el.addEventListener("change", () => el.classList.add("edited"));
    }
  }
  for (const el of table.querySelectorAll("[data-gain]")) {
    if (force || !el.classList.contains("edited")) {
      const v = gains.config[el.dataset.gain];
      el.value = v === null || v === undefined ? "" : gainText(v);
      el.classList.remove("edited", "invalid");
    }
  }
}

// 6 significant digits (what the controller's log prints); only edited inputs are sent, so this rounds nothing
function gainText(v) {
  return Math.abs(v) >= 1e5 ? v.toPrecision(6).replace(/\.?0+e/, "e") : String(Number(v.toPrecision(6)));
}

function gainInput(name, d) {
  if (d.choices && d.choices.length) {   // an enum (anti_windup): its named values
    return `<select data-gain="${name}" id="gain-${name}" title="${d.description}">` +
      d.choices.map((c) => `<option value="${c.value}">${c.name}</option>`).join("") + "</select>";
  }
  return `<input data-gain="${name}" id="gain-${name}" title="${d.description}">`;
}

// The same checks as the server's check_gain_changes: a finite number inside the description's range.
function checkGain(d, text) {
  const t = String(text).trim(), v = Number(t);
  if (t === "" || Number.isNaN(v)) return `${d.name}: '${text}' is not a number`;
  if (!Number.isFinite(v) || v < d.min || v > d.max) return `${d.name} ${t} is not a finite value in [${d.min}, ${d.max}]`;
  if (d.type === "int" && !Number.isInteger(v)) return `${d.name} must be an integer, got ${t}`;
  return null;
}

function applyGains() {
  if (!lv.gains) return;
  const changes = {}, problems = [];
  for (const el of $("gains").querySelectorAll("[data-gain].edited")) {
    const d = lv.gains.descriptions.find((e) => e.name === el.dataset.gain);
    const problem = checkGain(d, el.value);
    el.classList.toggle("invalid", !!problem);
    if (problem) problems.push(problem); else changes[d.name] = el.value.trim();
  }
  if (problems.length) return showMessage($("gains-msg"), false, "REFUSED: " + problems.join("; ") + "; nothing was sent");
  if (!Object.keys(changes).length) return showMessage($("gains-msg"), false, "no gain was changed");
  showMessage($("gains-msg"), true, "sending " + Object.keys(changes).join(", ") + " …");
  send({type: "set_gains", changes});
}

function send(request) {
  if (lv.ws && lv.ws.readyState === WebSocket.OPEN) lv.ws.send(JSON.stringify(request));
  else showMessage($("command-msg"), false, "not connected to the live view server");
}

$("stop").onclick = () => send({type: "stop"});
$("reset").onclick = () => send({type: "reset_fault"});
$("apply-gains").onclick = applyGains;
$("revert-gains").onclick = () => { if (lv.gains) showGains(lv.gains, true); $("gains-msg").textContent = ""; };
$("window").onchange = () => { redraw = true; draw(); };
window.addEventListener("resize", () => { redraw = true; imageDirty = true; draw(); });
setInterval(draw, 50);   // a timer, not requestAnimationFrame: it also runs in a headless browser
connect();
