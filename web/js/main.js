// Wires the dashboard: REST for what is fixed or requested, the /ws socket for what is
// live (topics "telemetry", "task", "heartbeat").
import { getJson } from "./api.js";
import { Live } from "./ws.js";
import { MapView } from "./map.js";
import { CameraView } from "./camera.js";
import { ActivationHeatmap } from "./compliance.js";
import { Plots, WINDOW_S } from "./plots.js";
import { SurfelView } from "./surfels.js";
import { TaskPanel, setPhaseSchema } from "./tasks.js";
import { TaskReplay } from "./replay.js";

const $ = (id) => document.getElementById(id);

const map = new MapView($("map"), $("map-title"));
const camera = new CameraView($("cam-rgb"), $("cam-depth"), $("cam-info"),
                              { rgb: $("cam-rgb-ph"), depth: $("cam-depth-ph") });
const heat = new ActivationHeatmap($("activation"));
const plots = new Plots($("plots"));
$("plot-window").textContent = WINDOW_S;
const surfels = new SurfelView({
  container: $("surfel-view"), placeholder: $("surfel-ph"), countEl: $("surfel-count"),
  levelSelect: $("surfel-level"), normalsBox: $("surfel-normals"), liveBox: $("surfel-live"),
  modeInputs: document.querySelectorAll("input[name=surfel-map]"),
});
const tasks = new TaskPanel({
  carryForm: $("carry-form"), carryParcours: $("carry-parcours"), start: $("carry-start"), cancel: $("carry-cancel"),
  carryMsg: $("carry-msg"), expForm: $("exp-form"), expParcours: $("exp-parcours"), expStart: $("exp-start"),
  expMsg: $("exp-msg"), curId: $("cur-id"), curState: $("cur-state"), curDetail: $("cur-detail"),
  curProgress: $("cur-progress"), timeline: $("timeline"), timelineLegend: $("timeline-legend"),
  history: $("history"), histTotal: $("hist-total"), t1Id: $("t1-id"), t1Title: $("t1-title"), t1Body: $("t1-body"),
}, { onParcours: (p) => map.setParcours(p), onSelect: (task) => replay.show(task) });
const replay = new TaskReplay({
  title: $("replay-title"), map: $("replay-map"), mapTitle: $("replay-map-title"), plots: $("replay-plots"),
  slider: $("replay-slider"), time: $("replay-time"), csv: $("replay-csv"),
}, (ref) => tasks.loadParcours(ref));

const header = { conn: $("conn"), task: $("hdr-task"), phase: $("hdr-phase"), time: $("hdr-time"),
                 tracker: $("hdr-tracker"), version: $("hdr-version") };

let telemetryCount = 0;
let serverReady = false;

function onTelemetry(t) {
  telemetryCount++;
  if (!serverReady) { serverReady = true; surfels.serverReady(); }
  header.task.textContent = t.task ? `#${t.task}` : "–";
  header.phase.textContent = t.phase;
  if (t.idle) {
    header.time.textContent = t.queued ? `${t.queued} queued` : "–";
    header.tracker.textContent = "–";
  } else {
    header.time.textContent = `${t.t.toFixed(1)} s`;
    const tr = t.tracker;
    header.tracker.textContent = t.table.tracked && !tr.lost
      ? `${tr.matched_surfels} matched, ${tr.cycle_ms.toFixed(1)} ms` : (tr.lost ? "lost" : "–");
    heat.update(t.arms.left.activation, t.arms.right.activation);
    camera.update(t);
  }
  map.update(t);
  plots.update(t);
  surfels.update(t);
  tasks.telemetry(t);
}

function onMessage(msg) {
  if (msg.topic === "telemetry") onTelemetry(msg);
  else if (msg.topic === "task") tasks.taskEvent(msg);
}

async function loadStatic() {
  const [version, robot, schema] = await Promise.all(
    [getJson("/api/version"), getJson("/api/robot"), getJson("/api/schema")]);
  header.version.textContent = version.version;
  setPhaseSchema(schema);
  map.setRobot(robot);
  replay.setRobot(robot);
  plots.build(robot);
  heat.setNames(robot.arms.joints, robot.arms.task_dims);
  await tasks.init();
}

let loaded = false;
const live = new Live({
  onMessage,
  onState: (state) => {
    header.conn.dataset.state = state;
    header.conn.textContent = state === "open" ? "live" : state === "closed" ? "disconnected, retrying" : "connecting";
    if (state === "open") {
      // First connection, or the server came back: what it holds may have changed.
      const first = !loaded;
      loaded = true;
      loadStatic().catch((e) => { tasks.message("carry", `server: ${e.message}`, true); });
      if (!first) {
        tasks.scheduleHistory();
        surfels.frameStamp = null;  // a restarted server has no camera frame until a new task
      }
    }
  },
});
live.start();

// For the browser test and for curious engineers in the console.
window.cocarry = {
  get state() {
    return {
      connection: header.conn.dataset.state,
      telemetry: telemetryCount,
      mapUpdates: map.updates,
      cameraFrames: camera.frames,
      surfels: surfels.surfelCount,
      surfelMode: surfels.mode,
      phaseChanges: tasks.phaseChanges,
      phases: tasks.phases.map((p) => p.phase),
      current: tasks.current ? { id: tasks.current.id, state: tasks.current.state, phase: tasks.current.phase } : null,
      replay: replay.state,
    };
  },
};
