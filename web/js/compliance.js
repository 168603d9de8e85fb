// The arm's activation matrix as a heat map (paper Fig. 3): rows are the joints
// (shoulder to wrist), columns the task dimensions x, y, z, roll, pitch, yaw and the
// null space; each row sums to one (each joint's share of responsibility).

// Perceptually ordered dark-to-bright ramp (viridis stops).
const RAMP = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
function colour(v) {
  const x = Math.min(1, Math.max(0, v)) * (RAMP.length - 1);
  const i = Math.min(RAMP.length - 2, Math.floor(x)), f = x - i;
  const c = RAMP[i].map((a, k) => Math.round(a + f * (RAMP[i + 1][k] - a)));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

// Both arms side by side in one canvas, sharing the joint labels.
export class ActivationHeatmap {
  constructor(canvas) {
    this.canvas = canvas;
    this.matrices = { left: null, right: null };
    this.joints = ["j1", "j2", "j3", "j4", "j5", "j6", "j7"];
    this.dims = ["x", "y", "z", "roll", "pitch", "yaw", "null"];
    this.pending = false;
    new ResizeObserver(() => this.schedule()).observe(canvas);
  }

  setNames(joints, dims) {
    // Joint names such as "l_shoulder_pitch": the side is in the heading already.
    if (joints) this.joints = joints.map((n) => n.replace(/^(left|right|l|r)_/, "").replace(/_joint$/, ""));
    if (dims) this.dims = dims;
    this.schedule();
  }

  update(left, right) { this.matrices = { left, right }; this.schedule(); }

  schedule() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => { this.pending = false; this.draw(); });
  }

  draw() {
    const { canvas } = this;
    const dpr = window.devicePixelRatio || 1;
    const w = canvas.clientWidth;
    if (!w) return;
    const rows = this.joints.length, cols = this.dims.length;
    const left = 86, top = 30, gap = 14;
    const cell = Math.max(8, Math.min(34, Math.floor((w - left - gap - 2) / (2 * cols))));
    const h = top + cell * rows + 2;
    canvas.style.height = `${h}px`;
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(h * dpr);
    const ctx = canvas.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    ctx.font = "10px system-ui, sans-serif";
    ctx.fillStyle = "#8b96a3";
    ctx.textAlign = "right";
    this.joints.forEach((j, r) => ctx.fillText(j.slice(0, 15), left - 5, top + r * cell + cell / 2 + 3));
    // Short column names: roll, pitch, yaw as their usual Greek letters.
    const short = { roll: "φ", pitch: "θ", yaw: "ψ", null: "N" };
    ["left", "right"].forEach((side, k) => {
      const x0 = left + k * (cols * cell + gap);
      const m = this.matrices[side];
      ctx.fillStyle = "#d9dfe7";
      ctx.textAlign = "left";
      ctx.fillText(`${side} arm`, x0, 10);
      ctx.fillStyle = "#8b96a3";
      ctx.textAlign = "center";
      this.dims.forEach((d, c) => ctx.fillText(short[d] || d, x0 + c * cell + cell / 2, top - 5));
      for (let r = 0; r < rows; r++) {
        for (let c = 0; c < cols; c++) {
          const v = m ? m[r][c] : 0;
          ctx.fillStyle = m ? colour(v) : "#1e242c";
          ctx.fillRect(x0 + c * cell, top + r * cell, cell - 1, cell - 1);
          if (m && cell >= 26) {
            ctx.fillStyle = v > 0.6 ? "#111" : "#e6e6e6";
            ctx.fillText(v.toFixed(2), x0 + c * cell + cell / 2, top + r * cell + cell / 2 + 3);
          }
        }
      }
    });
  }
}
