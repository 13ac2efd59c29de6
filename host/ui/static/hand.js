// Driving by hand: the arrow keys and Q/E, or the round pad; the twist is repeated every period
// while held (the server's deadman zeroes a twist that is not).
const $ = (id) => document.getElementById(id);

export function startHandDriving(ui, send, periodMs) {
  const ROTATE_RAD_S = 1.0;
  const keys = new Set();
  const pad = { active: false, vx: 0, vy: 0 };
  const DRIVE_KEYS = { ArrowUp: [1, 0, 0], ArrowDown: [-1, 0, 0], ArrowLeft: [0, 1, 0], ArrowRight: [0, -1, 0], KeyQ: [0, 0, 1], KeyE: [0, 0, -1] };
  function twist() {
    const speed = Math.min(Number($("speed").value) || 0, ui.world ? ui.world.robot.max_speed_m_s : 0);
    const rate = Math.min(ROTATE_RAD_S, ui.world ? ui.world.robot.max_yaw_rate_rad_s : 0);
    let vx = pad.vx * speed, vy = pad.vy * speed, wz = 0;
    for (const k of keys) { const [a, b, c] = DRIVE_KEYS[k]; vx += a * speed; vy += b * speed; wz += c * rate; }
    const norm = Math.hypot(vx, vy);
    if (norm > speed && norm > 0) { vx *= speed / norm; vy *= speed / norm; }
    return { vx, vy, wz };
  }
  let wasDriving = false;
  setInterval(() => {
    if (ui.role !== "driver" || !ui.frame || ui.frame.kind !== "hand" || ui.state === "idle") return;
    const driving = keys.size > 0 || pad.active;
    if (driving || wasDriving) { const t = twist(); send({ type: "drive", vx_m_s: t.vx, vy_m_s: t.vy, wz_rad_s: t.wz }); }
    wasDriving = driving;
  }, periodMs);
  document.addEventListener("keydown", (e) => {
    if (e.code in DRIVE_KEYS && e.target.tagName !== "INPUT") { e.preventDefault(); keys.add(e.code); }
  });
  document.addEventListener("keyup", (e) => keys.delete(e.code));
  window.addEventListener("blur", () => keys.clear());
  const padCanvas = $("pad");
  function padMove(e) {
    const r = padCanvas.getBoundingClientRect(), R = r.width / 2;
    let dx = (e.clientX - r.left - R) / R, dy = (e.clientY - r.top - R) / R;
    const n = Math.hypot(dx, dy); if (n > 1) { dx /= n; dy /= n; }
    pad.vx = -dy; pad.vy = -dx;  // up the screen is the robot's forward, left its left
  }
  padCanvas.addEventListener("pointerdown", (e) => { padCanvas.setPointerCapture(e.pointerId); pad.active = true; padMove(e); });
  padCanvas.addEventListener("pointermove", (e) => { if (pad.active) padMove(e); });
  for (const end of ["pointerup", "pointercancel"]) padCanvas.addEventListener(end, () => { pad.active = false; pad.vx = pad.vy = 0; });
}
