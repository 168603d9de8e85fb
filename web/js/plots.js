// Rolling plots of the live robot's signals (uPlot), over the last WINDOW_S of robot time.
// Data arrive at the telemetry rate (25 Hz) and are drawn at most ~8 times a second.
import uPlot from "uplot";

export const WINDOW_S = 30;
const DRAW_MS = 120;

const C = {
  a: "#4ea1ff", b: "#e3b341", c: "#db61a2", d: "#3fb950", e: "#a371f7", limit: "#8b96a3",
};

function get(obj, path) {
  let v = obj;
  for (const k of path) { if (v === null || v === undefined) return null; v = v[k]; }
  return typeof v === "number" && isFinite(v) ? v : null;
}

// Each plot: series (label, colour, scale, value of a telemetry message, dashed?).
function definitions(robot) {
  const dr = robot ? robot.follower.dead_range_m : 0.002;
  const drr = robot ? robot.follower.dead_range_rad : 0.004;
  const lift = robot ? robot.lift.threshold_rad : 0.02;
  return [
    { id: "hands", title: "hand displacement (base follower input) and dead range",
      axes: [{ scale: "m", label: "m" }, { scale: "rad", label: "rad" }],
      series: [
        { label: "x [m]", stroke: C.a, scale: "m", value: (t) => get(t, ["hands", "displacement_m", 0]) },
        { label: "y [m]", stroke: C.b, scale: "m", value: (t) => get(t, ["hands", "displacement_m", 1]) },
        { label: "yaw [rad]", stroke: C.c, scale: "rad", value: (t) => get(t, ["hands", "displacement_rad"]) },
        { label: `±${(dr * 1000).toFixed(0)} mm`, stroke: C.limit, scale: "m", dash: [4, 4], value: () => dr, mirror: true },
        { label: `±${(drr * 1000).toFixed(0)} mrad`, stroke: "#6b4a62", scale: "rad", dash: [2, 4], value: () => drr, mirror: true },
      ] },
    { id: "base", title: "base velocity command",
      axes: [{ scale: "v", label: "m/s" }, { scale: "w", label: "rad/s" }],
      series: [
        { label: "vx [m/s]", stroke: C.a, scale: "v", value: (t) => get(t, ["base", "command", "vx"]) },
        { label: "vy [m/s]", stroke: C.b, scale: "v", value: (t) => get(t, ["base", "command", "vy"]) },
        { label: "wz [rad/s]", stroke: C.c, scale: "w", value: (t) => get(t, ["base", "command", "wz"]) },
      ] },
    { id: "pitch", title: "table pitch change (tracked) and lift threshold",
      axes: [{ scale: "rad", label: "rad" }],
      series: [
        { label: "Δpitch tracked [rad]", stroke: C.a, scale: "rad", value: (t) => get(t, ["lift", "rest", "delta_pitch_rad"]) },
        { label: "pitch true [rad]", stroke: C.b, scale: "rad", width: 1, value: (t) => get(t, ["table", "true", "pitch"]) },
        { label: `±${lift} rad`, stroke: C.limit, scale: "rad", dash: [4, 4], value: () => lift, mirror: true },
      ] },
    { id: "tracker", title: "tracker: time per frame and likelihood",
      axes: [{ scale: "ms", label: "ms" }, { scale: "ll", label: "log L" }],
      series: [
        { label: "cycle with frame [ms]", stroke: C.a, scale: "ms", value: (t) => get(t, ["tracker", "cycle_ms"]) || null },
        { label: "log likelihood", stroke: C.d, scale: "ll", value: (t) => (t.tracker && !t.tracker.lost ? get(t, ["tracker", "log_likelihood"]) : null) },
      ] },
    { id: "force", title: "interaction force (table on the human's hands)",
      axes: [{ scale: "N", label: "N" }],
      series: [
        { label: "|F| horizontal [N]", stroke: C.a, scale: "N", value: (t) => get(t, ["human", "interaction_force_horizontal_n"]) },
        { label: "Fx [N]", stroke: C.b, scale: "N", width: 1, value: (t) => get(t, ["human", "interaction_force_n", 0]) },
        { label: "Fy [N]", stroke: C.c, scale: "N", width: 1, value: (t) => get(t, ["human", "interaction_force_n", 1]) },
      ] },
    { id: "surfels", title: "tracker: associated and scene surfels",
      axes: [{ scale: "n", label: "surfels" }],
      series: [
        { label: "matched", stroke: C.d, scale: "n", value: (t) => (t.tracker && !t.tracker.lost ? get(t, ["tracker", "matched_surfels"]) : null) },
        { label: "scene", stroke: C.e, scale: "n", width: 1, value: (t) => get(t, ["tracker", "scene_surfels"]) || null },
      ] },
  ];
}

class Plot {
  constructor(container, def) {
    this.def = def;
    // Mirrored limits (±) get a second, negated series.
    this.columns = [];
    for (const s of def.series) {
      this.columns.push({ ...s, sign: 1 });
      if (s.mirror) this.columns.push({ ...s, sign: -1, label: "", mirrorOf: s.label });
    }
    this.data = [[], ...this.columns.map(() => [])];
    const empty = [[0, WINDOW_S], ...this.columns.map(() => [null, null])];
    const el = document.createElement("div");
    el.className = "plot";
    el.dataset.plot = def.id;
    el.innerHTML = `<div class="title"></div>`;
    el.querySelector(".title").textContent = def.title;
    container.appendChild(el);
    this.el = el;
    const axisStyle = { stroke: "#8b96a3", grid: { stroke: "#222a33", width: 1 }, ticks: { stroke: "#2a313b", width: 1 }, size: 46,
                        font: "10px system-ui, sans-serif", labelFont: "10px system-ui, sans-serif", labelSize: 14 };
    const scales = { x: { time: false } };
    // Without data a scale keeps a unit range, so the empty plot still shows its axes.
    const range = (u, min, max) => (min === null || max === null ? [-1, 1] : uPlot.rangeNum(min, max, 0.1, true));
    for (const a of def.axes) scales[a.scale] = { auto: true, range };
    this.uplot = new uPlot({
      width: 300, height: 150,
      scales,
      cursor: { drag: { x: false, y: false } },
      legend: { live: false },
      series: [
        { label: "t [s]" },
        ...this.columns.map((c) => ({
          label: c.sign > 0 ? c.label : c.mirrorOf, show: true, stroke: c.stroke, width: c.width || 1.5, scale: c.scale,
          dash: c.dash, spanGaps: false, points: { show: false }, class: c.sign < 0 ? "mirror" : undefined,
        })),
      ],
      axes: [
        { ...axisStyle, size: 22 },
        ...def.axes.map((a, i) => ({ ...axisStyle, scale: a.scale, label: a.label, side: i === 0 ? 3 : 1,
                                      grid: i === 0 ? axisStyle.grid : { show: false } })),
      ],
    }, empty, el);
    new ResizeObserver(() => this.resize()).observe(el);
  }

  resize() {
    const w = Math.max(160, this.el.clientWidth);
    if (w !== this.uplot.width) this.uplot.setSize({ width: w, height: 150 });
  }

  push(t) {
    this.data[0].push(t.t);
    this.columns.forEach((c, i) => {
      const v = c.value(t);
      this.data[i + 1].push(v === null ? null : c.sign * v);
    });
  }

  trim(t0) {
    let n = 0;
    while (n < this.data[0].length && this.data[0][n] < t0) n++;
    if (n > 0) for (const column of this.data) column.splice(0, n);
  }

  clear() { for (const column of this.data) column.length = 0; }

  draw(tNow) {
    this.uplot.batch(() => {
      this.uplot.setData(this.data, false);
      this.uplot.setScale("x", { min: Math.max(0, tNow - WINDOW_S), max: Math.max(WINDOW_S, tNow) });
    });
  }
}

export class Plots {
  constructor(container) {
    this.container = container;
    this.plots = [];
    this.task = null;
    this.tNow = 0;
    this.lastDraw = 0;
    this.dirty = false;
    this.build(null);
    const loop = (now) => {
      if (this.dirty && now - this.lastDraw > DRAW_MS) {
        this.lastDraw = now;
        this.dirty = false;
        for (const p of this.plots) p.draw(this.tNow);
      }
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  // Rebuilds with the robot's thresholds (dead range, lift).
  build(robot) {
    for (const p of this.plots) p.uplot.destroy();
    this.container.innerHTML = "";
    this.plots = definitions(robot).map((d) => new Plot(this.container, d));
  }

  update(t) {
    if (t.idle) return;
    if (t.task !== this.task || t.t < this.tNow - 1) {
      this.task = t.task;
      for (const p of this.plots) p.clear();
    }
    this.tNow = t.t;
    for (const p of this.plots) { p.push(t); p.trim(t.t - WINDOW_S - 1); }
    this.dirty = true;
  }
}
