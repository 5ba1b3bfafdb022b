// linkfit report viewer: a 3D replay of the fitted trial on a 2D canvas with a hand-written
// perspective projection (no WebGL, no library).
//
// Data: the JSON in <script id="replay-data">, written by src/report/page.rs:
//   t: times (s); up: [axis, sign] of the lab's vertical, guessed from the data;
//   segments [{name, parent}], joints [{name, parent, child, p}], markers / vmarkers
//   [{label, segment, p}], links [{segment, p}], plates [{corners, cop, f}] (with inverse
//   dynamics: corners 12 numbers in 0.1 mm, per frame the centre of pressure in 0.1 mm and the
//   ground reaction in 0.1 N, nulls when unloaded).
//   Point series p are flat [x, y, z, x, y, z, ...] in 0.1 mm, null when missing; a link's p is
//   12 numbers per frame: origin (0.1 mm) then the posture A row-major (units of 1e-4).
// Coordinates: lab (as in the file) -> view (z up, by the "up" choice) -> camera (orbit).
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("replay-data").textContent);
  var n = D.t.length;
  var canvas = document.getElementById("view");
  var ctx = canvas.getContext("2d");
  var $ = function (id) { return document.getElementById(id); };
  var stats = { framesDrawn: 0, frameCount: n };
  window.linkfitViewer = stats;

  var BG = "#fbfcfe";
  var SEG_COLOURS = ["#5c7cfa", "#20c997", "#fab005", "#f06595", "#845ef7", "#22b8cf", "#94d82d", "#ff922b"];
  var S = { frame: 0, time: n ? D.t[0] : 0, playing: false, speed: 1, yaw: -0.9, pitch: 0.3,
            dist: 3, up: D.up, follow: false, labels: false, axes: true };

  // ---- data access -------------------------------------------------------------------------
  function point(p, f) {                       // lab position of frame f, metres, or null
    var i = 3 * f;
    if (!p || p[i] === null || p[i] === undefined) return null;
    return [p[i] * 1e-4, p[i + 1] * 1e-4, p[i + 2] * 1e-4];
  }
  function pose(p, f) {                        // {o, A} with A row-major, or null
    var i = 12 * f;
    if (!p || p[i] === null || p[i] === undefined) return null;
    var A = [];
    for (var k = 0; k < 9; k++) A.push(p[i + 3 + k] * 1e-4);
    return { o: [p[i] * 1e-4, p[i + 1] * 1e-4, p[i + 2] * 1e-4], A: A };
  }
  function byName(list, key, name) {
    for (var i = 0; i < list.length; i++) if (list[i][key] === name) return list[i];
    return null;
  }

  // ---- lab -> view: a rotation that puts the chosen lab axis (with sign) up as view z ------
  var M = null;
  function setUp(axis, sign) {
    var e = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
    var s = sign < 0 ? -1 : 1;
    M = [e[(axis + 1) % 3], e[(axis + 2) % 3].map(function (v) { return v * s; }),
         e[axis].map(function (v) { return v * s; })];   // a cyclic permutation: det +1
    S.up = [axis, s];
    frameScene();
  }
  function toView(p) {
    return [M[0][0] * p[0] + M[0][1] * p[1] + M[0][2] * p[2],
            M[1][0] * p[0] + M[1][1] * p[1] + M[1][2] * p[2],
            M[2][0] * p[0] + M[2][1] * p[1] + M[2][2] * p[2]];
  }

  // ---- scene bounds (sampled frames) and floor level ------------------------------------------
  var B = { lo: [0, 0, 0], hi: [1, 1, 1], centre: [0, 0, 0.5], size: 1, floor: 0 };
  function frameScene() {
    var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    var step = Math.max(1, Math.floor(n / 300));
    var all = D.markers.concat(D.vmarkers, D.joints);
    for (var f = 0; f < n; f += step) {
      for (var m = 0; m < all.length; m++) {
        var p = point(all[m].p, f);
        if (!p) continue;
        p = toView(p);
        for (var k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); }
      }
    }
    if (!isFinite(lo[0])) { lo = [-0.5, -0.5, 0]; hi = [0.5, 0.5, 1]; }
    B.lo = lo; B.hi = hi;
    B.centre = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
    B.size = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 0.3);
    // A floor at the lab's zero when the lowest point is close above it, else under the lowest point.
    B.floor = lo[2] > -0.05 && lo[2] < 0.3 ? 0 : lo[2];
    // Walking over ground: follow the body when it travels far compared with its height.
    var travel = Math.max(hi[0] - lo[0], hi[1] - lo[1]);
    S.follow = travel > 2.5 * Math.max(hi[2] - lo[2], 0.3);
    $("follow").checked = S.follow;
    resetView();
  }
  function resetView() {
    S.yaw = -0.9; S.pitch = 0.25;
    S.dist = 2.0 * (S.follow ? Math.max(B.hi[2] - B.lo[2], 0.5) : B.size) + 0.4;
  }

  // ---- camera: orbit about a target; returns [sx, sy, depth] or null behind the camera ------
  var W = 0, H = 0, F = 1, T = [0, 0, 0], cam = null;
  function setCamera() {
    cam = { cy: Math.cos(S.yaw), sy: Math.sin(S.yaw), cp: Math.cos(S.pitch), sp: Math.sin(S.pitch) };
  }
  function project(p) {
    var x = p[0] - T[0], y = p[1] - T[1], z = p[2] - T[2];
    var x1 = cam.cy * x + cam.sy * y, y1 = -cam.sy * x + cam.cy * y;     // yaw about view z
    var depth = S.dist + cam.cp * y1 - cam.sp * z;                          // forward (0, cp, -sp)
    var up = cam.sp * y1 + cam.cp * z;                                      // camera up (0, sp, cp)
    if (depth < 0.05) return null;
    return [W / 2 + F * x1 / depth, H / 2 - F * up / depth, depth];
  }
  function line(a, b, colour, width) {
    var p = project(a), q = project(b);
    if (!p || !q) return;
    ctx.strokeStyle = colour; ctx.lineWidth = width;
    ctx.beginPath(); ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); ctx.stroke();
  }
  function text(p3, s, colour) {
    var p = project(p3);
    if (!p) return;
    ctx.fillStyle = colour; ctx.fillText(s, p[0] + 6, p[1] - 6);
  }

  // ---- drawing -----------------------------------------------------------------------------
  function segmentColour(name) {
    for (var i = 0; i < D.segments.length; i++) if (D.segments[i].name === name) return SEG_COLOURS[i % SEG_COLOURS.length];
    return "#868e96";
  }
  function centroid(list, segment, f) {
    var c = [0, 0, 0], k = 0;
    for (var i = 0; i < list.length; i++) {
      if (list[i].segment !== segment) continue;
      var p = point(list[i].p, f);
      if (p) { c[0] += p[0]; c[1] += p[1]; c[2] += p[2]; k++; }
    }
    return k ? [c[0] / k, c[1] / k, c[2] / k] : null;
  }

  function drawFloor() {
    var step = 0.5, half = Math.ceil((S.follow ? 3 : B.size * 0.75 + 0.5) / step) * step;
    var cx = Math.round(T[0] / step) * step, cy = Math.round(T[1] / step) * step, z = B.floor;
    for (var v = -half; v <= half + 1e-9; v += step) {
      var major = Math.abs((cx + v) % 1) < 1e-6 ? "#d4d9e1" : "#e7eaef";
      line([cx + v, cy - half, z], [cx + v, cy + half, z], major, 1);
      line([cx - half, cy + v, z], [cx + half, cy + v, z], Math.abs((cy + v) % 1) < 1e-6 ? "#d4d9e1" : "#e7eaef", 1);
    }
    // Lab axes at the lab origin, drawn in lab coordinates, 0.3 m.
    var names = ["x", "y", "z"], colours = ["#e03131", "#2f9e44", "#1971c2"];
    var o = toView([0, 0, 0]);
    for (var k = 0; k < 3; k++) {
      var e = [0, 0, 0]; e[k] = 0.3;
      var q = toView(e);
      line(o, q, colours[k], 2.5);
      ctx.font = "bold 12px system-ui, sans-serif";
      text(q, names[k], colours[k]);
    }
  }

  function draw() {
    var f = S.frame;
    ctx.setTransform(window.devicePixelRatio || 1, 0, 0, window.devicePixelRatio || 1, 0, 0);
    ctx.fillStyle = BG; ctx.fillRect(0, 0, W, H);
    ctx.lineCap = "round"; ctx.lineJoin = "round";
    setCamera();
    T = B.centre.slice();
    if (S.follow && n) {
      var root = D.links.length ? pose(D.links[0].p, f) : null;
      var r = root ? toView(root.o) : null;
      if (!r) { var c = D.markers.length ? centroid(D.markers, D.markers[0].segment, f) : null; r = c ? toView(c) : null; }
      if (r) { T[0] = r[0]; T[1] = r[1]; }
    }
    drawFloor();
    if (n) {
      drawPlates(f);
      drawLinks(f);
      drawPoints(f);
    } else {
      ctx.fillStyle = "#868e96"; ctx.font = "14px system-ui, sans-serif";
      ctx.fillText("no frames to replay", 16, 24);
    }
    stats.framesDrawn++;
  }

  // The stick figure: each segment from its proximal joint centre (or its origin) to each distal
  // joint centre (or, for a leaf, to the centroid of its v-markers), plus a thin outline through
  // its v-markers; then the local axes of every link.
  function drawLinks(f) {
    for (var s = 0; s < D.segments.length; s++) {
      var seg = D.segments[s].name, colour = segmentColour(seg);
      var link = byName(D.links, "segment", seg), ps = link ? pose(link.p, f) : null;
      var prox = null, distal = [];
      for (var j = 0; j < D.joints.length; j++) {
        var jp = point(D.joints[j].p, f);
        if (!jp) continue;
        if (D.joints[j].child === seg) prox = jp;
        if (D.joints[j].parent === seg) distal.push(jp);
      }
      if (!prox && ps) prox = ps.o;
      if (!distal.length) { var c = centroid(D.vmarkers, seg, f); if (c) distal.push(c); }
      var vm = [];
      for (var i = 0; i < D.vmarkers.length; i++) {
        if (D.vmarkers[i].segment !== seg) continue;
        var q = point(D.vmarkers[i].p, f);
        if (q) vm.push(toView(q));
      }
      ctx.globalAlpha = 0.35;
      for (i = 0; i < vm.length; i++) line(vm[i], vm[(i + 1) % vm.length], colour, 1.5);
      ctx.globalAlpha = 0.9;
      if (prox) for (i = 0; i < distal.length; i++) line(toView(prox), toView(distal[i]), colour, 7);
      ctx.globalAlpha = 1;
    }
    if (!S.axes) return;
    var colours = ["#e03131", "#2f9e44", "#1971c2"], len = 0.08;
    for (var l = 0; l < D.links.length; l++) {
      var p = pose(D.links[l].p, f);
      if (!p) continue;
      for (var k = 0; k < 3; k++) {                                 // column k of A: the link's axis k
        var tip = [p.o[0] + len * p.A[k], p.o[1] + len * p.A[3 + k], p.o[2] + len * p.A[6 + k]];
        line(toView(p.o), toView(tip), colours[k], 2.5);
      }
    }
  }

  // Force plates: outlines on the floor, and the ground reaction as an arrow from the centre
  // of pressure, 1 mm per newton.
  function drawPlates(f) {
    var plates = D.plates || [];
    for (var i = 0; i < plates.length; i++) {
      var c = plates[i].corners, q = [];
      for (var k = 0; k < 4; k++) q.push(toView([c[3 * k] * 1e-4, c[3 * k + 1] * 1e-4, c[3 * k + 2] * 1e-4]));
      for (k = 0; k < 4; k++) line(q[k], q[(k + 1) % 4], "#adb5bd", 2);
      var cop = point(plates[i].cop, f), fr = point(plates[i].f, f);
      if (!cop || !fr) continue;
      var tip = [cop[0] + fr[0], cop[1] + fr[1], cop[2] + fr[2]];   // point() of 0.1 N: 1 mm per N
      line(toView(cop), toView(tip), "#c92a2a", 3);
      var p = project(toView(cop));
      if (p) { ctx.fillStyle = "#c92a2a"; ctx.beginPath(); ctx.arc(p[0], p[1], 4, 0, 2 * Math.PI); ctx.fill(); }
    }
  }

  function drawPoints(f) {
    var i, p, q;
    ctx.font = "11px system-ui, sans-serif";
    for (i = 0; i < D.joints.length; i++) {                        // joint centres: violet discs
      p = point(D.joints[i].p, f);
      if (!p || !(q = project(toView(p)))) continue;
      ctx.fillStyle = "#7048e8"; ctx.strokeStyle = "#fff"; ctx.lineWidth = 1.5;
      ctx.beginPath(); ctx.arc(q[0], q[1], 5.5, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
      if (S.labels) text(toView(p), D.joints[i].name, "#5f3dc4");
    }
    for (i = 0; i < D.vmarkers.length; i++) {                      // v-markers: orange rings
      p = point(D.vmarkers[i].p, f);
      if (!p || !(q = project(toView(p)))) continue;
      ctx.strokeStyle = "#f76707"; ctx.lineWidth = 1.8;
      ctx.beginPath(); ctx.arc(q[0], q[1], 6, 0, 2 * Math.PI); ctx.stroke();
    }
    for (i = 0; i < D.markers.length; i++) {                       // markers: dark dots
      p = point(D.markers[i].p, f);
      if (!p || !(q = project(toView(p)))) continue;
      ctx.fillStyle = "#212529";
      ctx.beginPath(); ctx.arc(q[0], q[1], 3.2, 0, 2 * Math.PI); ctx.fill();
      if (S.labels) text(toView(p), D.markers[i].label, "#495057");
    }
  }

  // ---- time: playback, slider, clock and the plots' cursors ---------------------------------
  var cursors = [];
  var plots = document.querySelectorAll("svg[data-t0]");
  for (var i = 0; i < plots.length; i++) {
    var c = plots[i].querySelector("line.cursor");
    if (c) cursors.push({ el: c, t0: +plots[i].dataset.t0, t1: +plots[i].dataset.t1,
                          x0: +plots[i].dataset.x0, x1: +plots[i].dataset.x1 });
  }
  function frameAt(t) {                                              // last frame with time <= t
    var lo = 0, hi = n - 1;
    while (lo < hi) { var mid = (lo + hi + 1) >> 1; if (D.t[mid] <= t) lo = mid; else hi = mid - 1; }
    return lo;
  }
  function show(frame) {
    S.frame = Math.max(0, Math.min(n - 1, frame)) || 0;
    var t = n ? D.t[S.frame] : 0;
    $("slider").value = S.frame;
    // The file's frame number, as every output of linkfit numbers frames.
    var fileFrame = (D.first || 0) + S.frame * (D.step || 1);
    $("clock").textContent = t.toFixed(3) + " s · frame " + fileFrame;
    for (var i = 0; i < cursors.length; i++) {
      var c = cursors[i], x = c.x0 + (t - c.t0) / ((c.t1 - c.t0) || 1) * (c.x1 - c.x0);
      var inside = t >= c.t0 && t <= c.t1;
      c.el.setAttribute("x1", x); c.el.setAttribute("x2", x);
      c.el.style.visibility = inside ? "visible" : "hidden";
    }
    draw();
  }
  var last = null;
  function tick(now) {
    if (!S.playing) { last = null; return; }
    if (last !== null && n > 1) {
      S.time += (now - last) / 1000 * S.speed;
      if (S.time > D.t[n - 1]) S.time = D.t[0] + (S.time - D.t[n - 1]) % Math.max(D.t[n - 1] - D.t[0], 1e-6);
      show(frameAt(S.time));
    }
    last = now;
    requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    S.playing = on && n > 1;
    $("play").textContent = S.playing ? "Pause" : "Play";
    if (S.playing) { if (S.frame >= n - 1) S.time = D.t[0]; requestAnimationFrame(tick); }
  }

  // ---- input -------------------------------------------------------------------------------
  $("play").addEventListener("click", function () { setPlaying(!S.playing); });
  $("slider").addEventListener("input", function () {
    S.time = n ? D.t[+this.value] : 0; show(+this.value);
  });
  $("speed").addEventListener("change", function () { S.speed = +this.value || 1; });
  $("up").addEventListener("change", function () {
    var v = this.value.split(","); setUp(+v[0], +v[1]); show(S.frame);
  });
  $("follow").addEventListener("change", function () { S.follow = this.checked; resetView(); show(S.frame); });
  $("labels").addEventListener("change", function () { S.labels = this.checked; show(S.frame); });
  $("axes").addEventListener("change", function () { S.axes = this.checked; show(S.frame); });
  var drag = null;
  canvas.addEventListener("pointerdown", function (e) { drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointerup", function () { drag = null; });
  canvas.addEventListener("pointermove", function (e) {
    if (!drag) return;
    S.yaw -= (e.clientX - drag[0]) * 0.008;
    S.pitch = Math.max(-1.45, Math.min(1.45, S.pitch + (e.clientY - drag[1]) * 0.008));
    drag = [e.clientX, e.clientY];
    show(S.frame);
  });
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    S.dist = Math.max(0.3, Math.min(100, S.dist * Math.exp(e.deltaY * 0.001)));
    show(S.frame);
  }, { passive: false });
  canvas.addEventListener("dblclick", function () { resetView(); show(S.frame); });
  document.addEventListener("keydown", function (e) {
    if (e.target && /INPUT|SELECT|BUTTON/.test(e.target.tagName) && e.key !== " ") return;
    if (e.key === " ") { e.preventDefault(); setPlaying(!S.playing); }
    else if (e.key === "ArrowRight") { setPlaying(false); show(S.frame + 1); S.time = D.t[S.frame] || 0; }
    else if (e.key === "ArrowLeft") { setPlaying(false); show(S.frame - 1); S.time = D.t[S.frame] || 0; }
  });

  // ---- size: the canvas follows its box, at the screen's pixel density ----------------------
  function resize() {
    var dpr = window.devicePixelRatio || 1, r = canvas.getBoundingClientRect();
    W = Math.max(200, r.width); H = Math.max(200, r.height);
    canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
    F = 0.9 * Math.min(W, H) / Math.tan(0.4);                         // ~46° field of view
    show(S.frame);
  }
  window.addEventListener("resize", resize);

  // The up choice: the data's guess, shown in the selector.
  $("up").value = D.up[0] + "," + (D.up[1] < 0 ? -1 : 1);
  setUp(D.up[0], D.up[1]);
  resize();
  setPlaying(true);
})();
