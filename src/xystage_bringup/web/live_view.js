// The live view's page logic: one websocket (/ws) in, four canvas plots and the panels out. Everything on the
// wire is SI (m, s, V); this file converts to um and nm for the labelled axes and read-outs only.
// window.liveView exposes counters for the headless-browser test (pointsDrawn grows while samples arrive).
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
  if (topics.status) lv.status = topics.status;
  if (topics.feedback) lv.feedback = topics.feedback;
  if (topics.result) lv.result = topics.result;
  showGoal();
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
  else {
    text += ` ${g.type === "CIRCLE" ? "radius" : "amplitude"} ${um(g.amplitude)}`;
    text += g.speed > 0 ? `, ${(g.speed * UM).toFixed(1)} µm/s` : `, ${g.frequency} Hz`;
    text += `, ${g.cycles || "default"} cycles`;
  }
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
window.addEventListener("resize", () => { redraw = true; draw(); });
setInterval(draw, 50);   // a timer, not requestAnimationFrame: it also runs in a headless browser
connect();
