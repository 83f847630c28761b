// sttrack report: draws the interactive charts from the inlined STTRACK data (uPlot).
// The page records its state in <body data-status=...> ("ready" once every chart has drawn,
// "error: ..." on any script error) and data-charts (number of charts drawn), for tests.
(function () {
  "use strict";
  var body = document.body;
  var errors = [];
  function fail(msg) {
    errors.push(String(msg));
    body.setAttribute("data-status", "error: " + errors.join(" | "));
  }
  window.addEventListener("error", function (e) { fail(e.message || e); });
  var origError = console.error;
  console.error = function () {
    fail(Array.prototype.join.call(arguments, " "));
    origError.apply(console, arguments);
  };

  var D = STTRACK;
  var runs = D.runs;
  var COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"];
  // runs skip the first colour (blue), which is the target's
  function colour(i) { return COLOURS[(i + 1) % COLOURS.length]; }
  var TARGET = "#1f77b4";
  var single = runs.length === 1;

  var expected = 0, drawn = {}, nDrawn = 0;
  function markDrawn(id) {
    if (!drawn[id]) {
      drawn[id] = true;
      nDrawn++;
      body.setAttribute("data-charts", String(nDrawn));
      if (nDrawn === expected && errors.length === 0) {
        body.setAttribute("data-status", "ready");
        document.title = document.title.replace(/ \[.*\]$/, "") + " [ready]";
      }
    }
  }

  // ---- shared time axis: union of all runs' judged instants ----
  function table(r, key) { return [r.t, r[key]]; }
  function joined(key) {
    if (single) { return [runs[0].t, runs[0][key]]; }
    return uPlot.join(runs.map(function (r) { return table(r, key); }));
  }

  // draw hook: curve stretches (first run), horizontal guides, optional lead/lag fill
  function decorations(guides, fillLeadLag) {
    return function (u) {
      var ctx = u.ctx, b = u.bbox;
      ctx.save();
      ctx.beginPath();
      ctx.rect(b.left, b.top, b.width, b.height);
      ctx.clip();
      ctx.fillStyle = "rgba(120,120,160,0.13)";
      (runs[0].curves || []).forEach(function (c) {
        var x0 = u.valToPos(c[0], "x", true), x1 = u.valToPos(c[1], "x", true);
        ctx.fillRect(x0, b.top, Math.max(1, x1 - x0), b.height);
      });
      if (fillLeadLag && single) {
        var xs = u.data[0], ys = u.data[1];
        var y0 = u.valToPos(0, "y", true);
        [[1, "rgba(44,160,44,0.35)"], [-1, "rgba(255,127,14,0.35)"]].forEach(function (sg) {
          ctx.fillStyle = sg[1];
          ctx.beginPath();
          ctx.moveTo(u.valToPos(xs[0], "x", true), y0);
          for (var i = 0; i < xs.length; i++) {
            var v = ys[i] == null ? 0 : ys[i];
            if (i > 0) {
              var p = ys[i - 1] == null ? 0 : ys[i - 1];
              if ((p > 0 && v < 0) || (p < 0 && v > 0)) {
                var tc = xs[i - 1] + (xs[i] - xs[i - 1]) * p / (p - v);
                ctx.lineTo(u.valToPos(tc, "x", true), y0);
              }
            }
            var c = sg[0] > 0 ? Math.max(v, 0) : Math.min(v, 0);
            ctx.lineTo(u.valToPos(xs[i], "x", true), u.valToPos(c, "y", true));
          }
          ctx.lineTo(u.valToPos(xs[xs.length - 1], "x", true), y0);
          ctx.closePath();
          ctx.fill();
        });
      }
      guides.forEach(function (g) {
        var y = u.valToPos(g.y, "y", true);
        ctx.strokeStyle = g.dashed ? "#5a5a5a" : "#000";
        ctx.lineWidth = 1;
        ctx.setLineDash(g.dashed ? [8, 5] : []);
        ctx.beginPath();
        ctx.moveTo(b.left, y);
        ctx.lineTo(b.left + b.width, y);
        ctx.stroke();
      });
      ctx.restore();
    };
  }

  var charts = [];
  function chartWidth(el) { return Math.max(400, el.clientWidth - 10); }

  function timeChart(id, title, yLabel, key, guides, fillLeadLag, extra) {
    var el = document.getElementById(id);
    expected++;
    var data, series = [{ label: "time (s)", value: function (u, v) { return v == null ? "–" : v.toFixed(2) + " s"; } }];
    if (extra) {
      data = extra.data;
      series = series.concat(extra.series);
    } else {
      data = joined(key);
      runs.forEach(function (r, i) {
        series.push({ label: r.label, stroke: single ? "#333" : colour(i), width: single ? 1.5 : 1.5, spanGaps: true,
          value: function (u, v) { return v == null ? "–" : v.toFixed(3); } });
      });
    }
    var opts = {
      title: title,
      width: chartWidth(el),
      height: 260,
      cursor: { sync: { key: "sttrack", setSeries: true }, drag: { x: true, y: false } },
      scales: { x: { time: false } },
      axes: [{ label: "time (s)" }, { label: yLabel, size: 70 }],
      series: series,
      hooks: {
        drawClear: [decorations(guides, fillLeadLag)],
        draw: [function () { markDrawn(id); }],
        setCursor: [function (u) { readout(u.cursor.idx, u.data[0]); }]
      }
    };
    var u = new uPlot(opts, data, el);
    charts.push(u);
    return u;
  }

  // ---- hover read-out of every error at an instant, and the marker on the path ----
  var readoutEl = document.getElementById("readout");
  function nearest(arr, t) {
    var lo = 0, hi = arr.length - 1;
    if (hi < 0) { return -1; }
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (arr[mid] < t) { lo = mid; } else { hi = mid; }
    }
    return Math.abs(arr[lo] - t) <= Math.abs(arr[hi] - t) ? lo : hi;
  }
  var hover = null;
  function readout(idx, xs) {
    if (readoutEl === null) { return; }
    if (idx == null || xs == null || xs[idx] == null) { return; }
    var t = xs[idx];
    var rows = ["<tr><th>run</th><th>t (s)</th><th>lead/lag Δp (m)</th><th>lateral Δn (m)</th><th>speed error (m/s)</th><th>heading error (°)</th><th>target speed (m/s)</th><th>actual speed (m/s)</th></tr>"];
    hover = [];
    runs.forEach(function (r, i) {
      var k = nearest(r.t, t);
      if (k < 0) { return; }
      hover.push({ run: i, k: k });
      rows.push("<tr><td style='color:" + colour(i) + "'>" + r.label + "</td><td>" + r.t[k].toFixed(2) +
        "</td><td>" + r.lead_lag[k].toFixed(3) + "</td><td>" + r.lateral[k].toFixed(3) +
        "</td><td>" + r.speed_error[k].toFixed(3) + "</td><td>" + r.heading_error_deg[k].toFixed(2) +
        "</td><td>" + r.v_target[k].toFixed(2) + "</td><td>" + r.v_actual[k].toFixed(2) + "</td></tr>");
    });
    readoutEl.innerHTML = "<table>" + rows.join("") + "</table>";
    drawPath();
  }

  // ---- path: target and actual with equal scales (plain canvas) ----
  var pathCanvas = document.getElementById("path");
  function drawPath() {
    var c = pathCanvas, ctx = c.getContext("2d");
    var dpr = window.devicePixelRatio || 1;
    var w = Math.max(400, c.parentNode.clientWidth - 10), h = 520;
    if (c.width !== Math.round(w * dpr)) {
      c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
      c.style.width = w + "px"; c.style.height = h + "px";
    }
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    var xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
    function grow(xs, ys) {
      for (var i = 0; i < xs.length; i++) {
        xmin = Math.min(xmin, xs[i]); xmax = Math.max(xmax, xs[i]);
        ymin = Math.min(ymin, ys[i]); ymax = Math.max(ymax, ys[i]);
      }
    }
    runs.forEach(function (r) { grow(r.path_target.x, r.path_target.y); grow(r.path_actual.x, r.path_actual.y); });
    if (!isFinite(xmin)) { xmin = -1; xmax = 1; ymin = -1; ymax = 1; }
    var pad = 50, span = Math.max(xmax - xmin, ymax - ymin, 1e-6);
    var scale = Math.min((w - 2 * pad) / Math.max(xmax - xmin, 1e-6 * span), (h - 2 * pad) / Math.max(ymax - ymin, 1e-6 * span));
    var cx = (xmin + xmax) / 2, cy = (ymin + ymax) / 2;
    function X(x) { return w / 2 + (x - cx) * scale; }
    function Y(y) { return h / 2 - (y - cy) * scale; }
    function line(xs, ys, col, width) {
      ctx.strokeStyle = col; ctx.lineWidth = width; ctx.beginPath();
      for (var i = 0; i < xs.length; i++) { if (i === 0) { ctx.moveTo(X(xs[i]), Y(ys[i])); } else { ctx.lineTo(X(xs[i]), Y(ys[i])); } }
      ctx.stroke();
    }
    line(runs[0].path_target.x, runs[0].path_target.y, TARGET, 3);
    runs.forEach(function (r, i) { line(r.path_actual.x, r.path_actual.y, single ? "#d62728" : colour(i), 1.5); });
    // scale bar and axes note
    var m = Math.pow(10, Math.floor(Math.log10((w / 4) / scale)));
    ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(pad, h - 20); ctx.lineTo(pad + m * scale, h - 20); ctx.stroke();
    ctx.fillStyle = "#000"; ctx.font = "12px sans-serif";
    ctx.fillText(m + " m", pad, h - 26);
    ctx.fillText("east x → / north y ↑ (equal scales); blue: target, " + (single ? "red: actual" : "colours: runs"), pad + m * scale + 20, h - 16);
    if (hover) {
      hover.forEach(function (hv) {
        var r = runs[hv.run], k = hv.k;
        var tx = X(r.x_target[k]), ty = Y(r.y_target[k]), ax = X(r.x[k]), ay = Y(r.y[k]);
        ctx.strokeStyle = "#000"; ctx.lineWidth = 1; ctx.beginPath(); ctx.moveTo(tx, ty); ctx.lineTo(ax, ay); ctx.stroke();
        ctx.fillStyle = TARGET; ctx.beginPath(); ctx.arc(tx, ty, 5, 0, 2 * Math.PI); ctx.fill();
        ctx.fillStyle = single ? "#d62728" : colour(hv.run); ctx.beginPath(); ctx.arc(ax, ay, 4, 0, 2 * Math.PI); ctx.fill();
      });
    }
  }

  try {
    var r0 = runs[0];
    var speedSeries = [{ label: "target (" + r0.label + ")", stroke: TARGET, width: 2, spanGaps: true,
      value: function (u, v) { return v == null ? "–" : v.toFixed(2); } }];
    var speedTables = [[r0.t, r0.v_target]];
    runs.forEach(function (r, i) {
      speedSeries.push({ label: "actual " + r.label, stroke: single ? "#d62728" : colour(i), width: 1.5, spanGaps: true,
        value: function (u, v) { return v == null ? "–" : v.toFixed(2); } });
      speedTables.push([r.t, r.v_actual]);
    });
    var speedData = speedTables.length === 2 && single ? [r0.t, r0.v_target, r0.v_actual] : uPlot.join(speedTables);
    timeChart("chart-speed", "target and actual speed", "speed (m/s)", null, [], false,
      { data: speedData, series: speedSeries });
    timeChart("chart-leadlag", "lead/lag error (lead +, lag −; dashed ±" + r0.threshold_m + " m)", "Δp (m)", "lead_lag",
      [{ y: 0, dashed: false }, { y: r0.threshold_m, dashed: true }, { y: -r0.threshold_m, dashed: true }], true);
    timeChart("chart-lateral", "lateral error (left +, right −; dashed ±" + r0.lateral_threshold_m + " m)", "Δn (m)", "lateral",
      [{ y: 0, dashed: false }, { y: r0.lateral_threshold_m, dashed: true }, { y: -r0.lateral_threshold_m, dashed: true }], false);
    timeChart("chart-speederr", "speed error", "v′ − v (m/s)", "speed_error", [{ y: 0, dashed: false }], false);
    timeChart("chart-heading", "heading error", "ψ′ − ψ (°)", "heading_error_deg", [{ y: 0, dashed: false }], false);
    expected++;
    drawPath();
    markDrawn("path");
    // start with the read-out at the instant of the largest |lead/lag| of the first run
    if (r0.t.length > 0) {
      var kmax = 0;
      for (var i = 1; i < r0.lead_lag.length; i++) {
        if (Math.abs(r0.lead_lag[i]) > Math.abs(r0.lead_lag[kmax])) { kmax = i; }
      }
      readout(kmax, r0.t);
    }
    // self-test of the hover path (used by the browser test): a mouse move over the middle of
    // the lead/lag chart must fill the read-out at about the middle of the time axis
    if (location.hash === "#selftest-hover") {
      var first = readoutEl.querySelector("tr:nth-child(2) td:nth-child(3)");
      body.setAttribute("data-readout-initial", first ? first.textContent : "none");
      setTimeout(function () {
        var over = charts[1].over, rect = over.getBoundingClientRect();
        over.dispatchEvent(new MouseEvent("mousemove", {
          clientX: rect.left + rect.width / 2, clientY: rect.top + rect.height / 2, bubbles: true }));
        setTimeout(function () {
          var cell = readoutEl.querySelector("tr:nth-child(2) td:nth-child(2)");
          body.setAttribute("data-hover", cell ? cell.textContent : "none");
        }, 50);
      }, 50);
    }
    window.addEventListener("resize", function () {
      charts.forEach(function (u) { u.setSize({ width: chartWidth(u.root.parentNode), height: 260 }); });
      drawPath();
    });
  } catch (e) {
    fail(e && e.stack ? e.stack : e);
  }
})();
