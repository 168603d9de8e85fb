// Task control: start a carry (POST /api/tasks), cancel it (POST /api/tasks/{id}/cancel),
// run an experiment (POST /api/experiments); the current task with its phase timeline;
// the task history (GET /api/tasks); an experiment's Table I beside the paper's figures
// with a box plot per column (GET /api/experiments/{id}).
import { getJson, postJson } from "./api.js";

// Phase colours by the phase's kind and place in GET /api/schema (the server's names, from
// core): a renamed or added phase gets a colour without an edit here.
const PALETTE = {
  nominal: ["#5a6472", "#2f6fb3", "#2c9aa0", "#8a7a2e", "#c9912a", "#3fb950", "#b0679b", "#6b8fb3", "#2a7a3a"],
  recovery: ["#d2692a", "#7a5cc2", "#c2a05c"],
  stop: ["#b34a4a", "#f85149"],
};
const PHASE_COLOURS = {};
export function setPhaseSchema(schema) {
  const seen = { nominal: 0, recovery: 0, stop: 0 };
  for (const p of schema.carry_phases) {
    const colours = PALETTE[p.kind] || PALETTE.nominal;
    PHASE_COLOURS[p.name] = colours[seen[p.kind]++ % colours.length];
  }
}
const colourOf = (phase) => PHASE_COLOURS[phase] || "#56606c";
const FINISHED = new Set(["succeeded", "failed", "canceled"]);

function fmt(v, digits = 1) { return typeof v === "number" && isFinite(v) ? v.toFixed(digits) : "–"; }
function parcoursName(request) {
  if (!request) return "–";
  const p = request.parcours;
  return typeof p === "string" ? p : (p && p.name) || "inline";
}

export class TaskPanel {
  constructor(els, { onParcours, onSelect = () => {} }) {
    this.els = els;
    this.onParcours = onParcours;  // (parcours object) when the shown parcours changes
    this.onSelect = onSelect;      // (task) when the user picks a task in the list
    this.current = null;           // the task record shown
    this.phases = [];              // [{phase, start, end}] of the current task
    // Where the phase times come from: "wall" (task events), "live" (telemetry, robot
    // time) or "robot" (the finished task's result).
    this.phaseClock = "wall";
    this.parcoursCache = new Map();
    this.shownParcours = null;
    this.historyTimer = null;
    this.experiment = null;
    this.experimentTimer = null;
    this.phaseChanges = 0;         // phase changes seen (the browser test reads it)

    els.carryForm.addEventListener("submit", (e) => { e.preventDefault(); this.startCarry(); });
    els.cancel.addEventListener("click", () => this.cancel());
    els.expForm.addEventListener("submit", (e) => { e.preventDefault(); this.startExperiment(); });
    els.carryParcours.addEventListener("change", () => { if (!this.liveTask) this.showParcours(els.carryParcours.value); });
    els.history.addEventListener("click", (e) => {
      const row = e.target.closest("tr[data-id]");
      if (row) this.select(Number(row.dataset.id), true);
    });
    els.t1Id.addEventListener("change", () => { const id = Number(els.t1Id.value); if (id > 0) this.watchExperiment(id); });
  }

  async init() {
    const { parcours } = await getJson("/api/parcours");
    for (const select of [this.els.carryParcours, this.els.expParcours]) {
      const keep = select.value;
      select.innerHTML = "";
      for (const p of parcours) {
        const o = document.createElement("option");
        o.value = p.name; o.textContent = p.name; o.title = p.description || "";
        select.appendChild(o);
      }
      if (keep && parcours.some((p) => p.name === keep)) select.value = keep;
    }
    if (!this.shownParcours && parcours.length) await this.showParcours(this.els.carryParcours.value);
    await this.refreshHistory();
  }

  async loadParcours(ref) {
    if (ref && typeof ref === "object") return ref;
    if (!this.parcoursCache.has(ref)) this.parcoursCache.set(ref, await getJson(`/api/parcours/${encodeURIComponent(ref)}`));
    return this.parcoursCache.get(ref);
  }

  async showParcours(ref) {
    const key = typeof ref === "string" ? ref : JSON.stringify(ref);
    if (key === this.shownParcours) return;
    this.shownParcours = key;
    try { this.onParcours(await this.loadParcours(ref)); } catch (e) { this.message("carry", `parcours: ${e.message}`, true); }
  }

  message(which, text, error = false) {
    const el = which === "carry" ? this.els.carryMsg : this.els.expMsg;
    el.textContent = text;
    el.classList.toggle("error", error);
  }

  async startCarry() {
    const f = new FormData(this.els.carryForm);
    const body = { type: "carry", parcours: f.get("parcours"), seed: Number(f.get("seed")), pace: f.get("pace") };
    this.els.start.disabled = true;
    try {
      const task = await postJson("/api/tasks", body);
      this.message("carry", `task ${task.id} queued (${body.pace})`);
      this.setCurrent(task);
      this.scheduleHistory();
    } catch (e) {
      // A problem's detail does not repeat its field (the full JSON path of the bad value).
      this.message("carry", e.problem && e.problem.field ? `${e.problem.field}: ${e.message}` : `could not start: ${e.message}`, true);
    } finally {
      this.els.start.disabled = false;
    }
  }

  async cancel() {
    if (!this.current) return;
    const id = this.current.id;
    this.els.cancel.disabled = true;
    try {
      const task = await postJson(`/api/tasks/${id}/cancel`);
      this.message("carry", task.state === "canceled" ? `task ${id} canceled` : `task ${id}: stopping safely…`);
      this.applyTask(task);
    } catch (e) {
      this.message("carry", `cancel: ${e.message}`, true);
    }
    this.scheduleHistory();
  }

  async startExperiment() {
    const f = new FormData(this.els.expForm);
    const body = { parcours: f.get("parcours"), trials: Number(f.get("trials")), seed: Number(f.get("seed")) };
    this.els.expStart.disabled = true;
    try {
      const e = await postJson("/api/experiments", body);
      this.message("exp", `experiment ${e.id}: ${e.total} trials queued`);
      this.watchExperiment(e.id);
      this.scheduleHistory();
    } catch (e) {
      this.message("exp", e.message, true);
    } finally {
      this.els.expStart.disabled = false;
    }
  }

  // ---- current task and its phase timeline ----

  setCurrent(task) {
    const changed = !this.current || this.current.id !== task.id;
    this.current = task;
    if (changed) {
      this.phases = [];
      this.phaseClock = "wall";
      if (task.request && (!this.liveTask || this.liveTask === task.id)) this.showParcours(task.request.parcours);
    }
    this.applyTask(task);
  }

  // byUser: picked in the list (the finished task also opens in the replay panel).
  async select(id, byUser = false) {
    try {
      const task = await getJson(`/api/tasks/${id}`);
      this.setCurrent(task);
      if (byUser) this.onSelect(task);
    } catch (e) { this.message("carry", e.message, true); }
    for (const tr of this.els.history.querySelectorAll("tr")) tr.classList.toggle("sel", Number(tr.dataset.id) === id);
  }

  applyTask(task) {
    if (!this.current || task.id !== this.current.id) return;
    Object.assign(this.current, task);
    const t = this.current;
    if (t.result && t.result.phases && t.result.phases.length) {
      this.phases = t.result.phases.map((p) => ({ phase: p.phase, start: p.start_s, end: p.end_s }));
      this.phaseClock = "robot";
    }
    const els = this.els;
    els.curId.textContent = `#${t.id}`;
    els.curState.textContent = t.state;
    els.curState.dataset.state = t.state;
    const req = t.request || {};
    let detail = `${parcoursName(req)}, seed ${req.seed ?? "–"}, ${req.pace || ""}`;
    if (t.phase) detail = `${t.phase} · ` + detail;
    if (t.error && FINISHED.has(t.state)) detail += ` · ${t.error}`;
    if (t.result && typeof t.result.goal_time_s === "number") detail += ` · goal ${fmt(t.result.goal_time_s)} s`;
    els.curDetail.textContent = detail;
    els.curProgress.style.width = `${Math.round(100 * (t.state === "succeeded" ? 1 : t.progress || 0))}%`;
    els.cancel.disabled = FINISHED.has(t.state);
    this.drawTimeline();
  }

  // Phase from a task event (topic "task"): wall-clock stamped until the result's phases arrive.
  phaseEvent(phase) {
    if (!phase || this.phaseClock !== "wall") return;
    const now = performance.now() / 1000;
    const last = this.phases[this.phases.length - 1];
    if (last && last.phase === phase) return;
    if (last) last.end = now;
    this.phases.push({ phase, start: now, end: now });
    this.phaseChanges++;
  }

  // Phase from live telemetry (robot time): exact.
  telemetry(t) {
    if (t.idle || !t.task) { this.liveTask = null; return; }
    if (this.liveTask !== t.task) {
      this.liveTask = t.task;
      // The map shows the live robot's parcours; the panel follows the live robot unless
      // the user watches another task that is still going.
      getJson(`/api/tasks/${t.task}`).then((task) => {
        if (task.request && (!this.liveTask || this.liveTask === task.id)) this.showParcours(task.request.parcours);
        if (!this.current || (this.current.id !== t.task && FINISHED.has(this.current.state))) this.setCurrent(task);
      }).catch(() => {});
    }
    if (!this.current || this.current.id !== t.task || this.phaseClock === "robot") return;
    if (this.phaseClock === "wall") { this.phases = []; this.phaseClock = "live"; }
    const last = this.phases[this.phases.length - 1];
    if (!last || last.phase !== t.phase) {
      if (last) last.end = t.t;
      this.phases.push({ phase: t.phase, start: t.t, end: t.t });
      this.phaseChanges++;
    } else {
      last.end = t.t;
    }
    if (this.current.phase !== t.phase) this.applyTask({ id: t.task, phase: t.phase });
    else this.drawTimelineSoon();
  }

  drawTimelineSoon() {
    if (this.timelinePending) return;
    this.timelinePending = true;
    setTimeout(() => { this.timelinePending = false; this.drawTimeline(); }, 250);
  }

  drawTimeline() {
    const { timeline, timelineLegend } = this.els;
    const phases = this.phases;
    timeline.innerHTML = "";
    timelineLegend.innerHTML = "";
    if (!phases.length) return;
    const t0 = phases[0].start, t1 = Math.max(phases[phases.length - 1].end, t0 + 1e-3);
    const running = this.current && !FINISHED.has(this.current.state);
    const seen = new Map();
    for (const [i, p] of phases.entries()) {
      const d = document.createElement("div");
      d.style.flex = `${Math.max(p.end - p.start, (t1 - t0) * 0.004)} 0 0`;
      d.style.background = colourOf(p.phase);
      d.title = `${p.phase}: ${fmt(p.start - t0)}–${fmt(p.end - t0)} s${this.phaseClock === "wall" ? " (wall clock)" : ""}`;
      d.dataset.phase = p.phase;
      timeline.appendChild(d);
      seen.set(p.phase, (seen.get(p.phase) || 0) + (p.end - p.start));
      if (i === phases.length - 1 && running) d.style.opacity = "0.8";
    }
    const last = phases[phases.length - 1].phase;
    for (const [phase, dur] of seen) {
      const s = document.createElement("span");
      s.innerHTML = `<i></i>`;
      s.querySelector("i").style.background = colourOf(phase);
      s.append(`${phase} ${fmt(dur)} s`);
      if (phase === last && running) s.className = "now";
      timelineLegend.appendChild(s);
    }
  }

  // ---- history ----

  scheduleHistory() {
    if (this.historyTimer) return;
    this.historyTimer = setTimeout(() => { this.historyTimer = null; this.refreshHistory(); }, 400);
  }

  async refreshHistory() {
    let list;
    try { list = await getJson("/api/tasks?limit=100"); } catch { return; }
    this.els.histTotal.textContent = `${list.total} in all`;
    const body = this.els.history.querySelector("tbody");
    body.innerHTML = "";
    for (const t of list.tasks) {
      const tr = document.createElement("tr");
      tr.dataset.id = t.id;
      if (this.current && this.current.id === t.id) tr.className = "sel";
      const req = t.request || {};
      const goal = t.result && typeof t.result.goal_time_s === "number" ? `${fmt(t.result.goal_time_s)} s` : "–";
      const cells = [t.id, t.state, t.phase || "–", parcoursName(req) + (t.experiment ? ` (exp ${t.experiment})` : ""),
                     req.seed ?? "–", goal];
      tr.title = `${req.pace || ""} task${t.error ? ": " + t.error : ""}`;
      cells.forEach((c, i) => {
        const td = document.createElement("td");
        td.textContent = String(c);
        if (i === 1) td.className = `st-${t.state}`;
        tr.appendChild(td);
      });
      body.appendChild(tr);
    }
    if (!this.current && list.tasks.length) this.setCurrent(list.tasks[0]);
  }

  // A task event from the socket: {id, state, phase}.
  taskEvent(msg) {
    if (this.current && msg.id === this.current.id) {
      if (msg.phase) this.phaseEvent(msg.phase);
      const update = { id: msg.id, state: msg.state };
      if (msg.phase) update.phase = msg.phase;
      this.applyTask(update);
      if (FINISHED.has(msg.state)) this.select(msg.id);  // the result, with exact phase times
    }
    if (msg.state !== "running" || !msg.phase) this.scheduleHistory();
    if (this.experiment && FINISHED.has(msg.state)) this.refreshExperimentSoon();
  }

  // ---- experiments: Table I ----

  watchExperiment(id) {
    this.experiment = id;
    this.els.t1Id.value = id;
    clearInterval(this.experimentTimer);
    this.refreshExperiment();
    this.experimentTimer = setInterval(() => this.refreshExperiment(), 3000);
  }

  refreshExperimentSoon() {
    if (this.expPending) return;
    this.expPending = true;
    setTimeout(() => { this.expPending = false; this.refreshExperiment(); }, 500);
  }

  async refreshExperiment() {
    const id = this.experiment;
    let e;
    try { e = await getJson(`/api/experiments/${id}`); } catch (err) {
      this.els.t1Title.textContent = `experiment ${id}: ${err.message}`;
      clearInterval(this.experimentTimer);
      return;
    }
    if (id !== this.experiment) return;
    if (FINISHED.has(e.state)) clearInterval(this.experimentTimer);
    this.els.t1Title.textContent =
      `experiment ${e.id}: ${parcoursName(e.request)}, ${e.finished}/${e.total} trials, ${e.state}`;
    renderTable1(this.els.t1Body, e);
  }
}

// ---- Table I rendering ----

function quantile(sorted, q) {
  const pos = (sorted.length - 1) * q, lo = Math.floor(pos), hi = Math.ceil(pos);
  return sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo);
}

function renderTable1(root, e) {
  root.innerHTML = "";
  const table = e.table;
  if (!table || !table.columns || !table.columns.length) {
    root.textContent = `${e.finished}/${e.total} trials finished; Table I appears with the first result.`;
    return;
  }
  const cols = table.columns;
  const withPaper = cols.some((c) => c.paper);
  const el = document.createElement("table");
  el.className = "data";
  const head = ["trial", "seed"];
  for (const c of cols) { head.push(`${c.name} [s]`); if (withPaper) head.push("paper"); }
  el.innerHTML = `<thead><tr>${head.map((h, i) => `<th class="${i > 1 ? "num" : ""}"></th>`).join("")}</tr></thead><tbody></tbody>`;
  el.querySelectorAll("th").forEach((th, i) => { th.textContent = head[i]; });
  const body = el.querySelector("tbody");
  const rows = Math.max(...cols.map((c) => Math.max(c.values_s.length, c.paper ? c.paper.values_s.length : 0)));
  const seeds = table.seeds || [];
  const addRow = (cells, cls = "") => {
    const tr = document.createElement("tr");
    if (cls) tr.className = cls;
    cells.forEach((v, i) => {
      const td = document.createElement("td");
      td.textContent = v;
      if (i > 1) td.className = "num";
      tr.appendChild(td);
    });
    body.appendChild(tr);
  };
  for (let r = 0; r < rows; r++) {
    const cells = [String(r + 1), seeds[r] ?? "–"];
    for (const c of cols) {
      cells.push(r < c.values_s.length ? fmt(c.values_s[r]) : "");
      if (withPaper) cells.push(c.paper && r < c.paper.values_s.length ? fmt(c.paper.values_s[r]) : "");
    }
    addRow(cells);
  }
  const mean = ["mean", ""], std = ["std", ""];
  for (const c of cols) {
    mean.push(fmt(c.mean_s)); std.push(fmt(c.std_s));
    if (withPaper) { mean.push(c.paper ? fmt(c.paper.mean_s) : ""); std.push(c.paper ? fmt(c.paper.std_s) : ""); }
  }
  addRow(mean, "sel");
  addRow(std, "sel");
  root.appendChild(el);
  const summary = document.createElement("div");
  summary.className = "muted";
  // An incomplete experiment (still running, or interrupted by a server stop) says so:
  // its success count is over the finished trials only.
  const incomplete = table.complete === false
    ? ` (incomplete: ${table.finished} of ${table.total} trials have a result${e.state === "interrupted" ? "; interrupted, resumable" : ""})`
    : "";
  summary.textContent = `success ${table.successes}/${table.trials}${incomplete}, peak force ${fmt(table.peak_force_max_n)} N, ` +
    `mean force ${fmt(table.mean_force_mean_n)} N, ${fmt(table.real_time_factor)}× real time`;
  root.appendChild(summary);
  const boxes = document.createElement("div");
  boxes.className = "boxes";
  for (const c of cols) {
    const fig = document.createElement("figure");
    const canvas = document.createElement("canvas");
    fig.appendChild(canvas);
    const cap = document.createElement("figcaption");
    cap.textContent = `${c.name}: simulated vs paper`;
    fig.appendChild(cap);
    boxes.appendChild(fig);
    requestAnimationFrame(() => drawBoxPlot(canvas, c));
  }
  root.appendChild(boxes);
  if (isPopulation(e, table)) renderPopulation(root, table);
}

// A population experiment (varied partners, generated rooms, or more trials than Table I
// has rows): how the trials spread, beside Table I's per-trial rows.
function isPopulation(e, table) {
  const request = e.request || {};
  return table.population === "varied" || String(request.parcours || "").startsWith("generated") ||
    table.trials > 10;
}

function renderPopulation(root, table) {
  const pct = (v) => (typeof v === "number" ? (100 * v).toFixed(1) : "–");
  const ci = table.success_rate_ci95 || [];
  const causes = Object.entries(table.failures_by_cause || {});
  const tr = table.time_ratio || {};
  const line = document.createElement("div");
  line.className = "muted population";
  line.textContent = `success ${pct(table.success_rate ?? table.success_rate_of_finished)} % ` +
    `(95 % CI ${pct(ci[0])}–${pct(ci[1])} %); time ratio to the ideal partner median ${fmt(tr.median, 2)}, ` +
    `p90 ${fmt(tr.p90, 2)}; peak force median ${fmt(table.peak_force_median_n)} N, p95 ${fmt(table.peak_force_p95_n)} N; ` +
    `collisions ${table.collisions ?? 0}; failures: ${causes.length ? causes.map(([c, n]) => `${c} ${n}`).join(", ") : "none"}`;
  root.appendChild(line);
  const figs = document.createElement("div");
  figs.className = "boxes";
  const histograms = [
    ["time ratio (robot / ideal partner)", (table.time_ratios || []).filter((v) => typeof v === "number"), 0.05, "#4ea1ff"],
    ["peak interaction force [N]", (table.peak_forces_n || []).filter((v) => typeof v === "number"), 10, "#e3b341"],
  ];
  for (const [name, values, bin, colour] of histograms) {
    const fig = document.createElement("figure");
    const canvas = document.createElement("canvas");
    canvas.className = "histogram";
    canvas.dataset.name = name;
    canvas.dataset.count = String(values.length);
    fig.appendChild(canvas);
    const cap = document.createElement("figcaption");
    cap.textContent = `${name}, ${values.length} trials`;
    fig.appendChild(cap);
    figs.appendChild(fig);
    requestAnimationFrame(() => drawHistogram(canvas, values, bin, colour));
  }
  root.appendChild(figs);
}

// A canvas sized to its CSS box (or defaultWidth x 150) at the device's pixel ratio, for
// drawing in CSS pixels.
export function chartContext(canvas, defaultWidth) {
  const dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth || defaultWidth, h = canvas.clientHeight || 150;
  canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr);
  const ctx = canvas.getContext("2d");
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.font = "10px system-ui, sans-serif";
  return { ctx, w, h };
}

// Counts per bin of width `bin` over the values' range.
function drawHistogram(canvas, values, bin, colour) {
  const { ctx, w, h } = chartContext(canvas, 220);
  if (!values.length) { ctx.fillStyle = "#8b96a3"; ctx.fillText("no values", 8, 20); return; }
  const lo = Math.floor(Math.min(...values) / bin) * bin, hi = Math.max(...values);
  const n = Math.max(1, Math.floor((hi - lo) / bin) + 1);
  const counts = new Array(n).fill(0);
  for (const v of values) counts[Math.min(n - 1, Math.floor((v - lo) / bin))]++;
  const max = Math.max(...counts), left = 24, top = 8, bottom = h - 18, bw = (w - left - 4) / n;
  ctx.fillStyle = "#8b96a3"; ctx.textAlign = "right";
  ctx.fillText(String(max), left - 4, top + 8);
  ctx.fillText("0", left - 4, bottom);
  ctx.textAlign = "center";
  for (let i = 0; i < n; i += Math.max(1, Math.ceil(n / 5)))
    ctx.fillText((lo + i * bin).toFixed(bin < 1 ? 2 : 0), left + i * bw, h - 5);
  ctx.fillStyle = colour;
  counts.forEach((c, i) => {
    const bh = (c / max) * (bottom - top);
    ctx.fillRect(left + i * bw + 1, bottom - bh, Math.max(1, bw - 2), bh);
  });
}

// Box (quartiles), whiskers (min-max) and the values of one column: simulated and paper.
function drawBoxPlot(canvas, column) {
  const groups = [["sim", column.values_s.filter((v) => typeof v === "number"), "#4ea1ff"]];
  if (column.paper) groups.push(["paper", column.paper.values_s.filter((v) => typeof v === "number"), "#e3b341"]);
  const all = groups.flatMap((g) => g[1]);
  const { ctx, w, h } = chartContext(canvas, 150);
  if (!all.length) { ctx.fillStyle = "#8b96a3"; ctx.fillText("not reached", 8, 20); return; }
  let lo = Math.min(...all), hi = Math.max(...all);
  const pad = Math.max(1, (hi - lo) * 0.1);
  lo = Math.max(0, lo - pad); hi += pad;
  const left = 34, top = 8, bottom = h - 18;
  const y = (v) => bottom - (v - lo) / (hi - lo) * (bottom - top);
  ctx.strokeStyle = "#2a313b"; ctx.fillStyle = "#8b96a3"; ctx.textAlign = "right";
  for (let i = 0; i <= 4; i++) {
    const v = lo + (hi - lo) * i / 4;
    ctx.beginPath(); ctx.moveTo(left, y(v)); ctx.lineTo(w - 4, y(v)); ctx.stroke();
    ctx.fillText(v.toFixed(0), left - 4, y(v) + 3);
  }
  const slot = (w - left - 4) / groups.length;
  groups.forEach(([name, values, colour], i) => {
    const cx = left + slot * (i + 0.5), bw = Math.min(36, slot * 0.45);
    ctx.fillStyle = "#8b96a3"; ctx.textAlign = "center";
    ctx.fillText(name, cx, h - 5);
    if (!values.length) return;
    const s = [...values].sort((a, b) => a - b);
    const q1 = quantile(s, 0.25), med = quantile(s, 0.5), q3 = quantile(s, 0.75);
    ctx.strokeStyle = colour; ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.moveTo(cx, y(s[0])); ctx.lineTo(cx, y(q1)); ctx.moveTo(cx, y(q3)); ctx.lineTo(cx, y(s[s.length - 1]));
    ctx.moveTo(cx - bw / 4, y(s[0])); ctx.lineTo(cx + bw / 4, y(s[0]));
    ctx.moveTo(cx - bw / 4, y(s[s.length - 1])); ctx.lineTo(cx + bw / 4, y(s[s.length - 1]));
    ctx.stroke();
    ctx.globalAlpha = 0.25; ctx.fillStyle = colour;
    ctx.fillRect(cx - bw / 2, y(q3), bw, y(q1) - y(q3));
    ctx.globalAlpha = 1;
    ctx.strokeRect(cx - bw / 2, y(q3), bw, y(q1) - y(q3));
    ctx.lineWidth = 2.5;
    ctx.beginPath(); ctx.moveTo(cx - bw / 2, y(med)); ctx.lineTo(cx + bw / 2, y(med)); ctx.stroke();
    ctx.fillStyle = colour;
    for (const v of s) { ctx.beginPath(); ctx.arc(cx + bw / 2 + 6, y(v), 2, 0, 2 * Math.PI); ctx.fill(); }
  });
}
