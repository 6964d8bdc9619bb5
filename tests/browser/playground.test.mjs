// The playground in a real browser: headless Chromium (Debian's package)
// driven by playwright-core, against the service binary spawned here on a
// free port. VIBRATION_BIN names the binary (default target/debug/...).
// A screenshot is saved to target/browser/playground.png.

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { createServer } from "node:net";
import { mkdirSync, mkdtempSync, readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";
import { chromium } from "playwright-core";

const root = resolve(import.meta.dirname, "../..");
const bin = process.env.VIBRATION_BIN || join(root, "target/debug/vibration-service");
const chromiumPath = process.env.CHROMIUM || "/usr/bin/chromium";
let server, browser, base;

function freePort() {
  return new Promise((ok, fail) => {
    const s = createServer();
    s.listen(0, "127.0.0.1", () => {
      const { port } = s.address();
      s.close(() => ok(port));
    });
    s.on("error", fail);
  });
}

async function waitHealthy(url) {
  for (let i = 0; i < 100; i++) {
    try {
      const r = await fetch(`${url}/health`);
      if (r.ok) return;
    } catch {}
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`the service at ${url} did not become healthy`);
}

before(async () => {
  const port = await freePort();
  base = `http://127.0.0.1:${port}`;
  server = spawn(bin, ["--bind", `127.0.0.1:${port}`, "--log", "warn"], { stdio: ["ignore", "inherit", "inherit"] });
  await waitHealthy(base);
  // a fresh --user-data-dir: playwright takes it as the persistent context's
  browser = await chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), "vibration-chromium-")), {
    executablePath: chromiumPath,
    headless: true,
    viewport: { width: 1100, height: 900 },
    args: [
      "--headless",
      "--no-sandbox",
      "--disable-gpu",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
  });
});

after(async () => {
  await browser?.close();
  server?.kill("SIGTERM");
});

async function openPage() {
  const page = await browser.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(`${base}/`);
  await page.evaluate(() => window.playground.ready);
  return { page, errors };
}

const plotData = (page, id, series) => page.evaluate(([id, s]) => window.playground.plots[id].data[s], [id, series]);

test("a slider changes the plotted free response", async () => {
  const { page, errors } = await openPage();
  assert.equal(await page.textContent("#f-regime"), "underdamped");
  const before = await plotData(page, "f-plot", 1);
  const answer = page.waitForResponse((r) => r.url().endsWith("/v1/sdof/free-response"));
  await page.focus("#f-stiffness");
  for (let i = 0; i < 50; i++) await page.keyboard.press("ArrowRight");
  const r = await (await answer).json();
  await page.waitForFunction(() => window.playground.plots["f-plot"].data.length === 3);
  const after = await plotData(page, "f-plot", 2);
  assert.notDeepEqual(after, before, "the curve did not change");
  assert.deepEqual(after, r.displacement, "the plotted curve is not the API's");
  assert.deepEqual(errors, []);
  await page.close();
});

test("the peak marker sits at the frequency the API returns", async () => {
  const { page, errors } = await openPage();
  const sweep = page.waitForResponse((r) => r.url().endsWith("/v1/sdof/sweep"));
  await page.focus("#g-frequency");
  for (let i = 0; i < 20; i++) await page.keyboard.press("ArrowLeft");
  const s = await (await sweep).json();
  await page.waitForFunction(() => Number(document.getElementById("g-frequency").value) === 6);
  await page.waitForFunction(() => window.playground.forced && window.playground.forced.current === 6);
  const xs = await plotData(page, "g-amplitude", 0);
  const peaks = await plotData(page, "g-amplitude", 3);
  const i = peaks.findIndex((v) => v !== null);
  assert.ok(i >= 0, "no peak marker");
  assert.equal(xs[i], s.peak.frequency.rad_s);
  assert.equal(peaks[i], s.peak.amplitude);
  assert.equal(Number(await page.getAttribute("#g-peak", "data-rad-s")), s.peak.frequency.rad_s);
  // the current-frequency dot is at the slider's value
  const now = await plotData(page, "g-amplitude", 2);
  assert.equal(xs[now.findIndex((v) => v !== null)], 6);
  assert.deepEqual(errors, []);
  await page.close();
});

test("an invalid input shows the API's error message", async () => {
  const { page } = await openPage();
  const answer = page.waitForResponse((r) => r.url().endsWith("/v1/sdof/forced-response") && r.status() === 422);
  await page.fill("#g-mass", "-1");
  const problem = await (await answer).json();
  await page.waitForFunction(() => document.getElementById("forced-error").textContent.length > 0);
  assert.equal(await page.textContent("#forced-error"), problem.detail);
  assert.match(problem.detail, /mass/);
  assert.equal(await page.getAttribute("#forced-error", "role"), "alert");
  // the request is shown as curl
  assert.match(await page.textContent("#forced-request"), /^curl -s http/);
  mkdirSync(join(root, "target/browser"), { recursive: true });
  await page.screenshot({ path: join(root, "target/browser/playground.png"), fullPage: true });
  await page.close();
});

test("the chain's sweep marks the API's resonances", async () => {
  const { page } = await openPage();
  const c = await page.evaluate(() => window.playground.chain);
  assert.equal(c.resonances.length, 3);
  const xs = await plotData(page, "c-sweep", 0);
  const marks = await plotData(page, "c-sweep", 2);
  const at = xs.filter((_, i) => marks[i] !== null);
  assert.deepEqual(at, c.resonances.map((r) => r.frequency.rad_s));
  await page.close();
});

test("each panel links to /docs and the page fits a phone's width", async () => {
  const { page } = await openPage();
  const sections = await page.locator("section").count();
  assert.equal(sections, 8);
  assert.equal(await page.locator("section a[href='/docs/']").count(), sections);
  await page.setViewportSize({ width: 390, height: 800 });
  await page.waitForTimeout(100);
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  assert.ok(overflow <= 1, `the page is ${overflow}px wider than the screen`);
  // every control has a label
  const unlabelled = await page.evaluate(() =>
    [...document.querySelectorAll("input, select")].filter((e) => !e.closest("label") && !e.labels?.length).map((e) => e.id)
  );
  assert.deepEqual(unlabelled, []);
  await page.screenshot({ path: join(root, "target/browser/playground-phone.png"), fullPage: true });
  await page.close();
});

test("a panel that makes two calls shows both requests", async () => {
  const { page } = await openPage();
  const forced = await page.textContent("#forced-request");
  assert.match(forced, /\/v1\/sdof\/forced-response/);
  assert.match(forced, /\/v1\/sdof\/sweep/);
  const chain = await page.textContent("#chain-request");
  assert.match(chain, /\/v1\/modal/);
  assert.match(chain, /\/v1\/mdof\/sweep/);
  await page.close();
});

test("a superseded run is cancelled and never shown", async () => {
  const { page, errors } = await openPage();
  const shown = await page.evaluate(async () => {
    const before = window.playground.aborted;
    document.getElementById("g-frequency").value = "7";
    const first = forced();
    document.getElementById("g-frequency").value = "9";
    const second = forced();
    const outcome = await Promise.allSettled([first, second]);
    return { aborted: window.playground.aborted - before, first: outcome[0].status, error: document.getElementById("forced-error").textContent, current: window.playground.forced.current };
  });
  assert.ok(shown.aborted >= 1, `nothing was aborted: ${JSON.stringify(shown)}`);
  assert.equal(shown.first, "rejected");
  assert.equal(shown.error, "", "an aborted request is not an error");
  assert.equal(shown.current, 9, "the newer run is the one shown");
  assert.deepEqual(errors, []);
  await page.close();
});

test("copy as curl confirms, with a fallback outside a secure context", async () => {
  const { page } = await openPage();
  // no Clipboard API, as on a page reached over plain http
  await page.evaluate(() => Object.defineProperty(Navigator.prototype, "clipboard", { get: () => undefined }));
  await page.click("#forced summary");
  await page.click("button.copy[data-for='forced-request']");
  await page.waitForFunction(() => document.getElementById("forced-request-status").textContent.length > 0);
  const status = await page.textContent("#forced-request-status");
  assert.match(status, /Copied|select/);
  assert.equal(await page.getAttribute("#forced-request-status", "role"), "status");
  await page.close();
});

test("animations pause on demand and stand still for reduced motion", async () => {
  const { page } = await openPage();
  const y = () => page.getAttribute("#h-mass", "y");
  await page.click("#h-pause");
  assert.equal(await page.getAttribute("#h-pause", "aria-pressed"), "true");
  const paused = await y();
  await page.waitForTimeout(300);
  assert.equal(await y(), paused, "a paused animation moved");
  await page.click("#h-pause");
  assert.equal(await page.getAttribute("#h-pause", "aria-pressed"), "false");
  await page.close();

  const still = await browser.newPage();
  await still.emulateMedia({ reducedMotion: "reduce" });
  await still.goto(`${base}/`);
  await still.evaluate(() => window.playground.ready);
  for (const name of ["harmonic", "chain"]) {
    assert.equal(await still.evaluate((n) => window.playground.animations[n].paused, name), true, name);
  }
  const first = await still.getAttribute("#h-mass", "y");
  await still.waitForTimeout(300);
  assert.equal(await still.getAttribute("#h-mass", "y"), first, "the mass moved under reduced motion");
  assert.equal(await still.getAttribute("#c-pause", "aria-pressed"), "true");
  await still.close();
});

test("charts have a text summary and the sweep's data as CSV", async () => {
  const { page } = await openPage();
  const s = await page.evaluate(() => window.playground.last["/v1/sdof/sweep"]);
  const label = await page.getAttribute("#g-amplitude", "aria-label");
  assert.equal(await page.getAttribute("#g-amplitude", "role"), "img");
  assert.match(label, /peak/);
  assert.ok(label.includes(s.peak.frequency.rad_s.toPrecision(6)), label);
  for (const id of ["f-plot", "f-phase", "g-time", "g-phase", "c-sweep"]) {
    assert.ok((await page.getAttribute(`#${id}`, "aria-label")).length > 20, id);
  }
  await page.click("#forced summary");
  const download = page.waitForEvent("download");
  await page.click("button.csv[data-panel='forced']");
  const file = await (await download).path();
  const csv = (await import("node:fs")).readFileSync(file, "utf8");
  const lines = csv.trim().split("\n");
  assert.match(lines[0], /frequency/);
  assert.equal(lines.length, 301, "a header and the sweep's 300 frequencies");
  await page.close();
});

test("one frequency unit for the whole page", async () => {
  const { page, errors } = await openPage();
  await page.selectOption("#unit", "hz");
  await page.evaluate(() => window.playground.ready);
  const units = await page.$$eval(".unit", (els) => [...new Set(els.map((e) => e.textContent))]);
  assert.deepEqual(units, ["Hz"]);
  // the forced slider now reads in Hz: 8 rad/s became 8/2π Hz
  const f = Number(await page.inputValue("#g-frequency"));
  assert.ok(Math.abs(f - 8 / (2 * Math.PI)) < 1e-12, String(f));
  const sweep = await page.evaluate(() => window.playground.last["/v1/sdof/sweep"]);
  assert.deepEqual(await plotData(page, "g-amplitude", 0).then((xs) => xs.includes(sweep.frequency_hz[0])), true);
  const c = await page.evaluate(() => window.playground.chain);
  const xs = await plotData(page, "c-sweep", 0);
  const marks = await plotData(page, "c-sweep", 2);
  assert.deepEqual(xs.filter((_, i) => marks[i] !== null), c.resonances.map((r) => r.frequency.hz));
  assert.match(await page.textContent("#c-modes"), /\[Hz\]/);
  assert.deepEqual(errors, []);
  await page.close();
});

test("an undamped resonance is shown as growth, not an error", async () => {
  const { page, errors } = await openPage();
  // m = 1, k = 100, c = 0 driven at ωn = 10 rad/s
  const r = await page.evaluate(async () => {
    document.getElementById("g-damping").value = "0";
    document.getElementById("g-frequency").value = "10";
    await window.forced();
    return window.playground.last["/v1/sdof/forced-response"];
  });
  assert.equal(r.steady_state, null);
  assert.equal(r.resonant_growth_m_s, 0.05, "F₀ωn/(2k) = 1·10/200");
  assert.match(await page.getAttribute("#g-time", "aria-label"), /no steady state; the amplitude grows by 0\.05000 m\/s/);
  assert.equal(await page.textContent("#forced-error"), "");
  assert.deepEqual(errors, []);
  await page.close();
});

test("a failed call of a run stays shown when its other call succeeds", async () => {
  const { page } = await openPage();
  // the sweep fails at once; the forced response succeeds after it
  const detail = "the sweep failed (injected)";
  await page.route("**/v1/sdof/sweep", (route) =>
    route.fulfill({ status: 422, contentType: "application/problem+json", body: JSON.stringify({ title: "x", status: 422, detail, errors: [] }) })
  );
  await page.route("**/v1/sdof/forced-response", async (route) => {
    await new Promise((r) => setTimeout(r, 200));
    await route.continue();
  });
  await page.evaluate(() => window.forced().catch(() => {}));
  await page.waitForTimeout(400);
  assert.equal(await page.textContent("#forced-error"), detail);
  await page.close();
});

test("the playground and /docs run under their Content-Security-Policy", async () => {
  for (const [path, ready] of [
    ["/", (page) => page.evaluate(() => window.playground.ready)],
    ["/docs/", (page) => page.locator(".opblock").first().waitFor({ timeout: 15000 })],
  ]) {
    const page = await browser.newPage();
    const violations = [];
    page.on("console", (m) => {
      if (m.type() === "error" && /content security policy/i.test(m.text())) violations.push(m.text());
    });
    page.on("pageerror", (e) => violations.push(String(e)));
    const res = await page.goto(`${base}${path}`);
    const headers = res.headers();
    assert.match(headers["content-security-policy"] ?? "", /frame-ancestors 'none'/, path);
    assert.equal(headers["x-content-type-options"], "nosniff", path);
    assert.equal(headers["referrer-policy"], "no-referrer", path);
    await ready(page);
    // violations are reported asynchronously
    await page.waitForTimeout(300);
    assert.deepEqual(violations, [], `${path}: ${violations.join("\n")}`);
    await page.close();
  }
});

test("a pulse's response and its peak are the API's", async () => {
  const { page, errors } = await openPage();
  const answer = page.waitForResponse((r) => r.url().endsWith("/v1/sdof/response"));
  await page.selectOption("#p-kind", "haversine");
  const r = await (await answer).json();
  await page.waitForFunction(() => document.getElementById("p-results").textContent.includes("Largest x"));
  assert.deepEqual(await plotData(page, "p-plot", 1), r.displacement, "the plotted curve is not the API's");
  assert.deepEqual(await plotData(page, "p-load", 1), r.load);
  const dots = await plotData(page, "p-plot", 2);
  const i = dots.findIndex((v) => v !== null);
  const d = r.peaks.displacement;
  const top = Math.abs(d.max) >= Math.abs(d.min);
  assert.equal(r.time_s[i], top ? d.max_time_s : d.min_time_s, "the dot is not at the API's peak time");
  assert.equal(dots[i], top ? d.max : d.min);
  assert.ok((await page.textContent("#p-results")).includes(d.max.toPrecision(6)));
  // an impulse has a magnitude, not an amplitude and a duration
  const impulse = page.waitForRequest((q) => q.url().endsWith("/v1/sdof/response"));
  await page.selectOption("#p-kind", "impulse");
  const sent = (await impulse).postDataJSON();
  assert.deepEqual(Object.keys(sent.load).sort(), ["kind", "magnitude"]);
  assert.ok(await page.isDisabled("#p-duration"));
  assert.deepEqual(errors, []);
  await page.close();
});

test("a pasted or uploaded record's spectrum is the API's", async () => {
  const { page, errors } = await openPage();
  // "time, value" lines with a header: the record is sent with its instants
  const lines = ["t,a"];
  for (let i = 0; i <= 200; i++) lines.push(`${i / 20000},${i <= 100 ? 100 * Math.sin((Math.PI * i) / 100) : 0}`);
  const request = page.waitForRequest((q) => q.url().endsWith("/v1/spectrum/shock"));
  const answer = page.waitForResponse((r) => r.url().endsWith("/v1/spectrum/shock"));
  await page.fill("#s-record", lines.join("\n"));
  const sent = (await request).postDataJSON();
  assert.equal(sent.record.time_s.length, 201);
  assert.equal(sent.record.values[50], 100);
  const r = await (await answer).json();
  await page.waitForFunction((n) => window.playground.spectrum && window.playground.spectrum.ys.length === n, r.maximax.length);
  assert.deepEqual(await plotData(page, "s-plot", 1), r.maximax, "the plotted spectrum is not the API's");
  // a file: one value a line, at the sample rate; the response spectrum by period
  await page.selectOption("#s-kind", "response");
  const file = Array.from({ length: 40 }, (_, i) => (i < 20 ? 9.81 * Math.sin((Math.PI * i) / 19) : 0)).join("\n");
  const upload = page.waitForResponse((r) => r.url().endsWith("/v1/spectrum/response") && r.request().postDataJSON().record.values.length === 40);
  await page.setInputFiles("#s-file", { name: "record.txt", mimeType: "text/plain", buffer: Buffer.from(file) });
  assert.equal((await upload).status(), 200);
  assert.equal((await upload).status(), 200);
  const rs = await (await upload).json();
  const sentRs = (await upload).request().postDataJSON();
  assert.equal(sentRs.damping_ratios[0], 0.05);
  await page.waitForFunction(() => window.playground.spectrum.kind === "response" && window.playground.spectrum.ys.length > 0);
  const plotted = await plotData(page, "s-plot", 1);
  // plotted along frequency: the API's periods reversed
  assert.deepEqual(plotted, [...rs.spectra[0].pseudo_acceleration].reverse());
  assert.deepEqual(errors, []);
  await page.close();
});

test("a free decay's ωn and ζ are the record's, with the API's fitted curve over it", async () => {
  const { page, errors } = await openPage();
  await page.waitForFunction(() => window.playground.decay);
  const { answer: r, time, fit } = await page.evaluate(() => window.playground.decay);
  // the sample record: ωn = 2π · 1.5 rad/s, ζ = 0.02 under ±0.005 m of noise
  assert.ok(Math.abs(r.natural_frequency.rad_s / (2 * Math.PI * 1.5) - 1) < 2e-3, JSON.stringify(r));
  assert.ok(Math.abs(r.damping_ratio / 0.02 - 1) < 0.05, JSON.stringify(r));
  // the plotted fit is C + A e^{−σt} cos(ωd t + φ) of the answer, and stays within the noise of the record
  const plotted = await plotData(page, "d-plot", 2);
  assert.deepEqual(plotted, fit);
  const record = await plotData(page, "d-plot", 1);
  const worst = Math.max(...record.map((x, i) => Math.abs(x - fit[i])));
  assert.ok(worst < 0.012, `the fit strays ${worst} m from the record`);
  const sigma = r.damping_ratio * r.natural_frequency.rad_s;
  const at = 250;
  const expected = r.offset + r.amplitude * Math.exp(-sigma * time[at]) * Math.cos((2 * Math.PI / r.damped_period_s) * time[at] + r.phase_rad);
  assert.ok(Math.abs(plotted[at] - expected) < 1e-12);
  // a file: "time, value" lines with a header
  const lines = ["t,x"];
  for (let i = 0; i < 600; i++) lines.push(`${i / 50},${Math.exp(-0.05 * 2 * Math.PI * (i / 50)) * Math.cos(2 * Math.PI * Math.sqrt(1 - 0.0025) * (i / 50))}`);
  const upload = page.waitForResponse((q) => q.url().endsWith("/v1/identify/free-decay") && q.request().postDataJSON().signal.time_s?.length === 600);
  await page.setInputFiles("#d-file", { name: "decay.csv", mimeType: "text/csv", buffer: Buffer.from(lines.join("\n")) });
  const fromFile = await (await upload).json();
  assert.ok(Math.abs(fromFile.damping_ratio / 0.05 - 1) < 1e-6, JSON.stringify(fromFile));
  assert.ok(Math.abs(fromFile.natural_frequency.hz - 1) < 1e-6, JSON.stringify(fromFile));
  assert.deepEqual(errors, []);
  await page.close();
});

test("FRFs give the chain's modes, a clicked pole chooses a mode, a universal file is posted as it is", async () => {
  const { page, errors } = await openPage();
  await page.waitForFunction(() => window.playground.modes.answer);
  const first = await page.evaluate(() => window.playground.modes.answer);
  // the sample is /v1/mdof/sweep of a 3-mass chain: its modes are /v1/modal's
  const spring = (dofs) => ({ dofs, stiffness: 4000, damping: 4 });
  const modal = await (await fetch(`${base}/v1/modal`, {
    method: "POST",
    headers: { "content-type": "application/json" },
    body: JSON.stringify({ model: { masses: [1, 1, 1], springs: [spring([0]), spring([0, 1]), spring([1, 2])] } }),
  })).json();
  assert.equal(first.modes.length, 3);
  first.modes.forEach((m, k) => {
    const truth = modal.modes[k];
    assert.ok(Math.abs(m.natural_frequency.rad_s / truth.natural_frequency.rad_s - 1) < 1e-4, JSON.stringify([m, truth]));
  });
  const listed = await page.textContent("#m-results");
  assert.ok(listed.includes("Mode 3"), listed);
  // click the highest stable pole of the second mode: it alone is chosen
  const target = first.diagram.filter((p) => p.stable && Math.abs(p.natural_frequency.hz / first.modes[1].natural_frequency.hz - 1) < 0.01).at(-1);
  await page.locator("#m-diagram").scrollIntoViewIfNeeded();
  const box = await page.evaluate(([hz, order]) => {
    const u = window.playground.plots["m-diagram"];
    const r = u.over.getBoundingClientRect();
    const x = u.valToPos(unit() === "hz" ? hz : hz * 2 * Math.PI, "x");
    return { x: r.left + x, y: r.top + u.valToPos(order, "y") };
  }, [target.natural_frequency.hz, target.order]);
  const picked = page.waitForResponse((q) => q.url().endsWith("/v1/identify/frf") && q.request().postDataJSON().poles);
  await page.mouse.click(box.x, box.y);
  const sent = (await picked).request().postDataJSON();
  assert.deepEqual(sent.poles, [+target.natural_frequency.hz.toPrecision(6)]);
  assert.equal(sent.modes, undefined);
  const one = await (await picked).json();
  assert.equal(one.modes.length, 1);
  assert.ok(Math.abs(one.modes[0].natural_frequency.rad_s / first.modes[1].natural_frequency.rad_s - 1) < 1e-6);
  await page.waitForFunction(() => window.playground.modes.answer.modes.length === 1);
  assert.ok((await page.textContent("#m-picks")).includes("Modes picked near"));
  // a universal file written by pyuff goes out as text/x-uff, its answer as the API's
  const file = readFileSync(join(root, "tests/api/fixtures/chain3.uff"));
  const uff = page.waitForResponse((q) => q.url().endsWith("/v1/identify/frf") && q.request().headers()["content-type"] === "text/x-uff");
  await page.setInputFiles("#m-file", { name: "chain3.uff", mimeType: "text/plain", buffer: file });
  const fromFile = await (await uff).json();
  const direct = await (await fetch(`${base}/v1/identify/frf`, {
    method: "POST",
    headers: { "content-type": "text/x-uff" },
    body: `# request: {"modes": 3, "diagram": true, "reconstruct": true}\n${file}`,
  })).json();
  assert.deepEqual(fromFile.modes, direct.modes);
  assert.ok((await page.textContent("#modes-request")).includes("--data-binary @'chain3.uff'"));
  assert.deepEqual(errors, []);
  await page.close();
});
