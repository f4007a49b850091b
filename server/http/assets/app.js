// The web view's pages, drawn from the JSON endpoints (README "Watching in
// the browser"). Every string from the server goes into the page as text
// (textContent), never as markup. The token is kept in sessionStorage and
// sent as an Authorization header, never in a URL.
"use strict";

const TOKEN_KEY = "chute-token";
const main = document.getElementById("main");

// ---- small helpers --------------------------------------------------------

function el(tag, props = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (k === "text") e.textContent = v;
    else if (k === "class") e.className = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}

const num = (v) => (v === undefined || v === null || v === "" ? 0 : Number(v));
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function duration(seconds) {
  const s = Math.round(num(seconds));
  if (s <= 0) return "";
  if (s < 60) return `${s} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${s % 60} s`;
  return `${Math.floor(s / 3600)} h ${Math.floor((s % 3600) / 60)} min`;
}

function when(ms) {
  const t = num(ms);
  return t > 0 ? new Date(t).toLocaleString() : "";
}

function fmt(v, digits = 3) {
  const x = num(v);
  if (x === 0) return "0";
  return Math.abs(x) >= 1e4 || Math.abs(x) < 1e-3 ? x.toExponential(digits - 1) : x.toPrecision(digits);
}

function progressBar(progress) {
  const total = num(progress && progress.total_steps);
  const frac = total > 0 ? Math.min(1, num(progress.step) / total) : 0;
  const bar = el("span", { class: "bar", title: `${(100 * frac).toFixed(1)} %` }, el("span"));
  bar.firstChild.style.width = `${(100 * frac).toFixed(1)}%`;
  return bar;
}

// ---- the token ------------------------------------------------------------

class Unauthenticated extends Error {}

function token() {
  return sessionStorage.getItem(TOKEN_KEY) || "";
}

function authHeaders() {
  const t = token();
  return t ? { Authorization: `Bearer ${t}` } : {};
}

// Nothing of the page stays once a token is refused.
function askForToken(refused) {
  sessionStorage.removeItem(TOKEN_KEY);
  main.replaceChildren();
  document.getElementById("server").textContent = "";
  document.getElementById("forget").hidden = true;
  document.getElementById("login").hidden = false;
  if (refused) document.getElementById("login-error").textContent = "That token was refused.";
  document.getElementById("token").focus();
}

document.getElementById("login").addEventListener("submit", (e) => {
  e.preventDefault();
  document.getElementById("login-error").textContent = "";
  sessionStorage.setItem(TOKEN_KEY, document.getElementById("token").value.trim());
  document.getElementById("token").value = "";
  document.getElementById("login").hidden = true;
  route();
});

document.getElementById("forget").addEventListener("click", () => {
  document.getElementById("login-error").textContent = "";
  askForToken(false);
});

async function api(path) {
  const sent = token();
  const r = await fetch(path, { headers: authHeaders(), cache: "no-store" });
  if (r.status === 401) {
    askForToken(sent !== "");
    throw new Unauthenticated();
  }
  const body = await r.json().catch(() => ({ error: `HTTP ${r.status}` }));
  if (!r.ok) throw new Error(body.error || `HTTP ${r.status}`);
  return body;
}

function showError(where, err) {
  if (err instanceof Unauthenticated) return;
  where.replaceChildren(el("p", { class: "error", text: String(err.message || err) }));
}

async function serverLine() {
  const s = await api("/api/status");
  document.getElementById("server").textContent =
    `chuted ${s.version}: ${num(s.running)} running, ${num(s.queued)} queued, ${num(s.workers)} worker(s)`;
  document.getElementById("forget").hidden = token() === "";
}

// ---- the queue ------------------------------------------------------------

function jobRow(j) {
  const p = (j.live && j.live.progress) || {};
  return el(
    "tr",
    { "data-job-id": j.id },
    el("td", {}, el("a", { href: `/jobs/${encodeURIComponent(j.id)}`, text: j.id })),
    el("td", { text: j.owner }),
    el("td", { class: "job-name", text: j.name }),
    el("td", { class: `state-${j.state}`, text: j.state }),
    el("td", { class: "num", text: num(j.queue_position) > 0 ? `#${j.queue_position}` : "" }),
    el("td", {}, j.state === "RUNNING" || j.state === "SUCCEEDED" ? progressBar(p) : null),
    el("td", { class: "num", text: duration(j.eta_seconds) }),
    el("td", { class: "num", text: j.state === "RUNNING" ? fmt(p.steps_per_second) : "" }),
  );
}

async function queuePage() {
  document.title = "chuted: queue";
  const area = el("div");
  main.replaceChildren(el("h1", { text: "Jobs" }), area);
  for (;;) {
    try {
      const [jobs, sweeps] = await Promise.all([api("/api/jobs"), api("/api/sweeps"), serverLine()]);
      const head = el(
        "tr",
        {},
        ...["job", "owner", "name", "state", "queue", "progress", "ETA", "steps/s"].map((h) => el("th", { text: h })),
      );
      const table = el("table", { id: "jobs" }, el("thead", {}, head));
      const bySweep = new Map();
      for (const j of jobs.jobs || []) {
        const key = j.sweep_id || "";
        if (!bySweep.has(key)) bySweep.set(key, []);
        bySweep.get(key).push(j);
      }
      for (const s of sweeps.sweeps || []) {
        const c = s.counts || {};
        const body = el(
          "tbody",
          { "data-sweep-id": s.id },
          el(
            "tr",
            { class: "sweep" },
            el(
              "th",
              { colspan: "8" },
              "sweep ",
              el("a", { href: `/sweeps/${encodeURIComponent(s.id)}`, text: s.name || s.id }),
              ` (${s.owner}): ${num(c.running)} running, ${num(c.queued)} queued, ${num(c.succeeded)} succeeded, ` +
                `${num(c.failed)} failed, ${num(c.cancelled)} cancelled`,
            ),
          ),
        );
        for (const j of bySweep.get(s.id) || []) body.append(jobRow(j));
        bySweep.delete(s.id);
        table.append(body);
      }
      const rest = el("tbody");
      for (const [, list] of bySweep) for (const j of list) rest.append(jobRow(j));
      table.append(rest);
      area.replaceChildren(table);
      if (!(jobs.jobs || []).length) area.append(el("p", { class: "hint", text: "No jobs." }));
    } catch (e) {
      if (e instanceof Unauthenticated) return;
      showError(area, e);
    }
    await sleep(2000);
  }
}

// ---- one job --------------------------------------------------------------

function facts(j) {
  const rows = [
    ["id", j.id],
    ["owner", j.owner],
    ["state", j.state],
    ["reason", j.reason],
    ["created", when(j.create_time_unix_ms)],
    ["started", when(j.start_time_unix_ms)],
    ["ended", when(j.end_time_unix_ms)],
    ["queue position", num(j.queue_position) > 0 ? `#${j.queue_position}` : ""],
    ["ETA", duration(j.eta_seconds)],
  ];
  const dl = el("dl", { class: "facts" });
  for (const [k, v] of rows) if (v) dl.append(el("dt", { text: k }), el("dd", { text: String(v) }));
  if (j.sweep_id)
    dl.append(
      el("dt", { text: "sweep" }),
      el("dd", {}, el("a", { href: `/sweeps/${encodeURIComponent(j.sweep_id)}`, text: j.sweep_id })),
    );
  return dl;
}

// SSE over fetch (EventSource cannot send the Authorization header). On a
// dropped stream (a daemon restart) it comes back with Last-Event-ID.
async function watchJob(id, on) {
  let last = 0;
  for (;;) {
    let ended = null;
    try {
      const sent = token();
      const headers = authHeaders();
      if (last > 0) headers["Last-Event-ID"] = String(last);
      const r = await fetch(`/api/jobs/${encodeURIComponent(id)}/watch`, { headers, cache: "no-store" });
      if (r.status === 401) return askForToken(sent !== "");
      if (!r.ok) {
        const body = await r.json().catch(() => ({}));
        const why = body.error || `HTTP ${r.status}`;
        // No such job (or another user's) is final; a daemon shutting down
        // (503) or too busy (429) is not.
        if (r.status === 404 || r.status === 403 || r.status === 400) return on.error(why);
        on.reconnecting(why);
      } else {
        on.connected();
        const reader = r.body.pipeThrough(new TextDecoderStream()).getReader();
        let buf = "";
        for (;;) {
          const { value, done } = await reader.read();
          if (done) break;
          buf += value;
          let k;
          while ((k = buf.indexOf("\n\n")) >= 0) {
            const block = buf.slice(0, k);
            buf = buf.slice(k + 2);
            let event = "message";
            let data = "";
            for (const line of block.split("\n")) {
              if (line.startsWith("event: ")) event = line.slice(7);
              else if (line.startsWith("data: ")) data += line.slice(6);
            }
            if (event === "snapshot") on.snapshot(JSON.parse(data));
            else if (event === "job_event") {
              const e = JSON.parse(data);
              last = num(e.seq);
              on.event(e);
            } else if (event === "end") ended = JSON.parse(data);
          }
        }
      }
    } catch (e) {
      // The daemon went away mid-stream: come back for the rest.
    }
    if (ended && ended.code === "OK") return on.end();
    on.reconnecting(ended ? ended.error : "");
    await sleep(2000);
  }
}

function jobPage(id) {
  document.title = `chuted: job ${id}`;
  const title = el("h1", { text: `job ${id}` });
  const status = el("p", { class: "hint", id: "stream-status" });
  const factsArea = el("div");
  const progressLine = el("p", { id: "progress" });
  const plots = el("div", { class: "plots" });
  const profiles = el("div", { class: "plots", id: "profiles" });
  const log = el("ol", { id: "log" });
  const spec = el("pre", { id: "spec" });
  main.replaceChildren(
    title,
    status,
    factsArea,
    progressLine,
    plots,
    el("h2", { text: "Depth profiles (at the end)" }),
    profiles,
    el("h2", { text: "Event log" }),
    log,
    el("h2", { text: "Spec" }),
    spec,
  );
  serverLine().catch(() => {});

  const lifetimes = Plots.create(plots, {
    title: "P(τc*): contact lifetime distribution so far",
    x: "τc*",
    y: "P(τc*)",
    xLog: true,
    yLog: true,
    series: [{ label: "P(τc*)" }],
  });
  lifetimes.canvas.id = "plot-lifetimes";
  lifetimes.canvas.dataset.contacts = "0";
  lifetimes.canvas.dataset.updates = "0";
  const taus = Plots.create(plots, {
    title: "⟨τc*⟩ and τl* against simulated time",
    x: "t / τ",
    y: "lifetime / t_col",
    series: [{ label: "⟨τc*⟩" }, { label: "τl*" }],
  });
  const contacts = Plots.create(plots, {
    title: "n_c (contacts per flowing sphere) against simulated time",
    x: "t / τ",
    y: "n_c",
    series: [{ label: "n_c" }],
  });
  const omega = Plots.create(plots, {
    title: "Ω(h/2) with its error against simulated time",
    x: "t / τ",
    y: "Ω(h/2)",
    series: [{ label: "Ω(h/2)" }, { label: "+ error", dashed: true }, { label: "− error", dashed: true }],
  });
  const energy = Plots.create(plots, {
    title: "Kinetic energy per sphere against simulated time",
    x: "t / τ",
    y: "KE / (m g d)",
    series: [{ label: "KE" }],
  });

  let now = 0; // simulated time of the latest progress event
  let specShown = false;
  let profilesShown = false;
  const showLog = (text, level) => {
    log.append(el("li", { class: `log-${level}`, text }));
    log.scrollTop = log.scrollHeight;
  };
  const showProgress = (p, state) => {
    if (!p) return;
    progressLine.replaceChildren(
      progressBar(p),
      ` ${p.phase || ""} step ${num(p.step)}/${num(p.total_steps)}, t = ${fmt(p.time_tau)} τ, ` +
        `${fmt(p.steps_per_second)} steps/s` +
        (state === "RUNNING" && num(p.eta_seconds) > 0 ? `, ETA ${duration(p.eta_seconds)}` : "") +
        (p.steady ? ", steady" : ""),
    );
  };
  const showHistogram = (h) => {
    const edges = (h.edges || []).map(Number);
    const density = (h.density || []).map(Number);
    lifetimes.set(
      0,
      density.map((d, i) => ({ x: Math.sqrt(edges[i] * edges[i + 1]), y: d })),
    );
    lifetimes.canvas.dataset.contacts = String(num(h.count));
    lifetimes.canvas.dataset.updates = String(num(lifetimes.canvas.dataset.updates) + 1);
  };
  const showProfiles = async () => {
    if (profilesShown) return;
    profilesShown = true;
    try {
      const p = await api(`/api/jobs/${encodeURIComponent(id)}/profiles`);
      const z = p.z || [];
      const plot = (key, label) => {
        const fig = Plots.create(profiles, { title: `${label} against height`, x: label, y: "z / d", series: [{ label }] });
        fig.canvas.id = `profile-${key}`;
        fig.set(0, (p[key] || []).map((v, i) => ({ x: v === null ? NaN : v, y: z[i] })));
      };
      plot("vx", "vx / √(g d)");
      plot("phi", "φ");
      plot("shear_rate", "dvx/dz · τ");
      plot("n_c", "n_c");
      plot("tau_c_mean_star", "⟨τc*⟩");
      plot("omega", "Ω");
    } catch (e) {
      showError(profiles, e);
    }
  };

  watchJob(id, {
    connected() {
      status.textContent = "live";
    },
    reconnecting(why) {
      status.textContent = `connection lost${why ? " (" + why + ")" : ""}; reconnecting…`;
    },
    error(message) {
      status.textContent = "";
      main.replaceChildren(title, el("p", { class: "error", text: message }));
    },
    snapshot(j) {
      title.textContent = j.name ? `${j.name}` : `job ${j.id}`;
      title.dataset.state = j.state;
      factsArea.replaceChildren(facts(j));
      if (!specShown && j.spec) {
        spec.textContent = JSON.stringify(j.spec, null, 2);
        specShown = true;
      }
      showProgress(j.live && j.live.progress, j.state);
      if (j.state === "SUCCEEDED") showProfiles();
    },
    event(e) {
      const t = num(e.time_unix_ms);
      const stamp = t > 0 ? new Date(t).toLocaleTimeString() : "";
      if (e.progress) {
        now = num(e.progress.time_tau);
        showProgress(e.progress, "RUNNING");
        energy.add(0, now, num(e.progress.ke_per_particle));
        contacts.add(0, now, num(e.progress.n_c));
      } else if (e.histogram) {
        showHistogram(e.histogram);
        taus.add(0, now, num(e.histogram.mean_tau_star));
        taus.add(1, now, num(e.histogram.tau_l_star));
      } else if (e.omega) {
        if (e.omega.fit_ok) {
          const w = num(e.omega.omega_mid);
          const err = num(e.omega.omega_mid_block_err);
          omega.add(0, now, w);
          if (err > 0) {
            omega.add(1, now, w + err);
            omega.add(2, now, w - err);
          }
        }
      } else if (e.state) {
        showLog(`${stamp} ${e.state.state}${e.state.reason ? ": " + e.state.reason : ""}`, "info");
        title.dataset.state = e.state.state;
        api(`/api/jobs/${encodeURIComponent(id)}`)
          .then((j) => factsArea.replaceChildren(facts(j)))
          .catch(() => {});
        if (e.state.state === "SUCCEEDED") showProfiles();
      } else if (e.log) {
        showLog(`${stamp} ${e.log.level}: ${e.log.text}`, e.log.level);
      }
    },
    end() {
      status.textContent = "finished";
    },
  });
}

// ---- one sweep ------------------------------------------------------------

// Each point's values by field: a grid is the product of its axes, the
// first axis slowest; a list of points gives them row by row.
function pointValues(s) {
  const n = (s.jobs || []).length;
  const out = [];
  if ((s.axes || []).length) {
    const axes = s.axes;
    for (let i = 0; i < n; ++i) {
      let rest = i;
      const v = {};
      for (let a = axes.length - 1; a >= 0; --a) {
        const values = axes[a].values || [];
        v[axes[a].field] = values[rest % values.length];
        rest = Math.floor(rest / values.length);
      }
      out.push(v);
    }
  } else {
    for (let i = 0; i < n; ++i) {
      const v = {};
      (s.point_fields || []).forEach((f, k) => (v[f] = ((s.points || [])[i] || { values: [] }).values[k]));
      out.push(v);
    }
  }
  return out;
}

async function sweepPage(id) {
  document.title = `chuted: sweep ${id}`;
  const title = el("h1", { text: `sweep ${id}` });
  const area = el("div");
  const controls = el("p");
  const plots = el("div", { class: "plots" });
  main.replaceChildren(title, area, controls, plots);
  let chart = null;
  let xField = null;
  const GDOT = "γ̇τl at h/2";
  const rheology = new Map(); // job id -> its results' /rheology, once SUCCEEDED
  for (;;) {
    try {
      const [s] = await Promise.all([api(`/api/sweeps/${encodeURIComponent(id)}`), serverLine()]);
      for (const j of s.jobs || [])
        if (j.state === "SUCCEEDED" && !rheology.has(j.id))
          rheology.set(j.id, (await api(`/api/jobs/${encodeURIComponent(j.id)}/profiles`)).rheology || {});
      title.textContent = `sweep ${s.name || s.id} (${s.owner})`;
      const values = pointValues(s);
      const fields = [...new Set(values.flatMap((v) => Object.keys(v)))].filter((f) =>
        values.every((v) => Number.isFinite(Number(v[f]))),
      );
      const head = el(
        "tr",
        {},
        ...["job", "point", "state", "progress", "Ω(h/2)", "± error", "τl*"].map((h) => el("th", { text: h })),
      );
      const table = el("table", { id: "sweep-jobs" }, el("thead", {}, head));
      const body = el("tbody");
      (s.jobs || []).forEach((j, i) => {
        const w = (j.live && j.live.omega) || {};
        const h = (j.live && j.live.histogram) || {};
        const point = Object.entries(values[i] || {})
          .map(([f, v]) => `${f}=${v}`)
          .join(" ");
        body.append(
          el(
            "tr",
            { "data-job-id": j.id },
            el("td", {}, el("a", { href: `/jobs/${encodeURIComponent(j.id)}`, text: j.name || j.id })),
            el("td", { text: point }),
            el("td", { class: `state-${j.state}`, text: j.state }),
            el("td", {}, progressBar((j.live && j.live.progress) || {})),
            el("td", { class: "num", text: w.fit_ok ? fmt(w.omega_mid) : "" }),
            el("td", { class: "num", text: w.fit_ok && num(w.omega_mid_block_err) > 0 ? fmt(w.omega_mid_block_err) : "" }),
            el("td", { class: "num", text: num(h.count) > 0 ? fmt(h.tau_l_star) : "" }),
          ),
        );
      });
      table.append(body);
      area.replaceChildren(table);
      // Ω against a numeric axis of the sweep, γ̇τl at h/2 (from a finished
      // job's results) or τl*, as the points finish.
      const choices = [...fields, GDOT, "τl*"];
      if (!xField || !choices.includes(xField)) xField = choices[0];
      if (!chart) {
        const select = el("select", { id: "sweep-x" }, ...choices.map((f) => el("option", { value: f, text: f })));
        select.value = xField;
        select.addEventListener("change", () => {
          xField = select.value;
          chart = null; // drawn again on the next refresh
        });
        controls.replaceChildren(el("label", {}, "Ω(h/2) against ", select));
        plots.replaceChildren();
        chart = Plots.create(plots, {
          title: "Ω(h/2) so far (with its error)",
          x: xField,
          y: "Ω(h/2)",
          xLog: xField !== "τl*",
          xOffset: true,
          series: [{ label: "Ω(h/2)", line: false }, { label: "+ error", line: false }, { label: "− error", line: false }],
        });
        chart.canvas.id = "plot-sweep-omega";
      }
      const pts = [[], [], []];
      (s.jobs || []).forEach((j, i) => {
        const w = (j.live && j.live.omega) || {};
        if (!w.fit_ok) return;
        const x =
          xField === "τl*"
            ? num(j.live.histogram && j.live.histogram.tau_l_star)
            : xField === GDOT
              ? num((rheology.get(j.id) || {}).gdot_tau_l_mid)
              : Number(values[i][xField]);
        const y = num(w.omega_mid);
        const e = num(w.omega_mid_block_err);
        pts[0].push({ x, y });
        if (e > 0) {
          pts[1].push({ x, y: y + e });
          pts[2].push({ x, y: y - e });
        }
      });
      pts.forEach((p, k) => chart.set(k, p));
    } catch (e) {
      if (e instanceof Unauthenticated) return;
      showError(area, e);
    }
    await sleep(3000);
  }
}

// ---- routing --------------------------------------------------------------

function route() {
  const path = location.pathname;
  let m;
  if ((m = path.match(/^\/jobs\/([A-Za-z0-9-]+)$/))) return jobPage(m[1]);
  if ((m = path.match(/^\/sweeps\/([A-Za-z0-9-]+)$/))) return sweepPage(m[1]);
  return queuePage();
}

route();
