// osclab's report.html: the animations of each experiment's runs, their time slider, play/pause,
// speed, and the plots' cursors. The runs are the JSON in #osclab-runs (report/animation.hpp
// says what it holds); nothing is fetched. The URL's hash "#t=1.5" sets every slider to 1.5 s.
(function () {
  "use strict";
  var COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2"];
  var SCALE = 1e4;  // positions come as whole multiples of 0.1 mm
  var data = JSON.parse(document.getElementById("osclab-runs").textContent);

  // The mapping of a 2-D viewport [x0, x1] x [y0, y1] onto a W x H canvas with one scale for both
  // axes, centred: px = ox + s (x - x0), py = oy + s (y1 - y); s = min(W / (x1 - x0), H / (y1 - y0)).
  function transform(vp, W, H) {
    var s = Math.min(W / (vp[1] - vp[0]), H / (vp[3] - vp[2]));
    var ox = (W - s * (vp[1] - vp[0])) / 2, oy = (H - s * (vp[3] - vp[2])) / 2;
    return function (x, y) { return [ox + s * (x - vp[0]), oy + s * (vp[3] - y)]; };
  }

  // The index k of the last frame at or before t, and how far t is towards frame k + 1.
  function frameAt(times, t) {
    var lo = 0, hi = times.length - 1;
    if (hi < 0) return null;
    if (t <= times[0]) return [0, 0];
    if (t >= times[hi]) return [hi, 0];
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (times[mid] <= t) lo = mid; else hi = mid; }
    return [lo, (t - times[lo]) / (times[lo + 1] - times[lo])];
  }

  // Point i of frame f of a flat, frame-major array with `dim` values per point.
  function point(flat, perFrame, dim, f, i) {
    var p = [], at = f * perFrame + i * dim;
    for (var d = 0; d < dim; ++d) p.push(flat[at + d] / SCALE);
    return p;
  }
  function lerp(a, b, u) { var p = []; for (var d = 0; d < a.length; ++d) p.push(a[d] + (b[d] - a[d]) * u); return p; }

  function Section(el, runs) {
    var self = this;
    this.el = el;
    this.sims = runs.simulations;
    this.duration = runs.duration || 0;
    this.canvas = el.querySelector("canvas.arm");
    this.slider = el.querySelector("input.time");
    this.clock = el.querySelector("output.clock");
    this.playButton = el.querySelector("button.play");
    this.speed = el.querySelector("select.speed");
    this.azimuth = el.querySelector("input.azimuth");
    this.elevation = el.querySelector("input.elevation");
    this.cursors = Array.prototype.slice.call(el.querySelectorAll("svg.plot"));
    this.dim = +this.canvas.getAttribute("data-dim");
    var vp = this.canvas.getAttribute("data-viewport");
    this.viewport = vp ? vp.split(" ").map(Number) : null;
    this.visible = this.sims.map(function () { return true; });
    this.t = 0;
    this.playing = false;
    Array.prototype.forEach.call(el.querySelectorAll(".legend input[type=checkbox]"), function (box) {
      box.addEventListener("change", function () {
        var r = +box.getAttribute("data-run");
        self.visible[r] = box.checked;
        Array.prototype.forEach.call(el.querySelectorAll("svg.plot .run-" + r), function (c) { c.style.display = box.checked ? "" : "none"; });
        self.draw();
      });
    });
    this.slider.addEventListener("input", function () { self.pause(); self.setTime(+self.slider.value); });
    this.playButton.addEventListener("click", function () { if (self.playing) self.pause(); else self.play(); });
    if (this.azimuth) {
      this.azimuth.addEventListener("input", function () { self.draw(); });
      this.elevation.addEventListener("input", function () { self.draw(); });
      this.dragRotate();
    }
    window.addEventListener("resize", function () { self.resize(); });
    this.resize();
  }

  Section.prototype.resize = function () {
    var W = this.canvas.clientWidth || 600, aspect = 0.75;
    if (this.viewport) aspect = (this.viewport[3] - this.viewport[2]) / (this.viewport[1] - this.viewport[0]);
    aspect = Math.max(0.35, Math.min(1, aspect));
    var H = Math.round(W * aspect), dpr = window.devicePixelRatio || 1;
    this.canvas.style.height = H + "px";
    this.canvas.width = Math.round(W * dpr);
    this.canvas.height = Math.round(H * dpr);
    this.W = W; this.H = H; this.dpr = dpr;
    this.draw();
  };

  Section.prototype.setTime = function (t) {
    this.t = Math.max(0, Math.min(this.duration, t));
    this.slider.value = String(this.t);
    this.clock.textContent = "t = " + this.t.toFixed(3) + " s";
    this.cursors.forEach(function (svg) {
      var x0 = +svg.getAttribute("data-x0"), x1 = +svg.getAttribute("data-x1"), t1 = +svg.getAttribute("data-t1");
      var x = x0 + (x1 - x0) * Math.min(1, this.t / t1);
      var line = svg.querySelector("line.cursor");
      line.setAttribute("x1", x); line.setAttribute("x2", x);
    }, this);
    this.draw();
  };

  Section.prototype.play = function () {
    var self = this;
    if (this.t >= this.duration) this.setTime(0);
    this.playing = true;
    this.playButton.innerHTML = "&#10074;&#10074; pause";
    var last = null;
    function step(now) {
      if (!self.playing) return;
      if (last !== null) self.setTime(self.t + (now - last) / 1000 * (+self.speed.value));
      last = now;
      if (self.t >= self.duration) { self.pause(); return; }
      requestAnimationFrame(step);
    }
    requestAnimationFrame(step);
  };

  Section.prototype.pause = function () {
    this.playing = false;
    this.playButton.innerHTML = "&#9654; play";
  };

  // Spatial arms: drag on the canvas to turn (azimuth) and tilt (elevation) the view.
  Section.prototype.dragRotate = function () {
    var self = this, from = null;
    this.canvas.addEventListener("pointerdown", function (e) { from = [e.clientX, e.clientY]; self.canvas.setPointerCapture(e.pointerId); });
    this.canvas.addEventListener("pointerup", function () { from = null; });
    this.canvas.addEventListener("pointermove", function (e) {
      if (!from) return;
      self.azimuth.value = String(+self.azimuth.value - (e.clientX - from[0]) / 2);
      self.elevation.value = String(+self.elevation.value + (e.clientY - from[1]) / 2);
      from = [e.clientX, e.clientY];
      self.draw();
    });
  };

  // World point -> the 2-D view: planar arms as they are; spatial arms through an orthographic
  // camera at azimuth a and elevation e (z up).
  Section.prototype.project = function (p) {
    if (this.dim === 1) return [p[0], 0];
    if (this.dim === 2) return p;
    var a = +this.azimuth.value * Math.PI / 180, e = +this.elevation.value * Math.PI / 180;
    var depth = Math.cos(a) * p[0] + Math.sin(a) * p[1];
    return [-Math.sin(a) * p[0] + Math.cos(a) * p[1], Math.cos(e) * p[2] - Math.sin(e) * depth];
  };

  // Spatial arms: a viewport around the bounding sphere of every point, so turning never clips.
  Section.prototype.sphereViewport = function () {
    if (this.sphere) {
      var c = this.project(this.sphere.centre), r = this.sphere.radius;
      return [c[0] - r, c[0] + r, c[1] - r, c[1] + r];
    }
    var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    this.sims.forEach(function (sim) {
      for (var k = 0; k + 2 < sim.joints.length; k += 3)
        for (var d = 0; d < 3; ++d) { lo[d] = Math.min(lo[d], sim.joints[k + d] / SCALE); hi[d] = Math.max(hi[d], sim.joints[k + d] / SCALE); }
    });
    var centre = [0, 1, 2].map(function (d) { return (lo[d] + hi[d]) / 2; });
    var radius = 1.1 * Math.max(0.05, Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2);
    this.sphere = { centre: centre, radius: radius };
    return this.sphereViewport();
  };

  Section.prototype.draw = function () {
    var ctx = this.canvas.getContext("2d"), self = this;
    ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    ctx.clearRect(0, 0, this.W, this.H);
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, this.W, this.H);
    var vp = this.dim === 3 ? this.sphereViewport() : this.viewport;
    // What a spatial arm's view shows now, in the camera's coordinates (read by the tests).
    if (this.dim === 3) this.canvas.setAttribute("data-view-viewport", vp.join(" "));
    var map = transform(vp, this.W, this.H);
    function px(p) { var q = self.project(p); return map(q[0], q[1]); }
    if (this.dim === 3) this.drawFloor(ctx, px);
    if (this.dim === 1) this.drawRail(ctx, map, vp);
    var t = this.t;
    this.sims.forEach(function (sim, r) {
      if (!self.visible[r]) return;
      var dim = sim.dim, n = sim.points, perFrame = n * dim, colour = COLOURS[r % COLOURS.length];
      var fa = frameAt(sim.t, t);
      if (!fa) return;
      // The desired path (dashed) and the target (a cross).
      if (sim.desired) {
        ctx.strokeStyle = "#888888"; ctx.lineWidth = 1.5; ctx.setLineDash([6, 4]); ctx.beginPath();
        for (var k = 0; k < sim.t.length; ++k) { var d = px(point(sim.desired, dim, dim, k, 0)); if (k) ctx.lineTo(d[0], d[1]); else ctx.moveTo(d[0], d[1]); }
        ctx.stroke(); ctx.setLineDash([]);
        var dnow = px(point(sim.desired, dim, dim, fa[0], 0));
        self.cross(ctx, dnow, "#555555", 5);
      }
      if (sim.target) self.cross(ctx, px(point(sim.target, dim, dim, 0, 0)), "#000000", 8);
      // The tip's trail up to now.
      ctx.strokeStyle = colour; ctx.globalAlpha = 0.55; ctx.lineWidth = 1.5; ctx.beginPath();
      for (var f = 0; f <= fa[0]; ++f) { var p = px(point(sim.joints, perFrame, dim, f, n - 1)); if (f) ctx.lineTo(p[0], p[1]); else ctx.moveTo(p[0], p[1]); }
      ctx.stroke(); ctx.globalAlpha = 1;
    });
    // The arms above every trail, the tips above every arm.
    var tips = [];
    this.sims.forEach(function (sim, r) {
      if (!self.visible[r]) return;
      var dim = sim.dim, n = sim.points, perFrame = n * dim, colour = COLOURS[r % COLOURS.length];
      var fa = frameAt(sim.t, t);
      if (!fa) return;
      var pts = [];
      for (var i = 0; i < n; ++i) {
        var a = point(sim.joints, perFrame, dim, fa[0], i);
        var b = fa[0] + 1 < sim.t.length ? point(sim.joints, perFrame, dim, fa[0] + 1, i) : a;
        pts.push(px(lerp(a, b, fa[1])));
      }
      if (sim.kind === "slider") { self.drawMass(ctx, pts[0], colour, map, vp); return; }
      ctx.fillStyle = "#333333"; ctx.fillRect(pts[0][0] - 7, pts[0][1] - 7, 14, 14);  // the base
      ctx.strokeStyle = colour; ctx.lineWidth = 5; ctx.lineCap = "round"; ctx.beginPath();
      pts.forEach(function (q, i) { if (i) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); });
      ctx.stroke();
      for (var j = 1; j + 1 < n; ++j) {
        ctx.beginPath(); ctx.arc(pts[j][0], pts[j][1], 4.5, 0, 2 * Math.PI);
        ctx.fillStyle = "#ffffff"; ctx.fill(); ctx.strokeStyle = "#333333"; ctx.lineWidth = 1.5; ctx.stroke();
      }
      tips.push([pts[n - 1], colour, sim, r]);
    });
    tips.forEach(function (tip) {
      var q = tip[0];
      ctx.beginPath(); ctx.arc(q[0], q[1], 6, 0, 2 * Math.PI); ctx.fillStyle = tip[1]; ctx.fill();
      if (tip[2].status === "diverged" && t >= tip[2].t[tip[2].t.length - 1]) {
        ctx.fillStyle = "#c00000"; ctx.font = "bold 13px sans-serif";
        ctx.fillText("diverged at t = " + tip[2].end.toFixed(3) + " s", q[0] + 10, q[1] - 10);
      }
    });
  };

  Section.prototype.cross = function (ctx, p, colour, r) {
    ctx.strokeStyle = colour; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(p[0] - r, p[1] - r); ctx.lineTo(p[0] + r, p[1] + r); ctx.moveTo(p[0] - r, p[1] + r); ctx.lineTo(p[0] + r, p[1] - r);
    ctx.stroke();
  };

  // The spring-mass-damper: a rail along x, the mass a block on it.
  Section.prototype.drawRail = function (ctx, map, vp) {
    var a = map(vp[0], 0), b = map(vp[1], 0);
    ctx.strokeStyle = "#999999"; ctx.lineWidth = 2; ctx.beginPath(); ctx.moveTo(a[0], a[1] + 14); ctx.lineTo(b[0], b[1] + 14); ctx.stroke();
    var zero = map(0, 0);
    ctx.strokeStyle = "#bbbbbb"; ctx.beginPath(); ctx.moveTo(zero[0], zero[1] - 30); ctx.lineTo(zero[0], zero[1] + 30); ctx.stroke();
  };
  Section.prototype.drawMass = function (ctx, p, colour) {
    ctx.fillStyle = colour; ctx.fillRect(p[0] - 12, p[1] - 12, 24, 24);
  };

  // Spatial arms: a grid on the floor (z = 0) under the arm.
  Section.prototype.drawFloor = function (ctx, px) {
    var c = this.sphere.centre, r = this.sphere.radius, step = Math.pow(10, Math.floor(Math.log10(r)));
    ctx.strokeStyle = "#e4e4e4"; ctx.lineWidth = 1;
    for (var v = -r; v <= r + 1e-9; v += step) {
      var a = px([c[0] + v, c[1] - r, 0]), b = px([c[0] + v, c[1] + r, 0]);
      var d = px([c[0] - r, c[1] + v, 0]), e = px([c[0] + r, c[1] + v, 0]);
      ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.moveTo(d[0], d[1]); ctx.lineTo(e[0], e[1]); ctx.stroke();
    }
  };

  var sections = [];
  Array.prototype.forEach.call(document.querySelectorAll("section.experiment"), function (el) {
    var runs = data.experiments[+el.getAttribute("data-index")];
    if (runs && runs.simulations.length && el.querySelector("canvas.arm")) sections.push(new Section(el, runs));
  });

  function fromHash() {
    var m = /(?:^#|&)t=([0-9.eE+-]+)/.exec(location.hash);
    if (m) sections.forEach(function (s) { s.pause(); s.setTime(+m[1]); });
  }
  window.addEventListener("hashchange", fromHash);
  sections.forEach(function (s) { s.setTime(0); });
  fromHash();
  document.documentElement.setAttribute("data-report-ready", String(sections.length));
})();
