// The playground: every number comes from the service's /v1 API.
"use strict";

const $ = (id) => document.getElementById(id);
const num = (id) => Number($(id).value);
const playground = (window.playground = { plots: {}, last: {}, requests: {}, sweeps: {}, animations: {}, aborted: 0 });
const reducedMotion = window.matchMedia("(prefers-reduced-motion: reduce)");
const TAU = 2 * Math.PI;

// the forms only hold controls: Enter never submits them (no inline
// handler, which the Content-Security-Policy refuses)
for (const form of document.querySelectorAll("form.controls")) {
  form.addEventListener("submit", (e) => e.preventDefault());
}

// ------------------------------------------------------------ units

/** The frequency unit chosen for the whole page: "rad_s" or "hz". */
const unit = () => $("unit").value;
const unitLabel = () => (unit() === "hz" ? "Hz" : "rad/s");
/** A frequency in rad/s, in the chosen unit. */
const inUnit = (radS) => (unit() === "hz" ? radS / TAU : radS);
/** The grid of a sweep's answer in the chosen unit. */
const gridOf = (s) => (unit() === "hz" ? s.frequency_hz : s.frequency_rad_s);

/** Converts the frequency sliders and labels when the unit changes. */
function changeUnit(from) {
  const k = unit() === from ? 1 : unit() === "hz" ? 1 / TAU : TAU;
  for (const el of document.querySelectorAll("input[data-frequency]")) {
    const v = Number(el.value) * k;
    for (const a of ["min", "max", "step"]) el.setAttribute(a, String(Number(el.getAttribute(a)) * k));
    el.value = String(v);
  }
  for (const el of document.querySelectorAll(".unit")) el.textContent = unitLabel();
}

// ------------------------------------------------------------ requests

/** A curl command reproducing a request. */
function curl(path, body) {
  const json = JSON.stringify(body).replace(/'/g, "'\\''");
  return `curl -s ${location.origin}${path} -H 'content-type: application/json' -d '${json}'`;
}

const runs = {};
/** Starts a new run of a panel: aborts the requests of the run before
 * (a slow older answer never overwrites a newer one) and clears its error
 * line, which any failed request of this run then fills. */
function begin(panel) {
  if (runs[panel]) runs[panel].abort();
  runs[panel] = new AbortController();
  playground.requests[panel] = new Map();
  const error = $(`${panel}-error`);
  error.textContent = "";
  delete error.dataset.pointers;
  return runs[panel].signal;
}

/** POSTs `body` to `path` for a panel's run (or, given `file` = {type,
 * text, name}, that file's text as a body of its media type): shows every
 * request of the run, and the API's problem detail in the panel's error
 * line when one fails. */
async function call(panel, path, body, signal, file) {
  const requests = playground.requests[panel];
  requests.set(path, file ? `curl -s ${location.origin}${path} -H 'content-type: ${file.type}' --data-binary @'${file.name}'` : curl(path, body));
  $(`${panel}-request`).textContent = [...requests.values()].join("\n\n");
  const error = $(`${panel}-error`);
  let answer;
  try {
    const r = await fetch(path, {
      method: "POST",
      headers: { "content-type": file ? file.type : "application/json" },
      body: file ? file.text : JSON.stringify(body),
      signal,
    });
    answer = await r.json();
    if (signal.aborted) throw new DOMException("superseded", "AbortError");
    if (!r.ok) {
      const where = (answer.errors || []).map((e) => e.pointer).filter(Boolean);
      error.textContent = answer.detail || answer.title || `HTTP ${r.status}`;
      error.dataset.pointers = where.join(" ");
      throw new Error(error.textContent);
    }
  } catch (e) {
    if (e.name === "AbortError") {
      playground.aborted += 1;
      throw e;
    }
    if (!error.textContent) error.textContent = String(e);
    throw e;
  }
  playground.last[path] = answer;
  return answer;
}

/** Runs `f` once, `ms` after the last of a burst of calls. */
function debounce(f, ms = 120) {
  let timer;
  return (...args) => {
    clearTimeout(timer);
    timer = setTimeout(() => f(...args).catch(() => {}), ms);
  };
}

// ------------------------------------------------------------ charts

function width(el) {
  return Math.max(200, Math.min(el.clientWidth || 500, 700));
}

// charts follow their boxes when the window changes size
window.addEventListener("resize", () => {
  for (const [id, plot] of Object.entries(playground.plots)) plot.setSize({ width: width($(id)), height: 240 });
});

/** Replaces the uPlot chart in element `id`; `summary` is its text
 * alternative for screen readers. */
function chart(id, opts, data, summary) {
  const el = $(id);
  if (playground.plots[id]) playground.plots[id].destroy();
  const plot = new uPlot({ width: width(el), height: 240, ...opts }, data, el);
  playground.plots[id] = plot;
  el.setAttribute("role", "img");
  el.setAttribute("aria-label", `${opts.title}. ${summary}`);
  return plot;
}

const marker = (label, stroke) => ({ label, stroke, width: 0, points: { show: true, size: 10, fill: stroke }, paths: () => null });
const p4 = (v) => Number(v).toPrecision(4);

// ------------------------------------------------------------ animations

/** A looping drawing `draw(t)` that a button pauses and that stands still
 * (at `still` seconds) when the user prefers reduced motion (WCAG 2.2.2). */
function animation(name, buttonId) {
  const button = $(buttonId);
  const a = { paused: reducedMotion.matches, t: 0, still: 0, draw: null, frame: 0 };
  const loop = (now) => {
    a.t = (now - a.start) / 1000;
    a.draw(a.t);
    a.frame = requestAnimationFrame(loop);
  };
  a.play = (draw, still) => {
    if (draw) [a.draw, a.still, a.t] = [draw, still, still];
    cancelAnimationFrame(a.frame);
    button.setAttribute("aria-pressed", String(a.paused));
    button.textContent = a.paused ? "Play animation" : "Pause animation";
    if (!a.draw) return;
    if (a.paused) {
      a.draw(a.t);
      return;
    }
    a.start = performance.now() - a.t * 1000;
    a.frame = requestAnimationFrame(loop);
  };
  button.addEventListener("click", () => {
    a.paused = !a.paused;
    a.play();
  });
  reducedMotion.addEventListener("change", () => {
    a.paused = reducedMotion.matches;
    a.play();
  });
  playground.animations[name] = a;
  return a;
}

// ------------------------------------------------------------ harmonic (5.1.4)

const harmonicAnim = animation("harmonic", "h-pause");
async function harmonic() {
  const signal = begin("harmonic");
  const f = num("h-frequency");
  $("h-frequency-out").textContent = p4(f);
  const body = { displacement_amplitude: num("h-amplitude"), frequency: { [unit()]: f } };
  const r = await call("harmonic", "/v1/harmonic", body, signal);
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
  const draw = (t) => {
    const x = r.displacement_amplitude * Math.sin(w * t) * Math.min(scale, 1e6);
    const y = 150 + Math.max(-60, Math.min(60, x * 0.8));
    $("h-mass").setAttribute("y", y);
    const pts = [];
    for (let i = 0; i <= 12; i++) pts.push(`${60 + (i % 2 ? 15 : -15) * (i > 0 && i < 12)},${10 + (i * (y - 10)) / 12}`);
    $("h-spring").setAttribute("points", pts.join(" "));
  };
  // standing still, the mass is drawn at its lowest point (a quarter period)
  harmonicAnim.play(draw, Math.PI / (2 * w));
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
  const signal = begin("free");
  const body = {
    system: freeSystem(),
    initial: { displacement: num("f-x0"), velocity: num("f-v0") },
    time: { start: 0, end: 5, samples: 500 },
  };
  const r = await call("free", "/v1/sdof/free-response", body, signal);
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
  const peak = Math.max(...r.displacement.map(Math.abs));
  chart("f-plot", { title: "x(t)", series, scales: { x: { time: false } } }, data,
    `${freeRuns.length} run(s) over 5 s; the latest is ${r.regime}, starting at ${p4(r.displacement[0])} m, largest |x| ${p4(peak)} m, ending at ${p4(r.displacement.at(-1))} m.`);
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
    [null, ...freeRuns.map((run) => [run.displacement, run.velocity])],
    `velocity against displacement of the same runs; x from ${p4(Math.min(...xs))} to ${p4(Math.max(...xs))} m, v from ${p4(Math.min(...vs))} to ${p4(Math.max(...vs))} m/s.`
  );
}

// ------------------------------------------------------------ forced (5.4.2)

/** The steady state of a forced-response answer in words. */
function steadyText(r, where) {
  return r.steady_state
    ? `${where}: steady amplitude ${p4(r.steady_state.amplitude)} m, phase ${p4(r.steady_state.phase_rad)} rad.`
    : `${where}: undamped resonance, no steady state; the amplitude grows by ${p4(r.resonant_growth_m_s)} m/s.`;
}

function excitation(kind, frequency) {
  const e = kind === "rotor" ? { kind, rotor_mass: 0.1 * num("g-mass"), eccentricity: 0.01 } : { kind, amplitude: kind === "base" ? 0.01 : 1 };
  if (frequency !== undefined) e.frequency = { [unit()]: frequency };
  return e;
}

async function forced() {
  const signal = begin("forced");
  const w = num("g-frequency");
  $("g-frequency-out").textContent = p4(w);
  const kind = $("g-kind").value;
  const system = { mass: num("g-mass"), stiffness: num("g-stiffness"), damping: num("g-damping") };
  const periods = 10;
  const omega = unit() === "hz" ? w * TAU : w;
  const body = { system, excitation: excitation(kind, w), time: { start: 0, end: (periods * TAU) / omega, samples: 600 } };
  const sweepBody = {
    system,
    excitation: excitation(kind),
    frequencies: { unit: unit(), start: inUnit(0.5), end: inUnit(30), points: 300 },
  };
  // both requests of the run go out together
  const [r, s] = await Promise.all([
    call("forced", "/v1/sdof/forced-response", body, signal),
    call("forced", "/v1/sdof/sweep", sweepBody, signal),
  ]);
  playground.sweeps.forced = { path: "/v1/sdof/sweep", body: sweepBody };
  const transient = $("g-transient").checked;
  const x = transient ? r.displacement : r.steady_displacement;
  chart(
    "g-time",
    { title: transient ? "x(t), from rest" : "x(t), steady state", series: [{ label: "t [s]" }, { label: "x [m]", stroke: "#1565c0" }], scales: { x: { time: false } } },
    [r.time_s, x],
    steadyText(r, `${periods} periods at ${p4(w)} ${unitLabel()}`)
  );
  // the grid plus the exact peak and the current frequency, so the markers sit
  // where the API puts them
  const grid = gridOf(s);
  const peak = s.peak ? s.peak.frequency[unit()] : null;
  const xs = [...grid];
  const extra = [w, peak].filter((v) => v !== null);
  for (const v of extra) if (!xs.includes(v)) xs.push(v);
  xs.sort((a, b) => a - b);
  const at = new Map(grid.map((f, i) => [f, i]));
  const pick = (arr) => xs.map((f) => (at.has(f) ? arr[at.get(f)] : null));
  const amp = pick(s.amplitude);
  const phase = pick(s.phase_rad);
  // an undamped system at resonance has no steady state: no current dot
  const ss = r.steady_state || { amplitude: null, phase_rad: null };
  const now = xs.map((f) => (f === w ? ss.amplitude : null));
  const nowPhase = xs.map((f) => (f === w ? ss.phase_rad : null));
  const peakSeries = xs.map((f) => (f === peak ? s.peak.amplitude : null));
  playground.forced = { xs, amplitude: amp, peak, peakAmplitude: s.peak && s.peak.amplitude, current: w };
  const peakText = s.peak ? `${peak.toPrecision(6)} ${unitLabel()}, amplitude ${s.peak.amplitude.toPrecision(6)} m` : "none (undamped)";
  $("g-peak").textContent = peakText;
  $("g-peak").dataset.radS = s.peak ? String(s.peak.frequency.rad_s) : "";
  const axis = `ω [${unitLabel()}]`;
  const span = `from ${p4(grid[0])} to ${p4(grid.at(-1))} ${unitLabel()}`;
  chart(
    "g-amplitude",
    {
      title: "Amplitude against frequency",
      series: [{ label: axis }, { label: "X [m]", stroke: "#1565c0", spanGaps: true }, marker("current ω", "#ef6c00"), marker("peak", "#c62828")],
      scales: { x: { time: false } },
    },
    [xs, amp, now, peakSeries],
    `${span}; peak: ${peakText}; ${steadyText(r, `at the current ${p4(w)} ${unitLabel()}`)} The data are offered as CSV below.`
  );
  chart(
    "g-phase",
    {
      title: "Phase against frequency",
      series: [{ label: axis }, { label: "φ [rad]", stroke: "#2e7d32", spanGaps: true }, marker("current ω", "#ef6c00")],
      scales: { x: { time: false } },
    },
    [xs, phase, nowPhase],
    `${span}; the phase lags from ${p4(s.phase_rad[0])} to ${p4(s.phase_rad.at(-1))} rad.`
  );
}

// ------------------------------------------------------------ pulse (any load in time)

/** The pulse of the controls, as the API's `load`. */
function pulseLoad() {
  const kind = $("p-kind").value;
  $("p-duration-out").textContent = $("p-duration").value;
  const impulse = kind === "impulse";
  $("p-amplitude-label").textContent = impulse ? "Impulse I [N·s]" : "Amplitude F [N]";
  $("p-duration").disabled = impulse || kind === "step";
  if (impulse) return { kind, magnitude: num("p-amplitude") };
  if (kind === "step") return { kind, amplitude: num("p-amplitude") };
  return { kind, amplitude: num("p-amplitude"), duration_s: num("p-duration") };
}

/** Fills a results list with [label, value] pairs. */
function results(id, pairs) {
  $(id).innerHTML = "";
  for (const [k, v] of pairs) {
    const dt = document.createElement("dt");
    dt.textContent = k;
    const dd = document.createElement("dd");
    dd.textContent = v;
    $(id).append(dt, dd);
  }
}

async function pulse() {
  const signal = begin("pulse");
  const body = {
    system: { mass: num("p-mass"), stiffness: num("p-stiffness"), damping: num("p-damping") },
    load: pulseLoad(),
    time: { start: 0, end: num("p-end"), samples: 601 },
  };
  const r = await call("pulse", "/v1/sdof/response", body, signal);
  const d = r.peaks.displacement;
  const f = r.peaks.transmitted_force;
  const at = (v, t) => `${Number(v).toPrecision(6)} at ${p4(t)} s`;
  results("p-results", [
    ["Natural frequency", `${p4(inUnit(r.natural_frequency.rad_s))} ${unitLabel()}`],
    ["Damping ratio ζ", p4(r.damping_ratio)],
    ["Largest x [m]", at(d.max, d.max_time_s)],
    ["Smallest x [m]", at(d.min, d.min_time_s)],
    ["Largest |force on the support| [N]", f ? Number(f.abs_max).toPrecision(6) : "–"],
  ]);
  playground.pulse = { peak: d, time: r.time_s, displacement: r.displacement };
  // the peak as a dot on the sample the API names
  const peakT = Math.abs(d.max) >= Math.abs(d.min) ? d.max_time_s : d.min_time_s;
  const dot = r.time_s.map((t, i) => (t === peakT ? r.displacement[i] : null));
  const span = `over ${p4(r.time_s.at(-1))} s`;
  chart("p-load", { title: "Load F(t)", series: [{ label: "t [s]" }, { label: "F [N]", stroke: "#ef6c00", width: 2 }], scales: { x: { time: false } } },
    [r.time_s, r.load], `the ${body.load.kind.replace("_", "-")} load ${span}, largest ${p4(Math.max(...r.load))} N.`);
  chart("p-plot", {
    title: "x(t)",
    series: [{ label: "t [s]" }, { label: "x [m]", stroke: "#1565c0", width: 2 }, marker("peak |x|", "#c62828")],
    scales: { x: { time: false } },
  }, [r.time_s, r.displacement, dot], `the displacement ${span}: largest ${at(d.max, d.max_time_s)} m, smallest ${at(d.min, d.min_time_s)} m.`);
}

// ------------------------------------------------------------ spectra of a record

/** A half-sine shock of 50 g for 11 ms at 10 kHz, as the record shown
 * first. */
function sampleRecord() {
  const rate = 10000, n = 111;
  const lines = [];
  for (let i = 0; i < n; i++) lines.push(String(+(490.5 * Math.sin((Math.PI * i) / (n - 1))).toFixed(6)));
  return lines.join("\n");
}

/** The pasted record as the API's `record`: one value a line (at the
 * sample rate), or "time, value" lines (commas, semicolons, tabs or
 * spaces; a header line is skipped), `rate` samples a second. */
function parseRecord(text, rate) {
  const rows = text
    .split(/\r?\n/)
    .map((l) => l.trim())
    .filter((l) => l && !l.startsWith("#"))
    .map((l) => l.split(/[\s,;]+/).map(Number));
  const numeric = rows.filter((r) => r.every(Number.isFinite));
  if (numeric.length > 0 && numeric[0].length >= 2) {
    return { time_s: numeric.map((r) => r[0]), values: numeric.map((r) => r[1]) };
  }
  return { sample_rate_hz: rate, values: numeric.map((r) => r[0]) };
}

async function spectrum() {
  const signal = begin("spectrum");
  const shock = $("s-kind").value === "shock";
  $("s-damping-label").textContent = shock ? "Q" : "Damping ratio ζ";
  const record = parseRecord($("s-record").value, num("s-rate"));
  const frequencies = { unit: "hz", start: num("s-start"), end: num("s-end"), points: 60, spacing: "log" };
  const body = shock
    ? { record, frequencies, q: num("s-damping") }
    : { record, periods: { start: 1 / num("s-end"), end: 1 / num("s-start"), points: 60, spacing: "log" }, damping_ratios: [num("s-damping")] };
  const r = await call("spectrum", shock ? "/v1/spectrum/shock" : "/v1/spectrum/response", body, signal);
  // the response spectrum is ordered by period: turn it to frequency
  const order = r.frequency_hz.map((_, i) => i).sort((a, b) => r.frequency_hz[a] - r.frequency_hz[b]);
  const pick = (a) => order.map((i) => a[i]);
  const xs = pick(unit() === "hz" ? r.frequency_hz : r.frequency_hz.map((f) => f * TAU));
  const ys = shock ? pick(r.maximax) : pick(r.spectra[0].pseudo_acceleration);
  const label = shock ? "maximax |ẍ| [m/s²]" : "PSa [m/s²]";
  const top = order[ys.indexOf(Math.max(...ys))];
  const peakF = unit() === "hz" ? r.frequency_hz[top] : r.frequency_hz[top] * TAU;
  playground.spectrum = { xs, ys, kind: shock ? "shock" : "response" };
  const warnings = r.warnings.length ? ` Warnings: ${r.warnings.join(" ")}` : "";
  $("s-summary").textContent = `${record.values.length} samples; largest ${label} ${p4(Math.max(...ys))} at ${p4(peakF)} ${unitLabel()}.${warnings}`;
  chart("s-plot", {
    title: shock ? `Shock response spectrum, Q = ${p4(r.q)}` : `Response spectrum, ζ = ${p4(r.spectra[0].damping_ratio)}`,
    series: [{ label: `f [${unitLabel()}]` }, { label, stroke: "#6a1b9a", width: 2 }],
    scales: { x: { time: false, distr: 3 }, y: { distr: 3 } },
    axes: [{ label: `natural frequency [${unitLabel()}]` }, { label }],
  }, [xs, ys], `${label} on ${xs.length} natural frequencies from ${p4(xs[0])} to ${p4(xs.at(-1))} ${unitLabel()}, largest ${p4(Math.max(...ys))} m/s² at ${p4(peakF)} ${unitLabel()}.`);
}

$("s-record").value = sampleRecord();
// each spectrum's own damping measure: Q for the shock spectrum, ζ (below 1) for the other
$("s-kind").addEventListener("change", () => {
  $("s-damping").value = $("s-kind").value === "shock" ? "10" : "0.05";
});
$("s-file").addEventListener("change", async () => {
  const file = $("s-file").files[0];
  if (!file) return;
  $("s-record").value = await file.text();
  spectrum().catch(() => {});
});

// ------------------------------------------------------------ chain (5.6)

const chainAnim = animation("chain", "c-pause");
function chainModel() {
  const n = Math.max(1, Math.min(20, Math.round(num("c-count"))));
  const springs = [{ dofs: [0], stiffness: num("c-stiffness"), damping: num("c-damping") }];
  for (let i = 1; i < n; i++) springs.push({ dofs: [i - 1, i], stiffness: num("c-stiffness"), damping: num("c-damping") });
  return { n, model: { masses: Array(n).fill(num("c-mass")), springs } };
}

async function chain() {
  const signal = begin("chain");
  const { n, model } = chainModel();
  const modal = await call("chain", "/v1/modal", { model, normalization: "max" }, signal);
  const modes = modal.modes;
  const freqs = modes.map((m) => m.natural_frequency[unit()]);
  $("c-modes").textContent = `Natural frequencies [${unitLabel()}]: ` + freqs.map((f) => f.toPrecision(5)).join(", ");
  const k = Math.max(1, Math.min(modes.length, Math.round(num("c-mode")))) - 1;
  animateChain(modes[k], n);
  const wmax = freqs[freqs.length - 1];
  const body = {
    model,
    force: { amplitude: [1, ...Array(n - 1).fill(0)] },
    frequencies: { unit: unit(), start: 0.02 * wmax, end: 1.3 * wmax, points: 400 },
    outputs: [0],
  };
  const s = await call("chain", "/v1/mdof/sweep", body, signal);
  playground.sweeps.chain = { path: "/v1/mdof/sweep", body };
  const fOf = (m) => m.frequency[unit()];
  const marks = [...s.resonances.map((r) => ["res", r]), ...s.antiresonances.map((r) => ["anti", r])];
  const grid = gridOf(s);
  const xs = [...grid];
  for (const [, m] of marks) if (!xs.includes(fOf(m))) xs.push(fOf(m));
  xs.sort((a, b) => a - b);
  const at = new Map(grid.map((f, i) => [f, i]));
  const amp = xs.map((f) => (at.has(f) ? s.responses[0].amplitude[at.get(f)] : null));
  const series = (kind) => xs.map((f) => {
    const m = marks.find(([k2, m2]) => k2 === kind && fOf(m2) === f);
    return m ? m[1].amplitude : null;
  });
  playground.chain = { xs, amplitude: amp, resonances: s.resonances, antiresonances: s.antiresonances };
  const list = (ms) => ms.map((m) => p4(fOf(m))).join(", ") || "none";
  chart(
    "c-sweep",
    {
      title: "Amplitude of mass 1 (force on mass 1)",
      series: [{ label: `ω [${unitLabel()}]` }, { label: "X₁ [m]", stroke: "#1565c0", spanGaps: true }, marker("resonance", "#c62828"), marker("anti-resonance", "#2e7d32")],
      scales: { x: { time: false }, y: { distr: 3 } },
    },
    [xs, amp, series("res"), series("anti")],
    `from ${p4(grid[0])} to ${p4(grid.at(-1))} ${unitLabel()}; resonances at ${list(s.resonances)} ${unitLabel()}; anti-resonances at ${list(s.antiresonances)} ${unitLabel()}. The data are offered as CSV below.`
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
  const draw = (t) => {
    const phase = Math.sin(t * TAU * 0.5);
    boxes.forEach((b, i) => b.setAttribute("x", 10 + gap * (i + 1) - 8 + 0.4 * gap * mode.shape[i] * phase));
  };
  // standing still, the chain is drawn at its largest deflection
  chainAnim.play(draw, 0.5);
}

// ------------------------------------------------------------ copy and data

/** Copies `text`: the Clipboard API where the page is a secure context,
 * else a selected textarea and `execCommand("copy")`. */
async function copyText(text) {
  if (window.isSecureContext && navigator.clipboard) {
    try {
      await navigator.clipboard.writeText(text);
      return true;
    } catch {}
  }
  const area = document.createElement("textarea");
  area.value = text;
  area.setAttribute("readonly", "");
  Object.assign(area.style, { position: "fixed", top: "0", opacity: "0" });
  document.body.append(area);
  area.select();
  let ok = false;
  try {
    ok = document.execCommand("copy");
  } catch {}
  area.remove();
  return ok;
}

for (const b of document.querySelectorAll("button.copy")) {
  b.addEventListener("click", async () => {
    const pre = $(b.dataset.for);
    const status = $(`${b.dataset.for}-status`);
    if (await copyText(pre.textContent)) {
      status.textContent = "Copied to the clipboard.";
    } else {
      // leave the command selected for a manual copy
      getSelection().selectAllChildren(pre);
      status.textContent = "This browser refused to copy: the command is selected, copy it with Ctrl+C.";
    }
  });
}

/** Downloads the CSV of a panel's last sweep (the API's `text/csv`). */
async function sweepCsv(panel) {
  const { path, body } = playground.sweeps[panel];
  const r = await fetch(path, { method: "POST", headers: { "content-type": "application/json", accept: "text/csv" }, body: JSON.stringify(body) });
  const link = document.createElement("a");
  link.href = URL.createObjectURL(await r.blob());
  link.download = `${panel}-sweep.csv`;
  document.body.append(link);
  link.click();
  link.remove();
}

for (const b of document.querySelectorAll("button.csv")) b.addEventListener("click", () => sweepCsv(b.dataset.panel));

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
wire(["p-kind", "p-amplitude", "p-duration", "p-mass", "p-stiffness", "p-damping", "p-end"], pulse, ["input", "change"]);
wire(["s-kind", "s-record", "s-rate", "s-damping", "s-start", "s-end"], spectrum, ["input", "change"]);
let shownUnit = unit();
$("unit").addEventListener("change", () => {
  changeUnit(shownUnit);
  shownUnit = unit();
  playground.ready = Promise.allSettled([harmonic(), forced(), chain(), pulse(), spectrum()]);
});

playground.ready = Promise.allSettled([harmonic(), free(), forced(), chain(), pulse(), spectrum()]);
