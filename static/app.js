// The playground: every number comes from the service's /v1 API.
"use strict";

const $ = (id) => document.getElementById(id);
const num = (id) => Number($(id).value);
const playground = (window.playground = { plots: {}, last: {} });

/** A curl command reproducing a request. */
function curl(path, body) {
  const json = JSON.stringify(body).replace(/'/g, "'\\''");
  return `curl -s ${location.origin}${path} -H 'content-type: application/json' -d '${json}'`;
}

/** POSTs `body` to `path` for a panel: shows the request, and the API's
 * problem detail in the panel's error line when it fails. */
async function call(panel, path, body) {
  $(`${panel}-request`).textContent = curl(path, body);
  const error = $(`${panel}-error`);
  let answer;
  try {
    const r = await fetch(path, {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify(body),
    });
    answer = await r.json();
    if (!r.ok) {
      const where = (answer.errors || []).map((e) => e.pointer).filter(Boolean);
      error.textContent = answer.detail || answer.title || `HTTP ${r.status}`;
      error.dataset.pointers = where.join(" ");
      throw new Error(error.textContent);
    }
  } catch (e) {
    if (!error.textContent) error.textContent = String(e);
    throw e;
  }
  error.textContent = "";
  delete error.dataset.pointers;
  playground.last[panel] = answer;
  return answer;
}

/** Runs `f` at most once per animation frame after the last call. */
function debounce(f, ms = 120) {
  let timer;
  return (...args) => {
    clearTimeout(timer);
    timer = setTimeout(() => f(...args).catch(() => {}), ms);
  };
}

function width(el) {
  return Math.max(200, Math.min(el.clientWidth || 500, 700));
}

// charts follow their boxes when the window changes size
window.addEventListener("resize", () => {
  for (const [id, plot] of Object.entries(playground.plots)) plot.setSize({ width: width($(id)), height: 240 });
});

/** Replaces the uPlot chart in element `id`. */
function chart(id, opts, data) {
  const el = $(id);
  if (playground.plots[id]) playground.plots[id].destroy();
  const plot = new uPlot({ width: width(el), height: 240, ...opts }, data, el);
  playground.plots[id] = plot;
  return plot;
}

const marker = (label, stroke) => ({ label, stroke, width: 0, points: { show: true, size: 10, fill: stroke }, paths: () => null });

// ------------------------------------------------------------ harmonic (5.1.4)

let harmonicAnim = null;
async function harmonic() {
  const f = num("h-frequency");
  $("h-frequency-out").textContent = f;
  const body = { displacement_amplitude: num("h-amplitude"), frequency: { hz: f } };
  const r = await call("harmonic", "/v1/harmonic", body);
  $("h-results").innerHTML = "";
  for (const [k, v] of [
    ["Displacement amplitude [m]", r.displacement_amplitude],
    ["Velocity amplitude [m/s]", r.velocity_amplitude],
    ["Acceleration amplitude [m/s²]", r.acceleration_amplitude],
    ["Period [s]", r.period_s],
  ]) {
    const dt = document.createElement("dt");
    dt.textContent = k;
    const dd = document.createElement("dd");
    dd.textContent = Number(v).toPrecision(6);
    $("h-results").append(dt, dd);
  }
  const w = r.frequency.rad_s;
  const scale = 60 / Math.max(r.displacement_amplitude, 1e-12);
  cancelAnimationFrame(harmonicAnim);
  const start = performance.now();
  const step = (now) => {
    const t = (now - start) / 1000;
    const x = r.displacement_amplitude * Math.sin(w * t) * Math.min(scale, 1e6);
    const y = 150 + Math.max(-60, Math.min(60, x * 0.8));
    $("h-mass").setAttribute("y", y);
    const pts = [];
    for (let i = 0; i <= 12; i++) pts.push(`${60 + (i % 2 ? 15 : -15) * (i > 0 && i < 12)},${10 + (i * (y - 10)) / 12}`);
    $("h-spring").setAttribute("points", pts.join(" "));
    harmonicAnim = requestAnimationFrame(step);
  };
  harmonicAnim = requestAnimationFrame(step);
}

// ------------------------------------------------------------ free (5.3.1)

let freeRuns = [];
function freeSystem() {
  const modal = document.querySelector('input[name="f-form"]:checked').value === "modal";
  for (const id of ["f-mass", "f-stiffness", "f-damping", "f-wn", "f-zeta"]) $(`${id}-out`).textContent = $(id).value;
  return modal
    ? { natural_frequency: { rad_s: num("f-wn") }, damping_ratio: num("f-zeta") }
    : { mass: num("f-mass"), stiffness: num("f-stiffness"), damping: num("f-damping") };
}

async function free() {
  const body = {
    system: freeSystem(),
    initial: { displacement: num("f-x0"), velocity: num("f-v0") },
    time: { start: 0, end: 5, samples: 500 },
  };
  const r = await call("free", "/v1/sdof/free-response", body);
  $("f-regime").textContent = r.regime;
  freeRuns.push(r);
  if (freeRuns.length > 5) freeRuns.shift();
  const colours = ["#1565c0", "#ef6c00", "#2e7d32", "#6a1b9a", "#c62828"];
  const series = [{ label: "t [s]" }];
  const data = [r.time_s];
  freeRuns.forEach((run, i) => {
    series.push({ label: `x, run ${i + 1} [m]`, stroke: colours[i % 5], width: i === freeRuns.length - 1 ? 2 : 1 });
    data.push(run.displacement);
  });
  chart("f-plot", { title: "x(t)", series, scales: { x: { time: false } } }, data);
  // the phase plane: v against x (uPlot's x–y mode)
  const xs = freeRuns.flatMap((run) => run.displacement);
  const vs = freeRuns.flatMap((run) => run.velocity);
  const range = (a) => {
    const lo = Math.min(...a), hi = Math.max(...a);
    const pad = (hi - lo) * 0.05 || 1;
    return [lo - pad, hi + pad];
  };
  chart(
    "f-phase",
    {
      title: "Phase plane v(x)",
      mode: 2,
      scales: { x: { time: false, range: range(xs) }, y: { range: range(vs) } },
      axes: [{ label: "x [m]" }, { label: "v [m/s]" }],
      series: [{}, ...freeRuns.map((_, i) => ({ label: `run ${i + 1}`, stroke: colours[i % 5] }))],
      legend: { show: false },
    },
    [null, ...freeRuns.map((run) => [run.displacement, run.velocity])]
  );
}

// ------------------------------------------------------------ forced (5.4.2)

function excitation(kind, frequency) {
  const e = kind === "rotor" ? { kind, rotor_mass: 0.1 * num("g-mass"), eccentricity: 0.01 } : { kind, amplitude: kind === "base" ? 0.01 : 1 };
  if (frequency !== undefined) e.frequency = { rad_s: frequency };
  return e;
}

async function forced() {
  const w = num("g-frequency");
  $("g-frequency-out").textContent = w;
  const kind = $("g-kind").value;
  const system = { mass: num("g-mass"), stiffness: num("g-stiffness"), damping: num("g-damping") };
  const periods = 10;
  const body = { system, excitation: excitation(kind, w), time: { start: 0, end: (periods * 2 * Math.PI) / w, samples: 600 } };
  const r = await call("forced", "/v1/sdof/forced-response", body);
  const transient = $("g-transient").checked;
  chart(
    "g-time",
    { title: transient ? "x(t), from rest" : "x(t), steady state", series: [{ label: "t [s]" }, { label: "x [m]", stroke: "#1565c0" }], scales: { x: { time: false } } },
    [r.time_s, transient ? r.displacement : r.steady_displacement]
  );
  const sweepBody = { system, excitation: excitation(kind), frequencies: { unit: "rad_s", start: 0.5, end: 30, points: 300 } };
  const s = await call("forced", "/v1/sdof/sweep", sweepBody);
  // the grid plus the exact peak and the current frequency, so the markers sit
  // where the API puts them
  const peak = s.peak ? s.peak.frequency.rad_s : null;
  const xs = [...s.frequency_rad_s];
  const extra = [w, peak].filter((v) => v !== null);
  for (const v of extra) if (!xs.includes(v)) xs.push(v);
  xs.sort((a, b) => a - b);
  const at = new Map(s.frequency_rad_s.map((f, i) => [f, i]));
  const pick = (arr) => xs.map((f) => (at.has(f) ? arr[at.get(f)] : null));
  const amp = pick(s.amplitude);
  const phase = pick(s.phase_rad);
  const now = xs.map((f) => (f === w ? r.steady_state.amplitude : null));
  const nowPhase = xs.map((f) => (f === w ? r.steady_state.phase_rad : null));
  const peakSeries = xs.map((f) => (f === peak ? s.peak.amplitude : null));
  playground.forced = { xs, amplitude: amp, peak, peakAmplitude: s.peak && s.peak.amplitude, current: w };
  $("g-peak").textContent = s.peak ? `${peak.toPrecision(6)} rad/s, amplitude ${s.peak.amplitude.toPrecision(6)} m` : "none (undamped)";
  $("g-peak").dataset.radS = peak === null ? "" : String(peak);
  chart(
    "g-amplitude",
    {
      title: "Amplitude against frequency",
      series: [{ label: "ω [rad/s]" }, { label: "X [m]", stroke: "#1565c0", spanGaps: true }, marker("current ω", "#ef6c00"), marker("peak", "#c62828")],
      scales: { x: { time: false } },
    },
    [xs, amp, now, peakSeries]
  );
  chart(
    "g-phase",
    {
      title: "Phase against frequency",
      series: [{ label: "ω [rad/s]" }, { label: "φ [rad]", stroke: "#2e7d32", spanGaps: true }, marker("current ω", "#ef6c00")],
      scales: { x: { time: false } },
    },
    [xs, phase, nowPhase]
  );
}

// ------------------------------------------------------------ chain (5.6)

let chainAnim = null;
function chainModel() {
  const n = Math.max(1, Math.min(20, Math.round(num("c-count"))));
  const springs = [{ dofs: [0], stiffness: num("c-stiffness"), damping: num("c-damping") }];
  for (let i = 1; i < n; i++) springs.push({ dofs: [i - 1, i], stiffness: num("c-stiffness"), damping: num("c-damping") });
  return { n, model: { masses: Array(n).fill(num("c-mass")), springs } };
}

async function chain() {
  const { n, model } = chainModel();
  const modal = await call("chain", "/v1/modal", { model, normalization: "max" });
  const modes = modal.modes;
  $("c-modes").textContent = "Natural frequencies [rad/s]: " + modes.map((m) => m.natural_frequency.rad_s.toPrecision(5)).join(", ");
  const k = Math.max(1, Math.min(modes.length, Math.round(num("c-mode")))) - 1;
  animateChain(modes[k], n);
  const wmax = modes[modes.length - 1].natural_frequency.rad_s;
  const body = {
    model,
    force: { amplitude: [1, ...Array(n - 1).fill(0)] },
    frequencies: { unit: "rad_s", start: 0.02 * wmax, end: 1.3 * wmax, points: 400 },
    outputs: [0],
  };
  const s = await call("chain", "/v1/mdof/sweep", body);
  const marks = [...s.resonances.map((r) => ["res", r]), ...s.antiresonances.map((r) => ["anti", r])];
  const xs = [...s.frequency_rad_s];
  for (const [, m] of marks) if (!xs.includes(m.frequency.rad_s)) xs.push(m.frequency.rad_s);
  xs.sort((a, b) => a - b);
  const at = new Map(s.frequency_rad_s.map((f, i) => [f, i]));
  const amp = xs.map((f) => (at.has(f) ? s.responses[0].amplitude[at.get(f)] : null));
  const series = (kind) => xs.map((f) => {
    const m = marks.find(([k2, m2]) => k2 === kind && m2.frequency.rad_s === f);
    return m ? m[1].amplitude : null;
  });
  playground.chain = { xs, amplitude: amp, resonances: s.resonances, antiresonances: s.antiresonances };
  chart(
    "c-sweep",
    {
      title: "Amplitude of mass 1 (force on mass 1)",
      series: [{ label: "ω [rad/s]" }, { label: "X₁ [m]", stroke: "#1565c0", spanGaps: true }, marker("resonance", "#c62828"), marker("anti-resonance", "#2e7d32")],
      scales: { x: { time: false }, y: { distr: 3 } },
    },
    [xs, amp, series("res"), series("anti")]
  );
}

function animateChain(mode, n) {
  const svg = $("c-animation");
  svg.innerHTML = "";
  const ns = "http://www.w3.org/2000/svg";
  const gap = 380 / (n + 1);
  const boxes = [];
  const wall = document.createElementNS(ns, "line");
  Object.entries({ x1: 5, y1: 10, x2: 5, y2: 70, class: "ground" }).forEach(([k, v]) => wall.setAttribute(k, v));
  svg.append(wall);
  for (let i = 0; i < n; i++) {
    const r = document.createElementNS(ns, "rect");
    Object.entries({ y: 25, width: 16, height: 30, class: "mass" }).forEach(([k, v]) => r.setAttribute(k, v));
    svg.append(r);
    boxes.push(r);
  }
  cancelAnimationFrame(chainAnim);
  const start = performance.now();
  const step = (now) => {
    const phase = Math.sin(((now - start) / 1000) * 2 * Math.PI * 0.5);
    boxes.forEach((b, i) => b.setAttribute("x", 10 + gap * (i + 1) - 8 + 0.4 * gap * mode.shape[i] * phase));
    chainAnim = requestAnimationFrame(step);
  };
  chainAnim = requestAnimationFrame(step);
}

// ------------------------------------------------------------ wiring

function wire(ids, f, events = ["input"]) {
  const g = debounce(f);
  for (const id of ids) for (const e of events) $(id).addEventListener(e, g);
}

wire(["h-amplitude", "h-frequency"], harmonic);
wire(["f-mass", "f-stiffness", "f-damping", "f-wn", "f-zeta", "f-x0", "f-v0"], free);
for (const r of document.querySelectorAll('input[name="f-form"]')) {
  r.addEventListener("change", () => {
    const modal = r.value === "modal" && r.checked;
    $("f-modal").hidden = !modal;
    $("f-physical").hidden = modal;
    free().catch(() => {});
  });
}
$("f-reset").addEventListener("click", () => {
  freeRuns = [];
  free().catch(() => {});
});
wire(["g-kind", "g-mass", "g-stiffness", "g-damping", "g-frequency", "g-transient"], forced, ["input", "change"]);
wire(["c-count", "c-mass", "c-stiffness", "c-damping", "c-mode"], chain);
for (const b of document.querySelectorAll("button.copy")) {
  b.addEventListener("click", () => navigator.clipboard && navigator.clipboard.writeText($(b.dataset.for).textContent));
}

playground.ready = Promise.allSettled([harmonic(), free(), forced(), chain()]);
