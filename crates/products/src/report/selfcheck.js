// linkfit report self-check. Runs first (in <head>) so that it sees every script error, and
// after the page has loaded it checks that the replay canvas drew and every SVG plot has
// content. The verdict goes, as JSON, into the element #selfcheck and a document.title suffix,
// where a headless browser test reads it.
(function () {
  "use strict";
  var errors = [];
  window.addEventListener("error", function (e) {
    errors.push(String(e.message || e.type) + (e.lineno ? " (line " + e.lineno + ")" : ""));
  });
  window.addEventListener("unhandledrejection", function (e) {
    errors.push("unhandled rejection: " + String(e.reason));
  });

  // Pixels (sampled every 4th) that differ from the canvas' top-left background pixel.
  function drawnPixels(canvas) {
    if (!canvas || !canvas.width || !canvas.height) return 0;
    var data = canvas.getContext("2d").getImageData(0, 0, canvas.width, canvas.height).data;
    var r = data[0], g = data[1], b = data[2], count = 0;
    for (var i = 0; i < data.length; i += 16) {
      if (Math.abs(data[i] - r) + Math.abs(data[i + 1] - g) + Math.abs(data[i + 2] - b) > 24) count++;
    }
    return count;
  }

  function check() {
    var result = { ok: false };
    try {
      var viewer = window.linkfitViewer || {};
      var plots = document.querySelectorAll("svg.plot");
      var empty = [];
      var nodata = 0;
      for (var i = 0; i < plots.length; i++) {
        var p = plots[i];
        if (p.classList.contains("nodata")) { nodata++; continue; }
        var drawn = false, lines = p.querySelectorAll("path.line");
        for (var k = 0; k < lines.length; k++) {
          if ((lines[k].getAttribute("d") || "").length > 3) drawn = true;
        }
        if (!drawn) empty.push(p.getAttribute("aria-label") || String(i));
      }
      result = {
        ok: false,
        canvas_pixels: drawnPixels(document.getElementById("view")),
        frames_drawn: viewer.framesDrawn || 0,
        replay_frames: viewer.frameCount || 0,
        plots: plots.length,
        plots_without_data: nodata,
        empty_plots: empty,
        errors: errors,
        load_ms: Math.round(performance.now())
      };
      result.ok = errors.length === 0 && result.canvas_pixels > 100 && result.frames_drawn > 0 &&
        empty.length === 0;
    } catch (e) {
      errors.push("self-check: " + String(e));
      result.errors = errors;
    }
    var out = document.getElementById("selfcheck");
    if (out) out.textContent = JSON.stringify(result);
    document.title += result.ok ? " [self-check ok]" : " [self-check FAILED]";
    window.linkfitSelfCheck = result;
  }

  window.addEventListener("load", check);
})();
