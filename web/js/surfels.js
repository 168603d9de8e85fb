// Surfel maps in 3D (three.js): the learned table model (table frame), the live scene
// map (camera frame) with normals as in the paper's Fig. 4, and the associations between
// the scene and the registered model as in Fig. 5. One resolution level at a time (or
// all); orbit with the mouse.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { getJson } from "./api.js";

const LIVE_MS = 1000;  // scene / associations refresh while "live" is on
const MODEL_TINT = new THREE.Color("#4ea1ff");

// Camera optical frame (x right, y down, z forward) -> a z-up view frame (x forward, y left).
const OPTICAL_TO_VIEW = new THREE.Matrix4().set(0, 0, 1, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 0, 1);

export class SurfelView {
  constructor({ container, placeholder, countEl, levelSelect, normalsBox, liveBox, modeInputs }) {
    this.container = container;
    this.placeholder = placeholder;
    this.countEl = countEl;
    this.levelSelect = levelSelect;
    this.normalsBox = normalsBox;
    this.liveBox = liveBox;
    this.mode = "model";
    this.data = { model: null, scene: null, assoc: null };
    this.level = null;       // null: not chosen yet; -1: all levels
    this.fitted = {};        // per mode: the camera was fitted to its data
    this.inFlight = {};
    this.frameStamp = null;
    this.lastLive = 0;
    this.surfelCount = 0;    // shown surfels (the browser test reads it)
    this.ok = this.init();
    for (const input of modeInputs) input.addEventListener("change", () => { if (input.checked) this.setMode(input.value); });
    levelSelect.addEventListener("change", () => { this.level = Number(levelSelect.value); this.rebuild(); });
    normalsBox.addEventListener("change", () => this.rebuild());
  }

  init() {
    try {
      this.renderer = new THREE.WebGLRenderer({ antialias: true });
    } catch (e) {
      this.placeholder.textContent = `3D view unavailable (WebGL: ${e.message})`;
      return false;
    }
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setClearColor(0x0c0f13);
    this.container.appendChild(this.renderer.domElement);
    this.renderer.domElement.title = "drag: orbit, right drag: pan, wheel: zoom, double click: frame the data";
    this.renderer.domElement.addEventListener("dblclick", () => { this.fit(true); this.render(); });
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 50);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-1.2, -1.6, 1.2);
    // Rendered on demand (orbiting, new data), not every frame: software WebGL on a
    // laptop without a GPU would otherwise keep a core busy.
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener("change", () => this.render());
    this.scene.add(new THREE.AmbientLight(0xffffff, 1.0));
    this.root = new THREE.Group();
    this.scene.add(this.root);
    this.axes = new THREE.AxesHelper(0.25);
    this.scene.add(this.axes);
    new ResizeObserver(() => this.resize()).observe(this.container);
    this.resize();
    return true;
  }

  render() {
    if (this.renderPending) return;
    this.renderPending = true;
    requestAnimationFrame(() => {
      this.renderPending = false;
      this.renderer.render(this.scene, this.camera);
    });
  }

  resize() {
    const w = this.container.clientWidth, h = this.container.clientHeight;
    if (!w || !h) return;
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  // The live robot learns the model before it publishes any telemetry, so the first
  // message on the socket means GET /api/surfels?map=model is ready.
  serverReady() {
    if (!this.data.model) this.fetch("model");
  }

  // Scene and associations follow new camera frames, about once a second.
  update(t) {
    if (!t.camera || t.camera.stamp_s === null || t.camera.stamp_s === undefined) return;
    this.frameStamp = t.camera.stamp_s;
    this.tableTracked = !!t.table.tracked;
    const now = performance.now();
    if (this.mode === "model" || !this.liveBox.checked || now - this.lastLive < LIVE_MS) return;
    this.lastLive = now;
    this.fetchMode();
  }

  setMode(mode) {
    this.mode = mode;
    this.fetchMode();
    this.rebuild();
  }

  fetchMode() {
    if (this.mode === "model") { if (!this.data.model) this.fetch("model"); return; }
    if (this.frameStamp === null) return;
    this.fetch("scene");
    if (this.mode === "assoc") {
      if (!this.data.model) this.fetch("model");
      this.fetch("assoc");
    }
  }

  async fetch(which) {
    if (this.inFlight[which]) return;
    this.inFlight[which] = true;
    const path = which === "assoc" ? "/api/surfels/associations" : `/api/surfels?map=${which}`;
    try {
      this.data[which] = await getJson(path);
      if (which === this.mode || this.mode === "assoc") this.rebuild();
    } catch (e) {
      this.placeholder.textContent = `surfels: ${e.message}`;
      this.placeholder.hidden = false;
    } finally {
      this.inFlight[which] = false;
    }
  }

  // Level choices from the data shown: resolution and count per level.
  updateLevels(levels) {
    const options = [["-1", `all (${levels.reduce((n, l) => n + l.surfels.length, 0)})`]];
    levels.forEach((l, i) => options.push([String(i), `${(l.resolution_m * 100).toFixed(1)} cm (${l.surfels.length})`]));
    if (this.level === null) {
      // Start at the finest level with a fair number of surfels (Fig. 4 shows a fine one).
      const i = levels.findIndex((l) => l.surfels.length >= 50);
      this.level = i >= 0 ? i : -1;
    }
    const sel = this.levelSelect;
    const current = String(this.level);
    sel.innerHTML = "";
    for (const [value, text] of options) {
      const o = document.createElement("option");
      o.value = value; o.textContent = text;
      sel.appendChild(o);
    }
    sel.value = options.some(([v]) => v === current) ? current : "-1";
  }

  selected(levels) {
    if (this.level === -1 || this.level === null) return levels.flatMap((l) => l.surfels);
    return (levels[this.level] || { surfels: [] }).surfels;
  }

  clear() {
    for (const child of [...this.root.children]) {
      this.root.remove(child);
      child.geometry?.dispose();
      child.material?.dispose();
    }
  }

  // Surfels as discs facing their normals, optionally with normal lines.
  addSurfels(surfels, { tint = null, opacity = 1, matrix = null } = {}) {
    if (!surfels.length) return;
    const geometry = new THREE.CircleGeometry(0.5, 12);
    const material = new THREE.MeshBasicMaterial({ side: THREE.DoubleSide, transparent: opacity < 1, opacity });
    const mesh = new THREE.InstancedMesh(geometry, material, surfels.length);
    const m = new THREE.Matrix4(), q = new THREE.Quaternion(), s = new THREE.Vector3(), p = new THREE.Vector3();
    const z = new THREE.Vector3(0, 0, 1), n = new THREE.Vector3(), col = new THREE.Color();
    const normals = this.normalsBox.checked ? new Float32Array(surfels.length * 6) : null;
    surfels.forEach((sf, i) => {
      p.fromArray(sf.mean);
      n.fromArray(sf.normal).normalize();
      q.setFromUnitVectors(z, n);
      const d = sf.size_m * 0.8;
      s.set(d, d, d);
      m.compose(p, q, s);
      mesh.setMatrixAt(i, m);
      if (tint) col.copy(tint);
      else col.setRGB(sf.rgb[0] / 255, sf.rgb[1] / 255, sf.rgb[2] / 255, THREE.SRGBColorSpace);
      mesh.setColorAt(i, col);
      if (normals) {
        const len = Math.max(0.02, sf.size_m * 0.8);
        normals.set([p.x, p.y, p.z, p.x + n.x * len, p.y + n.y * len, p.z + n.z * len], i * 6);
      }
    });
    mesh.instanceMatrix.needsUpdate = true;
    if (mesh.instanceColor) mesh.instanceColor.needsUpdate = true;
    const group = new THREE.Group();
    group.add(mesh);
    if (normals) {
      const g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.BufferAttribute(normals, 3));
      group.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0xd0d7de, transparent: true, opacity: 0.5 })));
    }
    if (matrix) { group.matrixAutoUpdate = false; group.matrix.copy(matrix); }
    this.root.add(group);
  }

  addPairs(pairs) {
    if (!pairs.length) return;
    const positions = new Float32Array(pairs.length * 6);
    pairs.forEach((p, i) => positions.set(p, i * 6));
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(positions, 3));
    this.root.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0xffd33d })));
  }

  rebuild() {
    if (!this.ok) return;
    this.clear();
    const { model, scene, assoc } = this.data;
    let text = "–";
    this.surfelCount = 0;
    this.placeholder.hidden = true;
    if (this.mode === "model") {
      this.root.matrixAutoUpdate = true;
      this.root.matrix.identity();
      this.root.rotation.set(0, 0, 0);
      if (!model) { this.placeholder.textContent = "waiting for the table model"; this.placeholder.hidden = false; }
      else {
        this.updateLevels(model.levels);
        const s = this.selected(model.levels);
        this.addSurfels(s);
        this.surfelCount = s.length;
        text = `model: ${s.length} surfels shown`;
      }
    } else {
      // Camera-frame data, shown z up.
      this.root.matrixAutoUpdate = false;
      this.root.matrix.copy(OPTICAL_TO_VIEW);
      if (!scene) {
        this.placeholder.textContent = "no camera frame yet: start a realtime carry";
        this.placeholder.hidden = false;
      } else {
        this.updateLevels(scene.levels);
        const s = this.selected(scene.levels);
        this.addSurfels(s, { opacity: this.mode === "assoc" ? 0.85 : 1 });
        this.surfelCount = s.length;
        text = `scene: ${s.length} surfels shown`;
        if (this.mode === "assoc") {
          if (assoc && assoc.tracked && model) {
            const T = new THREE.Matrix4().fromArray(assoc.T_camera_model).transpose();  // row-major
            const lv = this.level === -1 || this.level === null ? null : this.level;
            const modelSurfels = lv === null ? model.levels.flatMap((l) => l.surfels) : (model.levels[lv] || { surfels: [] }).surfels;
            this.addSurfels(modelSurfels, { tint: MODEL_TINT, opacity: 0.55, matrix: T });
            const pairs = lv === null ? assoc.levels.flatMap((l) => l.pairs) : (assoc.levels[lv] || { pairs: [] }).pairs;
            this.addPairs(pairs);
            text += `, ${pairs.length} associations (${assoc.matched} in all), log L ${assoc.log_likelihood.toFixed(0)}`;
          } else if (assoc && !assoc.tracked) {
            text += ", the robot is not tracking the table";
          }
        }
      }
    }
    this.countEl.textContent = text;
    this.fit();
    this.render();
  }

  // Frames the data the first time a mode shows some (and on a double click): around the
  // registered table when there is one, else around the bulk of the surfels (a scene
  // also holds far walls and floor).
  fit(force = false) {
    if ((!force && this.fitted[this.mode]) || !this.root.children.length) return;
    this.root.updateMatrixWorld(true);
    const points = [];
    const v = new THREE.Vector3(), m = new THREE.Matrix4();
    for (const group of this.root.children) {
      const mesh = group.children && group.children[0];
      if (!mesh || !mesh.isInstancedMesh) continue;
      for (let i = 0; i < mesh.count; i += Math.max(1, Math.floor(mesh.count / 400))) {
        mesh.getMatrixAt(i, m);
        points.push(v.setFromMatrixPosition(m).applyMatrix4(mesh.matrixWorld).clone());
      }
    }
    if (!points.length) return;
    const { assoc, model } = this.data;
    // In associations mode, framed for good once the registered table is known.
    this.fitted[this.mode] = this.mode !== "assoc" || !!(assoc && assoc.tracked && model);
    let centre, radius;
    if (this.mode === "assoc" && assoc && assoc.tracked && model) {
      // The table model's centre, moved by the registered pose into the view frame.
      const all = model.levels.flatMap((l) => l.surfels);
      const box = new THREE.Box3();
      for (const sf of all) box.expandByPoint(v.fromArray(sf.mean));
      const T = new THREE.Matrix4().fromArray(assoc.T_camera_model).transpose();
      centre = box.getCenter(new THREE.Vector3()).applyMatrix4(T).applyMatrix4(OPTICAL_TO_VIEW);
      radius = Math.max(0.4, box.getSize(new THREE.Vector3()).length() * 0.6);
    } else {
      const median = (k) => points.map((p) => p[k]).sort((a, b) => a - b)[Math.floor(points.length / 2)];
      centre = new THREE.Vector3(median("x"), median("y"), median("z"));
      const d = points.map((p) => p.distanceTo(centre)).sort((a, b) => a - b);
      radius = Math.max(0.3, d[Math.floor(d.length * 0.8)]);
    }
    this.controls.target.copy(centre);
    const dir = this.mode === "model" ? new THREE.Vector3(-1, -1.3, 1.1) : new THREE.Vector3(-1.6, 0.6, 1.0);
    this.camera.position.copy(centre).add(dir.normalize().multiplyScalar(radius * 2.4));
    this.camera.near = radius / 100; this.camera.far = radius * 40;
    this.camera.updateProjectionMatrix();
    this.controls.update();
  }
}
