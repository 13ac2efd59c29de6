// The plan: world metres <-> canvas pixels, and drawing everything the page knows onto the canvas.

export class Plan {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.bounds = { x_min_m: -3, x_max_m: 3, y_min_m: -2, y_max_m: 2 };
    this.resize();
  }

  setBounds(bounds) { this.bounds = bounds; this.resize(); }

  resize() {
    const rect = this.canvas.getBoundingClientRect();
    const ratio = window.devicePixelRatio || 1;
    this.width = rect.width; this.height = rect.height;
    this.canvas.width = Math.round(rect.width * ratio); this.canvas.height = Math.round(rect.height * ratio);
    this.ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    const b = this.bounds, margin = 24;
    // One scale for both axes: a metre is as long across as it is up.
    this.ppm = Math.min((this.width - 2 * margin) / (b.x_max_m - b.x_min_m), (this.height - 2 * margin) / (b.y_max_m - b.y_min_m));
    this.ox = margin + ((this.width - 2 * margin) - this.ppm * (b.x_max_m - b.x_min_m)) / 2 - this.ppm * b.x_min_m;
    this.oy = margin + ((this.height - 2 * margin) - this.ppm * (b.y_max_m - b.y_min_m)) / 2 + this.ppm * b.y_max_m;
  }

  toPx(x, y) { return [this.ox + this.ppm * x, this.oy - this.ppm * y]; }
  get scaleMPerPx() { return 1 / this.ppm; }

  clear() { this.ctx.clearRect(0, 0, this.width, this.height); }

  grid() {
    const c = this.ctx, b = this.bounds;
    c.lineWidth = 1; c.font = "11px system-ui"; c.fillStyle = "#8a95a1";
    for (let x = Math.ceil(b.x_min_m * 2) / 2; x <= b.x_max_m + 1e-9; x += 0.5) {
      const [px] = this.toPx(x, 0);
      c.strokeStyle = Number.isInteger(x) ? "#c9d0d8" : "#eceff2";
      c.beginPath(); c.moveTo(px, this.toPx(0, b.y_max_m)[1]); c.lineTo(px, this.toPx(0, b.y_min_m)[1]); c.stroke();
      if (Number.isInteger(x)) c.fillText(`${x} m`, px + 2, this.toPx(0, b.y_min_m)[1] - 3);
    }
    for (let y = Math.ceil(b.y_min_m * 2) / 2; y <= b.y_max_m + 1e-9; y += 0.5) {
      const py = this.toPx(0, y)[1];
      c.strokeStyle = Number.isInteger(y) ? "#c9d0d8" : "#eceff2";
      c.beginPath(); c.moveTo(this.toPx(b.x_min_m, 0)[0], py); c.lineTo(this.toPx(b.x_max_m, 0)[0], py); c.stroke();
      if (Number.isInteger(y) && y > b.y_min_m) c.fillText(`${y} m`, this.toPx(b.x_min_m, 0)[0] + 2, py - 2);  // the bottom corner is the x axis's
    }
  }

  polyline(points, style, width = 2, dash = []) {
    if (!points || points.length < 2) return;
    const c = this.ctx;
    c.strokeStyle = style; c.lineWidth = width; c.setLineDash(dash);
    c.beginPath();
    points.forEach(([x, y], i) => { const [px, py] = this.toPx(x, y); i ? c.lineTo(px, py) : c.moveTo(px, py); });
    c.stroke(); c.setLineDash([]);
  }

  pixels(points, style, width = 1.5) {  // a stroke as drawn, in canvas pixels
    if (points.length < 2) return;
    const c = this.ctx;
    c.strokeStyle = style; c.lineWidth = width; c.beginPath();
    points.forEach(([x, y], i) => (i ? c.lineTo(x, y) : c.moveTo(x, y)));
    c.stroke();
  }

  circle(x, y, r, stroke, fill = null, dash = []) {
    const c = this.ctx, [px, py] = this.toPx(x, y);
    c.setLineDash(dash); c.beginPath(); c.arc(px, py, Math.max(1, r * this.ppm), 0, 2 * Math.PI);
    if (fill) { c.fillStyle = fill; c.fill(); }
    c.strokeStyle = stroke; c.lineWidth = 1.5; c.stroke(); c.setLineDash([]);
  }

  obstacle(o, stroke, fill, dash = []) {
    if (Array.isArray(o)) { this.circle(o[0], o[1], o[2], stroke, fill, dash); return; }
    const pts = o.polygon.concat([o.polygon[0]]);
    this.polyline(pts, stroke, 1.5, dash);
  }

  walls(segments) {
    for (const [x0, y0, x1, y1] of segments) this.polyline([[x0, y0], [x1, y1]], "#1d232a", 3);
  }

  robot(pose, radius, stroke, fill) {
    if (!pose) return;
    const [x, y, h] = pose;
    this.circle(x, y, radius, stroke, fill);
    this.polyline([[x, y], [x + radius * Math.cos(h), y + radius * Math.sin(h)]], stroke, 2);
  }

  cones(pose, robot, sonar) {
    if (!pose) return;
    const c = this.ctx, [x, y, h] = pose, half = (robot.sonar_cone_deg / 2) * Math.PI / 180;
    robot.sonar_angles_rad.forEach((a, i) => {
      const s = sonar ? sonar[i] : null, seen = s && s.range_m !== null;
      const range = seen ? s.range_m : robot.sonar_max_m;
      const sx = x + robot.sonar_mount_m * Math.cos(h + a), sy = y + robot.sonar_mount_m * Math.sin(h + a);
      const [px, py] = this.toPx(sx, sy);
      c.beginPath(); c.moveTo(px, py);
      // Canvas angles grow clockwise (y down): the world's angle is negated.
      c.arc(px, py, range * this.ppm, -(h + a) - half, -(h + a) + half);
      c.closePath();
      c.fillStyle = seen ? "rgba(0, 140, 200, 0.28)" : "rgba(0, 140, 200, 0.06)"; c.fill();
      if (seen) {
        c.fillStyle = "#005f8a"; c.font = "11px system-ui";
        const [lx, ly] = this.toPx(sx + (range + 0.08) * Math.cos(h + a), sy + (range + 0.08) * Math.sin(h + a));
        c.fillText(`${i + 1}: ${range.toFixed(2)}`, lx - 14, ly + 4);
      }
    });
  }
}
