// kiwi ui: the socket, the drawing, the run's buttons and the live view.
import { Plan } from "./plan.js";
import { startHandDriving } from "./hand.js";

const $ = (id) => document.getElementById(id);
const HEARTBEAT_MS = 100;
const TRAIL_POINTS = 4000;

const ui = {
  role: "connecting", state: "idle", world: null, frame: null,
  stroke: [], strokeT0: 0, drawing: false, checked: null, track: null,
  trails: { truth: [], odometry: [] }, run: 0,
  frames: 0, fps: 0, fpsWindow: [],
  seen: { detourShown: false, sonarShown: 0, framesReceived: 0 },
};
window.kiwi = ui;  // read by the browser tests and the benchmark

const plan = new Plan($("canvas"));
const proto = location.protocol === "https:" ? "wss" : "ws";
const socket = new WebSocket(`${proto}://${location.host}/ws`);

function send(message) { if (socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify(message)); }
ui.send = send;  // what the page's buttons send, reachable for the tests (a watcher's refused Go)
ui.toPx = (x, y) => plan.toPx(x, y);  // world metres to canvas pixels, for the tests' mouse strokes

socket.addEventListener("message", (event) => {
  const m = JSON.parse(event.data);
  switch (m.type) {
    case "hello": ui.role = m.role; ui.world = m.world; plan.setBounds(m.world.bounds); break;
    case "role": ui.role = m.role; break;
    case "status":
      ui.role = m.role; ui.state = m.state;
      if (m.run !== ui.run) { ui.run = m.run; ui.trails = { truth: [], odometry: [] }; $("events").replaceChildren(); }
      $("claim").hidden = !(m.role === "watcher" && !m.driver_present);
      showSummary(m.summary);
      break;
    case "frame": onFrame(m); break;
    case "events": m.items.forEach(addEvent); break;
    case "checked":
      ui.checked = m.points; ui.track = m.points; $("reason").textContent = "";
      $("track-info").textContent = `track ${m.length_m} m, ${m.duration_s} s, ${m.n_points} points`;
      break;
    case "track": ui.track = m.points; break;
    case "refused": ui.checked = null; $("reason").textContent = m.reason; break;
    case "error": $("reason").textContent = m.message; break;
    case "ack": break;
  }
  refresh();
});
socket.addEventListener("close", () => { ui.role = "disconnected"; refresh(); });

setInterval(() => { if (ui.role === "driver") send({ type: "heartbeat" }); }, HEARTBEAT_MS);

function onFrame(f) {
  if (f.run !== ui.run) return;
  ui.frame = f; ui.frames++; ui.seen.framesReceived++;
  const now = performance.now();
  ui.fpsWindow.push(now);
  while (ui.fpsWindow.length && now - ui.fpsWindow[0] > 1000) ui.fpsWindow.shift();
  ui.fps = ui.fpsWindow.length;
  if (f.truth) push(ui.trails.truth, f.truth);
  push(ui.trails.odometry, f.odometry);
  showLive(f);
}

function push(trail, pose) { trail.push([pose[0], pose[1]]); if (trail.length > TRAIL_POINTS) trail.shift(); }

function cell(text) { const td = document.createElement("td"); td.textContent = text; return td; }

function showLive(f) {
  const rows = f.sonar.map((s, i) => {
    const tr = document.createElement("tr");
    tr.append(cell(`${i + 1}`), cell(s.range_m === null ? (s.age_s === null ? "–" : "no echo") : `${s.range_m.toFixed(2)} m`),
              cell(s.age_s === null ? "" : `${s.age_s.toFixed(2)} s`));
    return tr;
  });
  $("sonar").tBodies[0].replaceChildren(...rows);
  ui.seen.sonarShown = Math.max(ui.seen.sonarShown, f.sonar.filter((s) => s.range_m !== null).length);
  $("wheels").tBodies[0].replaceChildren(...f.targets.map((t, i) => {
    const tr = document.createElement("tr");
    const measured = f.measured_wheel_speeds_m_s ? f.measured_wheel_speeds_m_s[i] : null;
    tr.append(cell(`${i + 1}`), cell(`${t}`), cell(f.wheel_speeds_m_s[i].toFixed(3)), cell(measured === null ? "–" : measured.toFixed(3)));
    return tr;
  }));
  const l = f.link;
  if (l) $("link").textContent = `latency ${l.latency_ms ?? "–"} ms, lost ${l.lost_states} states / ${l.lost_frames} frames, ` +
                                 `CRC errors ${l.crc_errors}, ${l.states} states (${l.rejected_states} implausible refused)`;
  const p = f.truth || f.odometry;
  $("pose").textContent = `t ${f.t_s.toFixed(2)} s, mode ${f.mode}` + (f.truth ? `, truth (${p[0].toFixed(2)}, ${p[1].toFixed(2)})` : "") +
                          `, odometry (${f.odometry[0].toFixed(2)}, ${f.odometry[1].toFixed(2)})` +
                          (f.clearance_m !== null && f.clearance_m !== undefined ? `, clearance ${f.clearance_m.toFixed(2)} m` : "") +
                          (f.collisions !== undefined ? `, collisions ${f.collisions}` : "");
  const detour = f.mode === "detour";
  $("suspended").hidden = !detour;
  if (detour) ui.seen.detourShown = true;
}

function addEvent(e) {
  const li = document.createElement("li");
  li.className = e.source;
  const d = e.detail || {};
  const text = e.kind === "stop" && d.reason ? `safe stop: ${d.reason}` :
    e.kind === "ended" ? `run ended: ${d.stopped_by || d.error || ""}` :
    `${e.kind}${Object.keys(d).length ? " " + JSON.stringify(d) : ""}`;
  li.textContent = `${e.t_s.toFixed(2)} s  ${text}`;
  li.dataset.kind = e.kind;
  $("events").append(li);
  $("events").scrollTop = $("events").scrollHeight;
}

function showSummary(s) {
  const box = $("summary");
  if (!s) { box.replaceChildren(); return; }
  const dl = document.createElement("dl");
  const keys = ["kind", "error", "stopped_by", "duration_s", "detours", "rejoins", "safe_stops", "collisions", "min_clearance_cm", "final_error_cm"];
  for (const k of keys) if (s[k] !== undefined) { const dt = document.createElement("dt"), dd = document.createElement("dd"); dt.textContent = k; dd.textContent = s[k]; dl.append(dt, dd); }
  if (s.loop && s.loop.period_ms) { const dt = document.createElement("dt"), dd = document.createElement("dd"); dt.textContent = "loop period ms"; dd.textContent = `${s.loop.period_ms.median} median, ${s.loop.period_ms.p99} p99`; dl.append(dt, dd); }
  const links = [];
  if (s.kind !== "hand") {
    for (const [href, text] of [["/api/run/log.jsonl", "the run's JSONL log"], ["/api/run/plot.png", "its PNG plot"]]) {
      const a = document.createElement("a"); a.href = `${href}?run=${ui.run}`; a.textContent = text; a.download = ""; links.push(a, " ");
    }
  }
  box.replaceChildren(dl, ...links);
}

function refresh() {
  const driver = ui.role === "driver", idle = ui.state === "idle", active = !idle;
  $("role").textContent = ui.role; $("role").className = "badge " + ui.role;
  $("state").textContent = ui.state; $("state").className = "badge " + ui.state;
  $("go").disabled = !(driver && idle && ui.checked);
  $("pause").disabled = !(driver && active);
  $("pause").textContent = ui.state === "paused" ? "Resume" : "Pause";
  $("stop").disabled = !(driver && active);
  $("save-json").disabled = $("save-csv").disabled = ui.stroke.length < 2;
  $("hand").disabled = $("sweep").disabled = !(driver && idle);
}

// ---- drawing: pointer events, sampled as the paper records a finger (pixel positions while it slides)
const canvas = $("canvas");
canvas.addEventListener("pointerdown", (e) => {
  if (ui.role !== "driver" || ui.state !== "idle") return;
  canvas.setPointerCapture(e.pointerId);
  ui.drawing = true; ui.stroke = [[e.offsetX, e.offsetY, 0]]; ui.strokeT0 = e.timeStamp; ui.checked = null;
  ui.strokeScale = plan.scaleMPerPx;
});
canvas.addEventListener("pointermove", (e) => {
  if (!ui.drawing) return;
  const events = e.getCoalescedEvents ? e.getCoalescedEvents() : [e];
  for (const c of events.length ? events : [e]) ui.stroke.push([c.offsetX, c.offsetY, Math.round(c.timeStamp - ui.strokeT0)]);
});
function endStroke() {
  if (!ui.drawing) return;
  ui.drawing = false;
  send({ type: "stroke", points_px: ui.stroke.map(([x, y]) => [x, y]), scale_m_per_px: ui.strokeScale });
  refresh();
}
canvas.addEventListener("pointerup", endStroke);
canvas.addEventListener("pointercancel", endStroke);

// ---- buttons and keys
$("go").addEventListener("click", () => send({ type: "go", speed_m_s: Number($("speed").value) }));
$("pause").addEventListener("click", () => send({ type: ui.state === "paused" ? "resume" : "pause" }));
$("stop").addEventListener("click", () => send({ type: "stop" }));
$("estop").addEventListener("click", () => send({ type: "estop" }));
$("claim").addEventListener("click", () => send({ type: "claim" }));
$("clear").addEventListener("click", () => { ui.stroke = []; ui.checked = null; $("reason").textContent = ""; $("track-info").textContent = ""; refresh(); });
$("show-true").addEventListener("change", () => {});
$("hand").addEventListener("click", () => send({ type: "hand" }));
$("sweep").addEventListener("click", () => send({ type: "sweep" }));

document.addEventListener("keydown", (e) => {  // the space bar is the emergency stop, wherever the focus is
  if (e.code === "Space") { e.preventDefault(); send({ type: "estop" }); }
});
startHandDriving(ui, send, HEARTBEAT_MS);

function download(name, text, type) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type })); a.download = name; a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}
$("save-json").addEventListener("click", () => download("stroke.json", JSON.stringify({
  points: ui.stroke.map(([x, y]) => [x, y]), units: "px", scale_m_per_px: ui.strokeScale }, null, 1), "application/json"));
$("save-csv").addEventListener("click", () => download("stroke.csv",
  `# scale_m_per_px = ${ui.strokeScale}\nx_px,y_px,t_ms\n` + ui.stroke.map((p) => p.join(",")).join("\n") + "\n", "text/csv"));
$("load").addEventListener("change", async (e) => {
  const file = e.target.files[0];
  if (!file) return;
  ui.stroke = [];
  send({ type: "load", name: file.name, text: await file.text() });
  e.target.value = "";
});
window.addEventListener("resize", () => plan.resize());

// ---- the view, redrawn every animation frame
function draw() {
  const w = ui.world;
  plan.clear(); plan.grid();
  if (w) {
    plan.walls(w.walls);
    for (const o of w.mapped_obstacles) plan.obstacle(o, "#444", "rgba(60,60,60,0.25)");
    if ($("show-true").checked) for (const o of w.true_obstacles) plan.obstacle(o, "#7a2e2e", "rgba(160,60,60,0.18)", [5, 4]);
    if (!ui.frame) plan.robot(w.start, w.robot.radius_m, "#20303f", "rgba(32,48,63,0.15)");
  }
  plan.pixels(ui.stroke, "rgba(120,120,120,0.7)");
  const f = ui.frame;
  const detour = f && f.mode === "detour";
  if (ui.track) plan.polyline(ui.track, detour ? "rgba(30,90,200,0.35)" : "#1e5ac8", 2.5, detour ? [8, 6] : []);
  if (f) {
    for (const o of f.obstacles || []) plan.circle(o[0], o[1], o[2], "#c8102e", "rgba(200,16,46,0.12)");
    if (f.detour) plan.polyline(f.detour, "#e07b00", 3);
    for (const [x, y] of f.scan || []) plan.circle(x, y, 0.012, "#005f8a", "#005f8a");
    plan.polyline(ui.trails.odometry, "#7f8c99", 1.5, [4, 3]);
    plan.polyline(ui.trails.truth, "#2d7d46", 2);
    plan.cones(f.localized || f.odometry, w.robot, f.sonar);
    plan.circle(f.reference[0], f.reference[1], 0.02, "#1e5ac8", "#1e5ac8");
    plan.robot(f.odometry, w.robot.radius_m, "#7f8c99", null);
    if (f.localized) plan.robot(f.localized, w.robot.radius_m, "#6a5acd", null);
    if (f.truth) plan.robot(f.truth, w.robot.radius_m, "#2d7d46", "rgba(45,125,70,0.2)");
  }
  $("fps").textContent = `${ui.fps} frames/s`;
  requestAnimationFrame(draw);
}
requestAnimationFrame(draw);
refresh();
