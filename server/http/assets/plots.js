// Line and point plots on Chart.js (Debian's libjs-chart.js, served by
// chuted at /static/chart.js). Each plot keeps its series and redraws at
// most a few times a second however fast events come. Its canvas carries
// data-points (points drawn over all series) for tests and scripts.
"use strict";

const Plots = (() => {
  const colours = ["#06c", "#c60", "#080", "#a0a", "#555", "#c00"];

  // A log axis labels its powers of ten only.
  function decade(v) {
    const l = Math.log10(v);
    if (Math.abs(l - Math.round(l)) > 1e-6) return "";
    const k = Math.round(l);
    return k >= -2 && k <= 3 ? String(10 ** k) : `1e${k}`;
  }

  function axis(log, title) {
    const a = { type: log ? "logarithmic" : "linear", title: { display: true, text: title } };
    if (log) a.ticks = { callback: decade, autoSkip: false };
    return a;
  }

  // spec: {title, x, y, xLog, yLog, xOffset (room beyond the first and
  // last point), series: [{label, dashed, line, colour}]}
  function create(parent, spec) {
    const figure = document.createElement("figure");
    const canvas = document.createElement("canvas");
    canvas.dataset.points = "0";
    const caption = document.createElement("figcaption");
    caption.textContent = spec.title;
    // Chart.js sizes a canvas to its container: one of fixed height.
    const box = document.createElement("div");
    box.className = "plot-box";
    box.append(canvas);
    figure.append(caption, box);
    parent.append(figure);
    const data = spec.series.map(() => []);
    let chart = null;
    if (typeof Chart === "undefined") {
      const note = document.createElement("p");
      note.className = "error";
      note.textContent = "No plots: Chart.js is not installed on the server (Debian package libjs-chart.js).";
      figure.append(note);
    } else {
      chart = new Chart(canvas, {
        type: "scatter",
        data: {
          datasets: spec.series.map((s, i) => ({
            label: s.label,
            data: [],
            showLine: s.line !== false,
            borderColor: s.colour || colours[i % colours.length],
            backgroundColor: s.colour || colours[i % colours.length],
            borderDash: s.dashed ? [4, 4] : [],
            borderWidth: s.dashed ? 1 : 1.5,
            pointRadius: s.line === false ? 3 : 0,
          })),
        },
        options: {
          animation: false,
          maintainAspectRatio: false,
          plugins: { legend: { display: spec.series.length > 1 }, tooltip: { enabled: true } },
          scales: {
            x: axis(spec.xLog, spec.x),
            y: axis(spec.yLog, spec.y),
          },
        },
      });
    }
    let pending = false;
    function redraw() {
      canvas.dataset.points = String(data.reduce((n, d) => n + d.length, 0));
      if (!chart || pending) return;
      pending = true;
      setTimeout(() => {
        pending = false;
        chart.data.datasets.forEach((d, i) => (d.data = data[i].slice()));
        if (spec.xOffset) pad(chart.options.scales.x);
        chart.update("none");
      }, 250);
    }
    // Room beyond the first and last x, so that points there show whole.
    function pad(x) {
      const xs = data.flat().map((p) => p.x);
      if (!xs.length) return;
      const lo = Math.min(...xs);
      const hi = Math.max(...xs);
      if (spec.xLog) {
        x.min = lo / 1.6;
        x.max = hi * 1.6;
      } else {
        const d = hi > lo ? 0.08 * (hi - lo) : Math.abs(lo) * 0.1 || 1;
        x.min = lo - d;
        x.max = hi + d;
      }
    }
    const ok = (v) => typeof v === "number" && Number.isFinite(v);
    return {
      canvas,
      // Replaces series i's points ([{x, y}]; non-finite ones, and on a log
      // axis non-positive ones, are left out).
      set(i, points) {
        const keep = points.filter((p) => ok(p.x) && ok(p.y) && (!spec.xLog || p.x > 0) && (!spec.yLog || p.y > 0));
        data[i].length = 0;
        data[i].push(...keep);
        redraw();
      },
      add(i, x, y) {
        if (!ok(x) || !ok(y) || (spec.xLog && x <= 0) || (spec.yLog && y <= 0)) return;
        data[i].push({ x, y });
        redraw();
      },
      clear() {
        data.forEach((d) => (d.length = 0));
        redraw();
      },
    };
  }

  return { create };
})();
