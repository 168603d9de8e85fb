// The live robot's latest RGB and depth images (GET /api/camera/rgb.png, depth.png; the
// server colour-maps depth and leaves pixels without a reading black). A new pair is
// fetched when telemetry announces a newer frame and the previous pair has arrived, so
// the images follow the camera's rate as far as the network allows.
import { getBitmap } from "./api.js";

export class CameraView {
  constructor(rgbCanvas, depthCanvas, info, placeholders) {
    this.canvases = { rgb: rgbCanvas, depth: depthCanvas };
    this.info = info;
    this.placeholders = placeholders;
    this.shownStamp = null;
    this.pendingStamp = null;
    this.loading = false;
    this.frames = 0;         // image pairs shown (the browser test reads it)
    this.rateWindow = [];    // wall times of the last pairs, for the rate shown
  }

  update(t) {
    const stamp = t.camera ? t.camera.stamp_s : null;
    if (stamp === null || stamp === undefined || stamp === this.shownStamp) return;
    this.pendingStamp = stamp;
    if (!this.loading) this.load();
  }

  async load() {
    this.loading = true;
    while (this.pendingStamp !== null && this.pendingStamp !== this.shownStamp) {
      const stamp = this.pendingStamp;
      try {
        const [rgb, depth] = await Promise.all([getBitmap("/api/camera/rgb.png"), getBitmap("/api/camera/depth.png")]);
        const size = `${rgb.width}×${rgb.height}`;
        this.draw("rgb", rgb);
        this.draw("depth", depth);
        this.shownStamp = stamp;
        this.frames++;
        const now = performance.now();
        this.rateWindow.push(now);
        while (this.rateWindow.length > 1 && now - this.rateWindow[0] > 3000) this.rateWindow.shift();
        const n = this.rateWindow.length;
        const hz = n > 1 ? (n - 1) / ((now - this.rateWindow[0]) / 1000) : 0;
        this.info.textContent = `${size}, frame at ${stamp.toFixed(2)} s, ${hz.toFixed(1)} Hz shown`;
      } catch (e) {
        this.info.textContent = `camera: ${e.message}`;
        this.shownStamp = stamp;  // do not retry the same frame
      }
    }
    this.loading = false;
  }

  draw(which, bitmap) {
    const canvas = this.canvases[which];
    if (canvas.width !== bitmap.width || canvas.height !== bitmap.height) {
      canvas.width = bitmap.width;
      canvas.height = bitmap.height;
    }
    canvas.getContext("2d").drawImage(bitmap, 0, 0);
    bitmap.close();
    this.placeholders[which].hidden = true;
  }
}
