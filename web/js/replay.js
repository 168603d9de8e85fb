// A finished task looked at afterwards: its trace (GET /api/tasks/{id}/trace, 10 Hz of
// robot time) on a map of its own, with its signals plotted, and a slider that moves a
// time cursor through both. Opened from the task list.
import { downloadText, getJson } from "./api.js";
import { MapView } from "./map.js";
import { chartContext } from "./tasks.js";

// The plotted signals, one strip each: [title, unit, [[column, label, colour], ...]].
const STRIPS = [
  ["interaction force", "N", [["human_force_n", "human", "#db61a2"], ["left_hand_force_n", "robot left", "#4ea1ff"],
                              ["right_hand_force_n", "robot right", "#56d4dd"]]],
  ["speed", "m/s", [["cmd_vx_m_s", "command vx", "#e3b341"], ["robot_vx_m_s", "robot vx", "#4ea1ff"],
                    ["human_speed_m_s", "human", "#db61a2"]]],
  ["hand displacement", "m", [["hand_dx_m", "dx", "#3fb950"], ["hand_dy_m", "dy", "#a371f7"]]],
  ["tracking error", "m", [["tracking_error_m", "table estimate", "#56d4dd"]]],
];

function css(name) { return getComputedStyle(document.documentElement).getPropertyValue(name).trim(); }

// Signal strips on one canvas with a time cursor; counts what it drew for the test.
class TracePlots {
  constructor(canvas) {
    this.canvas = canvas;
    this.trace = null;
    this.cursor = 0;
    this.points = 0;
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  setTrace(trace) { this.trace = trace; this.cursor = 0; this.draw(); }
  setCursor(row) { this.cursor = row; this.draw(); }

  draw() {
    const { canvas, trace } = this;
    if (!canvas.clientWidth || !canvas.clientHeight) return;
    const { ctx, w, h } = chartContext(canvas, canvas.clientWidth);
    this.points = 0;
    if (!trace || trace.rows < 2) { this.canvas.dataset.points = "0"; return; }
    const t = trace.columns.t_s, n = trace.rows;
    const left = 44, right = 8, gap = 8, stripH = (h - gap * (STRIPS.length + 1)) / STRIPS.length;
    const x = (ts) => left + ((ts - t[0]) / (t[n - 1] - t[0] || 1)) * (w - left - right);
    STRIPS.forEach(([title, unit, series], k) => {
      const top = gap + k * (stripH + gap), bottom = top + stripH;
      let lo = Infinity, hi = -Infinity;
      for (const [name] of series)
        for (const v of trace.columns[name] || []) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
      if (!isFinite(lo)) { lo = 0; hi = 1; }
      if (lo > 0) lo = 0;
      if (hi - lo < 1e-6) hi = lo + 1;
      const y = (v) => bottom - ((v - lo) / (hi - lo)) * (bottom - top);
      ctx.strokeStyle = css("--line"); ctx.lineWidth = 1;
      ctx.strokeRect(left, top, w - left - right, stripH);
      if (lo < 0 && hi > 0) { ctx.beginPath(); ctx.moveTo(left, y(0)); ctx.lineTo(w - right, y(0)); ctx.stroke(); }
      ctx.fillStyle = css("--muted"); ctx.textAlign = "right";
      ctx.fillText(hi.toPrecision(2), left - 4, top + 9);
      ctx.fillText(lo.toPrecision(2), left - 4, bottom);
      ctx.textAlign = "left";
      let lx = left + 6;
      ctx.fillText(`${title} [${unit}]`, lx, top + 11);
      lx += ctx.measureText(`${title} [${unit}]`).width + 10;
      for (const [name, label, colour] of series) {
        const values = trace.columns[name];
        if (!values) continue;
        ctx.fillStyle = colour; ctx.fillText(label, lx, top + 11);
        lx += ctx.measureText(label).width + 8;
        ctx.strokeStyle = colour; ctx.lineWidth = 1.2;
        ctx.beginPath();
        let pen = false;
        for (let i = 0; i < n; i++) {
          if (values[i] === null) { pen = false; continue; }
          if (pen) ctx.lineTo(x(t[i]), y(values[i])); else ctx.moveTo(x(t[i]), y(values[i]));
          pen = true;
          this.points++;
        }
        ctx.stroke();
      }
    });
    // Time axis and the cursor.
    ctx.fillStyle = css("--muted"); ctx.textAlign = "center";
    ctx.fillText(`${t[0].toFixed(0)} s`, left, h - 1);
    ctx.fillText(`${t[n - 1].toFixed(0)} s`, w - right - 10, h - 1);
    const i = Math.max(0, Math.min(n - 1, this.cursor));
    ctx.strokeStyle = "#ffffff"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(x(t[i]), gap); ctx.lineTo(x(t[i]), h - gap); ctx.stroke();
    this.canvas.dataset.points = String(this.points);
  }
}

export class TaskReplay {
  // els: title, map, mapTitle, plots, slider, time, csv (a button); loadParcours(ref) -> parcours.
  constructor(els, loadParcours) {
    this.els = els;
    this.loadParcours = loadParcours;
    this.map = new MapView(els.map, els.mapTitle, { idleText: "no task opened" });
    this.plots = new TracePlots(els.plots);
    this.task = null;
    this.trace = null;
    els.slider.addEventListener("input", () => this.setCursor(Number(els.slider.value)));
    els.csv.addEventListener("click", () => {
      if (!this.task) return;
      const id = this.task.id;
      downloadText(`/api/tasks/${id}/trace?format=csv`, `task-${id}-trace.csv`)
        .catch((e) => { els.title.textContent = `task ${id}: CSV: ${e.message}`; });
    });
  }

  setRobot(description) { this.map.setRobot(description); }

  // Opens a finished task; a task still running, or one without a trace, says so.
  async show(task) {
    const { els } = this;
    if (task.state === "queued" || task.state === "running") {
      els.title.textContent = `task ${task.id} is ${task.state}; its trace comes when it has finished`;
      return;
    }
    let trace;
    try {
      trace = await getJson(`/api/tasks/${task.id}/trace`);
    } catch (e) {
      els.title.textContent = `task ${task.id}: ${e.message}`;
      return;
    }
    this.task = task;
    this.trace = trace;
    if (task.request) {
      try { this.map.setParcours(await this.loadParcours(task.request.parcours)); } catch { /* the paths still draw */ }
    }
    this.map.collisions = ((task.result && task.result.collisions) || []).map((c) => ({ ...c, x: c.x_m, y: c.y_m }));
    this.map.setTrace(trace);
    this.plots.setTrace(trace);
    els.slider.max = String(Math.max(0, trace.rows - 1));
    els.slider.value = "0";
    els.slider.disabled = trace.rows < 2;
    els.csv.disabled = false;
    const outcome = task.result ? (task.result.success ? "succeeded" : (task.result.failure_cause || task.state)) : task.state;
    els.title.textContent = `task ${task.id}: ${outcome}, ${trace.rows} samples at ${trace.rate_hz} Hz`;
    this.setCursor(0);
  }

  setCursor(row) {
    if (!this.trace) return;
    this.cursor = row;
    this.map.setCursor(row);
    this.plots.setCursor(row);
    const c = this.trace.columns;
    const f = (name, digits) => (c[name] && c[name][row] !== null ? c[name][row].toFixed(digits) : "–");
    this.els.time.textContent = `${f("t_s", 1)} s, ${c.phase[row]}: human force ${f("human_force_n", 1)} N, ` +
      `command ${f("cmd_vx_m_s", 2)} m/s, tracking error ${f("tracking_error_m", 3)} m`;
  }

  get state() {
    return {
      task: this.task ? this.task.id : null,
      rows: this.trace ? this.trace.rows : 0,
      cursor: this.cursor ?? 0,
      mapPoints: this.map.tracePoints,
      plotPoints: this.plots.points,
    };
  }
}
