// The identification panels of the playground (after app.js, whose
// helpers they use): damping from a free decay with the fitted curve over
// the record, and modes from measured FRFs with a stabilisation diagram
// whose poles can be picked. Every number comes from the service.
"use strict";

// ------------------------------------------------------------ free decay (5.3.2)

/** The record shown first: 10 s at 100 Hz of 0.1 + e^{−ζωn t} cos(ωd t),
 * ωn = 2π · 1.5 rad/s, ζ = 0.02, with ±0.005 m of seeded noise. */
const DECAY_SAMPLE = { wn: TAU * 1.5, zeta: 0.02, offset: 0.1, rate: 100, seconds: 10 };

function sampleDecay() {
  const { wn, zeta, offset, rate, seconds } = DECAY_SAMPLE;
  const wd = wn * Math.sqrt(1 - zeta * zeta);
  let seed = 12345;
  // Park and Miller's minimal standard generator: exact in doubles
  const noise = () => {
    seed = (seed * 16807) % 2147483647;
    return (seed / 2147483647 - 0.5) * 0.01;
  };
  const lines = [];
  for (let i = 0; i < rate * seconds; i++) {
    const t = i / rate;
    lines.push(String(+(offset + Math.exp(-zeta * wn * t) * Math.cos(wd * t) + noise()).toFixed(6)));
  }
  return lines.join("\n");
}

/** x(t) = C + A e^{−ζωn (t − t₀)} cos(ωd (t − t₀) + φ), the curve the API fitted. */
function decayCurve(r, t) {
  const sigma = r.damping_ratio * r.natural_frequency.rad_s;
  const wd = TAU / r.damped_period_s;
  return t.map((ti) => r.offset + r.amplitude * Math.exp(-sigma * (ti - t[0])) * Math.cos(wd * (ti - t[0]) + r.phase_rad));
}

async function decay() {
  const signal = begin("decay");
  const { values, ...timing } = parseRecord($("d-record").value, num("d-rate"));
  const r = await call("decay", "/v1/identify/free-decay", { signal: { ...timing, displacement: values } }, signal);
  const t = timing.time_s || values.map((_, i) => i / timing.sample_rate_hz);
  const fit = decayCurve(r, t);
  results("d-results", [
    ["Natural frequency", `${p4(inUnit(r.natural_frequency.rad_s))} ${unitLabel()}`],
    ["Damping ratio ζ", p4(r.damping_ratio)],
    ["Log decrement δ", p4(r.log_decrement)],
    ["Damped period [s]", p4(r.damped_period_s)],
    ["Equilibrium [m]", p4(r.offset)],
    ["RMS of the residuals [m]", p4(r.residual_rms)],
  ]);
  playground.decay = { time: t, record: values, fit, answer: r };
  chart("d-plot", {
    title: "The record and the fitted decay",
    series: [{ label: "t [s]" }, { label: "x [m]", stroke: "#90a4ae", width: 1 }, { label: "fit [m]", stroke: "#c62828", width: 2 }],
    scales: { x: { time: false } },
  }, [t, values, fit], `${values.length} samples over ${p4(t.at(-1) - t[0])} s and the fitted decay: natural frequency ${p4(inUnit(r.natural_frequency.rad_s))} ${unitLabel()}, damping ratio ${p4(r.damping_ratio)}.`);
}

$("d-record").value = sampleDecay();
$("d-file").addEventListener("change", async () => {
  const file = $("d-file").files[0];
  if (!file) return;
  $("d-record").value = await file.text();
  decay().catch(() => {});
});

// ------------------------------------------------------------ modes from FRFs

/** The picked poles' frequencies [Hz], and the universal file being used. */
const modesState = (playground.modes = { picks: [], file: null });

/** The FRFs shown first: a 3-mass chain's receptances at every mass for a
 * force on the first, as `f, re, im, …` lines, from `/v1/mdof/sweep`. */
async function sampleFrf(signal) {
  const spring = (dofs) => ({ dofs, stiffness: 4000, damping: 4 });
  const body = {
    model: { masses: [1, 1, 1], springs: [spring([0]), spring([0, 1]), spring([1, 2])] },
    force: { amplitude: [1, 0, 0] },
    frequencies: { unit: "hz", start: 1, end: 25, points: 400 },
    outputs: [0, 1, 2],
  };
  const s = await call("modes", "/v1/mdof/sweep", body, signal);
  const lines = ["# f [Hz], then re, im of X/F [m/N] at masses 1, 2, 3"];
  s.frequency_hz.forEach((f, i) => {
    const parts = s.responses.flatMap((r) => [r.amplitude[i] * Math.cos(r.phase_rad[i]), r.amplitude[i] * Math.sin(r.phase_rad[i])]);
    lines.push([f, ...parts].map((v) => +v.toPrecision(10)).join(", "));
  });
  return lines.join("\n");
}

/** `f, re, im, re, im, …` lines (commas, semicolons, tabs or spaces; `#`
 * and other non-numeric lines skipped) as the API's `frf`, in Hz. */
function parseFrf(text) {
  const rows = text
    .split(/\r?\n/)
    .map((l) => l.trim())
    .filter((l) => l && !l.startsWith("#"))
    .map((l) => l.split(/[\s,;]+/).map(Number))
    .filter((r) => r.every(Number.isFinite));
  const n = Math.max(1, Math.floor(((rows[0] || []).length - 1) / 2));
  const responses = Array.from({ length: n }, (_, j) => ({ re: rows.map((r) => r[1 + 2 * j]), im: rows.map((r) => r[2 + 2 * j]) }));
  return { unit: "hz", frequency: rows.map((r) => r[0]), responses };
}

/** Whether a file's text is a universal file: its first line is `-1`. */
const isUff = (text) => text.split(/\r?\n/).find((l) => l.trim() && !l.trim().startsWith("#"))?.trim() === "-1";

async function modes() {
  const signal = begin("modes");
  const st = modesState;
  const rest = { ...(st.picks.length ? { poles: st.picks } : { modes: Math.round(num("m-modes")) }), diagram: true, reconstruct: true };
  const frf = st.file ? null : parseFrf($("m-frf").value);
  const r = st.file
    ? await call("modes", "/v1/identify/frf", rest, signal, { type: "text/x-uff", name: st.file.name, text: `# request: ${JSON.stringify(rest)}\n${st.file.text}` })
    : await call("modes", "/v1/identify/frf", { frf, ...rest }, signal);
  playground.modes.answer = r;
  $("m-picks").textContent = st.picks.length
    ? `Modes picked near ${st.picks.map(p4).join(", ")} Hz (click a picked pole again to drop it).`
    : "Click a pole of the diagram to choose the modes by hand.";
  results("m-results", r.modes.map((m, k) => [`Mode ${k + 1}`, `${p4(inUnit(m.natural_frequency.rad_s))} ${unitLabel()}, ζ = ${p4(m.damping_ratio)}, MPC ${m.mpc.toFixed(3)}`]));
  drawDiagram(r);
  drawFit(r, frf);
}

/** The stabilisation diagram: each pole at (frequency, order) in three
 * series by its flags, the chosen modes above; a click picks the nearest
 * pole. */
function drawDiagram(r) {
  const f = (p) => inUnit(p.natural_frequency.rad_s);
  const top = r.fit.max_order + 2;
  const xs = [...new Set([...r.diagram.map(f), ...r.modes.map(f)])].sort((a, b) => a - b);
  const at = new Map(xs.map((x, i) => [x, i]));
  const ys = [0, 1, 2, 3].map(() => xs.map(() => null));
  for (const p of r.diagram) ys[p.stable ? 0 : p.frequency_stable ? 1 : 2][at.get(f(p))] = p.order;
  for (const m of r.modes) ys[3][at.get(f(m))] = top;
  const plot = chart("m-diagram", {
    title: "Stabilisation diagram (click a pole to pick it)",
    series: [{ label: `f [${unitLabel()}]` }, marker("stable", "#2e7d32"), marker("stable in frequency", "#ef6c00"), marker("new", "#b0bec5"), marker("chosen mode", "#c62828")],
    scales: { x: { time: false }, y: { range: [0, top + 2] } },
    axes: [{ label: `natural frequency [${unitLabel()}]` }, { label: "model order" }],
  }, [xs, ...ys], `${r.diagram.length} poles of orders 2 to ${r.fit.max_order}, ${r.diagram.filter((p) => p.stable).length} of them stable; ${r.modes.length} modes chosen at ${r.modes.map((m) => p4(f(m))).join(", ")} ${unitLabel()}.`);
  plot.over.addEventListener("click", (e) => {
    const box = plot.over.getBoundingClientRect();
    const [cx, cy] = [e.clientX - box.left, e.clientY - box.top];
    let best = null;
    for (const p of r.diagram) {
      const d = Math.hypot(plot.valToPos(f(p), "x") - cx, plot.valToPos(p.order, "y") - cy);
      if (d < 12 && (!best || d < best.d)) best = { d, p };
    }
    if (best) pick(best.p.natural_frequency.hz);
  });
}

/** Adds a pole's frequency [Hz] to the picks, or drops the pick within 2 % of it. */
function pick(hz) {
  const st = modesState;
  const near = st.picks.findIndex((q) => Math.abs(q / hz - 1) < 0.02);
  if (near >= 0) st.picks.splice(near, 1);
  else st.picks.push(+hz.toPrecision(6));
  st.picks.sort((a, b) => a - b);
  modes().catch(() => {});
}

/** |H| of the first response, measured and fitted (a file's data are not
 * read here: only its fit is drawn). */
function drawFit(r, frf) {
  const fit = r.fit.responses[0];
  const xs = r.fit.frequency.map((hz) => inUnit(hz * TAU));
  const measured = new Map((frf?.frequency || []).map((hz, i) => [hz, Math.hypot(frf.responses[0].re[i], frf.responses[0].im[i])]));
  const data = r.fit.frequency.map((hz) => measured.get(hz) ?? null);
  const fitted = fit.re.map((re, i) => Math.hypot(re, fit.im[i]));
  chart("m-fit", {
    title: "|H| of the first response",
    series: [{ label: `f [${unitLabel()}]` }, { label: "measured", stroke: "#90a4ae", width: 3 }, { label: "fitted", stroke: "#1565c0", width: 1.5 }],
    scales: { x: { time: false }, y: { distr: 3 } },
  }, [xs, data, fitted], `the first FRF's magnitude ${frf ? "measured and " : ""}fitted at ${xs.length} frequencies from ${p4(xs[0])} to ${p4(xs.at(-1))} ${unitLabel()}; relative residual ${p4(r.fit.relative_residual)}.`);
}

async function initModes() {
  $("m-frf").value = await sampleFrf(begin("modes"));
  await modes();
}

$("m-file").addEventListener("change", async () => {
  const file = $("m-file").files[0];
  if (!file) return;
  const text = await file.text();
  modesState.picks = [];
  if (isUff(text)) {
    modesState.file = { name: file.name, text };
    $("m-frf").value = `# ${file.name}: a universal file, posted as it is (text/x-uff)`;
  } else {
    modesState.file = null;
    $("m-frf").value = text;
  }
  modes().catch(() => {});
});
$("m-frf").addEventListener("input", () => {
  modesState.file = null;
  modesState.picks = [];
});
$("m-clear").addEventListener("click", () => {
  modesState.picks = [];
  modes().catch(() => {});
});
wire(["d-record", "d-rate"], decay);
wire(["m-frf", "m-modes"], modes);
$("unit").addEventListener("change", () => {
  playground.ready = Promise.allSettled([playground.ready, decay(), modes()]);
});

playground.ready = Promise.allSettled([playground.ready, decay(), initModes()]);
