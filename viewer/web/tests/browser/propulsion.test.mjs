// Browser tests of what the viewer shows of a propulsion model: each rotor's thrust
// (`thrust[1..4]`) and the battery (`battery_voltage`, `battery_current`, `battery_soc`,
// `battery_power`), in a replay of results that have them, live from QFT2 telemetry
// datagrams and live from `quadfmu run --view` of a plant that has them; and nothing of
// them for results and frames without them. Needs what viewer.test.mjs needs.

import { after, before, describe, it } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { copyFileSync, mkdirSync, mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { createSocket } from "node:dgram";
import { PYTHON, QUADFMU, RESULTS, ROOT, framesDrawn, launch, openViewer, start, stop, until } from "./harness.mjs";

const work = mkdtempSync(path.join(tmpdir(), "quadfmu-viewer-propulsion-"));
mkdirSync(RESULTS, { recursive: true });
const PACKAGE = path.join(path.dirname(QUADFMU), "quadfmu-package");
const KB = 1.5e-5; // Table 1's thrust coefficient: the look of a CSV replayed without --fmu

function readCsv(file) {
  const [header, ...rows] = readFileSync(file, "utf8").trim().split("\n");
  const names = header.split(",");
  const columns = Object.fromEntries(names.map((n) => [n, []]));
  for (const row of rows) row.split(",").forEach((v, i) => columns[names[i]].push(Number(v)));
  return columns;
}

/** A copy of results CSV `from` with the plant's propulsion columns added, each row's
 * values from `values(row)` (an object of column → number), written to `to`. */
function withColumns(from, to, values) {
  const [header, ...rows] = readFileSync(from, "utf8").trim().split("\n");
  const names = header.split(",");
  const added = Object.keys(values(Object.fromEntries(names.map((n) => [n, 0]))));
  const out = [[header, ...added].join(",")];
  for (const row of rows) {
    const fields = row.split(",");
    const v = values(Object.fromEntries(names.map((n, i) => [n, Number(fields[i])])));
    out.push([row, ...added.map((n) => String(v[n]))].join(","));
  }
  writeFileSync(to, out.join("\n") + "\n");
}

/** A copy of results CSV `from` without the plant's propulsion columns (the Quadrotor
 * always has them: its thrusts kb·ω², the battery 0 with its model off). */
function withoutPropulsion(from, to) {
  const [header, ...rows] = readFileSync(from, "utf8").trim().split("\n");
  const names = header.split(",");
  const keep = names.map((n) => !/^plant\.(thrust\[|battery_)/.test(n));
  const pick = (line) => line.split(",").filter((_, i) => keep[i]).join(",");
  writeFileSync(to, [header, ...rows].map(pick).join("\n") + "\n");
}

/** A propulsion model of sorts: thrust 0.9·kb·ω² (so that the arrows differ from kb·ω²),
 * a 4S battery sagging under the current the thrust draws and draining with time. */
function propulsion(r, battery = true) {
  const v = {};
  let total = 0;
  for (let i = 1; i <= 4; i++) {
    v[`plant.thrust[${i}]`] = 0.9 * KB * r[`plant.omega[${i}]`] ** 2;
    total += v[`plant.thrust[${i}]`];
  }
  const current = battery ? 3 * total : 0;
  const voltage = battery ? 16.8 - 0.2 * r.time - 0.01 * current : 0;
  v["plant.battery_voltage"] = voltage;
  v["plant.battery_current"] = current;
  v["plant.battery_soc"] = battery ? 1 - 0.02 * r.time : 0;
  v["plant.battery_power"] = voltage * current;
  return v;
}

const panel = (page) => page.evaluate(() => window.quadfmu.batteryPanel());
const hud = (page) => page.evaluate(() => document.getElementById("hud").textContent);
const near = (a, b, what, eps = 1e-9) => a.forEach((v, i) => assert.ok(Math.abs(v - b[i]) < eps, `${what}: ${a} vs ${b}`));

/** What the battery panel says of voltage, current, soc (0..1) and power (W, or none). */
function panelText(voltage, current, soc, power) {
  let text = `battery ${voltage.toFixed(2).padStart(7)} V\ncurrent ${current.toFixed(2).padStart(7)} A\nsoc     ${(100 * soc).toFixed(1).padStart(7)} %`;
  if (power !== undefined) text += `\npower   ${power.toFixed(1).padStart(7)} W`;
  return text;
}

describe("replay of results with the propulsion model's outputs", () => {
  let browser, seed, file, off, csv;

  before(async () => {
    // 3 s of the seed run, and two copies with the plant's thrusts: with a battery, and
    // with the battery model off (its outputs all zero).
    seed = path.join(work, "seed.csv");
    const raw = path.join(work, "raw.csv");
    execFileSync(QUADFMU, ["run", "--quiet", "--out", raw, "--stop", "3"], { cwd: ROOT });
    withoutPropulsion(raw, seed);
    file = path.join(work, "propulsion.csv");
    withColumns(seed, file, (r) => propulsion(r));
    off = path.join(work, "battery-off.csv");
    withColumns(seed, off, (r) => propulsion(r, false));
    csv = readCsv(file);
    browser = await launch();
  });

  after(async () => {
    await browser?.close();
  });

  it("shows the battery panel with the values at the playback time, the thrust in the HUD", async (t) => {
    const server = await start(["view", file, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    t.after(() => stop(server.child));
    const { page, errors } = await openViewer(browser, server.url);
    t.after(() => page.close());
    await page.evaluate(() => window.quadfmu.pause());
    for (const time of [0.5, 2.25]) {
      const k = Math.round(time * 1000);
      assert.equal(csv.time[k], time);
      await page.evaluate((t) => window.quadfmu.seek(t), time);
      const s = await page.evaluate(() => window.quadfmu.state());
      const [voltage, current, soc, power] = ["voltage", "current", "soc", "power"].map((n) => csv[`plant.battery_${n}`][k]);
      near([s.battery.voltage, s.battery.current, s.battery.soc, s.battery.power], [voltage, current, soc, power], `battery at ${time}`);
      near(s.thrust, [1, 2, 3, 4].map((i) => csv[`plant.thrust[${i}]`][k]), `thrust at ${time}`);
      const shown = await panel(page);
      assert.equal(shown.visible, true);
      assert.equal(shown.text, panelText(voltage, current, soc, power));
      assert.match(shown.text, new RegExp(`soc +${(100 * soc).toFixed(1)} %`));
      assert.match(await hud(page), new RegExp(`thrust +${csv["plant.thrust[1]"][k].toFixed(2)} .* N`));
    }
    assert.deepEqual(errors, []);
    await framesDrawn(page);
    await page.screenshot({ path: path.join(RESULTS, "viewer_propulsion.png") });
  });

  it("draws each rotor's thrust from thrust[i] and plots thrust and battery", async (t) => {
    const server = await start(["view", file, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    t.after(() => stop(server.child));
    const { page, errors } = await openViewer(browser, server.url);
    t.after(() => page.close());
    await page.evaluate(() => { window.quadfmu.pause(); window.quadfmu.seek(1.5); });
    await framesDrawn(page);
    const k = 1500;
    const arrows = await page.evaluate(() => window.quadfmu.thrustArrows());
    assert.equal(arrows.source, "thrust");
    // 5 cm per newton of the plant's thrust, not of kb·ω² (10 % more here).
    near(arrows.lengths, [1, 2, 3, 4].map((i) => 0.05 * csv[`plant.thrust[${i}]`][k]), "arrow lengths", 1e-6);
    arrows.lengths.forEach((l, i) => assert.ok(Math.abs(l - 0.05 * KB * csv[`plant.omega[${i + 1}]`][k] ** 2) > 1e-4, `rotor ${i + 1}`));
    const titles = await page.evaluate(() => window.quadfmu.plotTitles());
    assert.deepEqual(titles, ["position [m]", "attitude [deg]", "rotor speeds [rad/s]", "rotor thrust [N]", "battery: V (left), A and % (right)"]);
    const points = await page.evaluate(() => window.quadfmu.plotPoints());
    assert.deepEqual(points, Array(5).fill(csv.time.length));
    assert.equal(await page.evaluate(() => window.quadfmu.firstPlotValue(3)), csv["plant.thrust[1]"][0]);
    assert.equal(await page.evaluate(() => window.quadfmu.firstPlotValue(4)), csv["plant.battery_voltage"][0]);
    const legends = await page.evaluate(() => window.quadfmu.plotLegends());
    assert.match(legends[3], /thrust\[1\]/);
    assert.match(legends[4], /voltage \[V\].*current \[A\].*soc \[%\]/);
    for (const l of legends) assert.doesNotMatch(l, /--/, `a value in every legend: ${l}`);
    // The plots' cursors follow the playback time, the new ones too.
    for (const c of await page.evaluate(() => window.quadfmu.cursorTimes())) assert.ok(Math.abs(c - 1.5) < 0.05, `cursor ${c}`);
    // Still fits: the plots' column scrolls no further than it did.
    const bottom = await page.evaluate(() => Math.max(...[...document.querySelectorAll("#plots .uplot")].map((p) => p.getBoundingClientRect().bottom)));
    const controls = await page.evaluate(() => document.getElementById("controls").getBoundingClientRect().top);
    assert.ok(bottom <= controls + 1, `plots end at ${bottom}, controls at ${controls}`);
    assert.deepEqual(errors, []);
  });

  it("shows no battery panel when the battery model is off (its outputs all zero)", async (t) => {
    const server = await start(["view", off, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    t.after(() => stop(server.child));
    const { page, errors } = await openViewer(browser, server.url);
    t.after(() => page.close());
    await page.evaluate(() => { window.quadfmu.pause(); window.quadfmu.seek(1); });
    await framesDrawn(page);
    const s = await page.evaluate(() => window.quadfmu.state());
    assert.equal(s.battery, null);
    assert.equal((await panel(page)).visible, false);
    assert.equal((await page.evaluate(() => window.quadfmu.thrustArrows())).source, "thrust");
    const titles = await page.evaluate(() => window.quadfmu.plotTitles());
    assert.deepEqual(titles, ["position [m]", "attitude [deg]", "rotor speeds [rad/s]", "rotor thrust [N]"]);
    assert.deepEqual(errors, []);
  });

  it("results without the columns show no battery panel and what they showed before", async (t) => {
    const server = await start(["view", seed, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    t.after(() => stop(server.child));
    const { page, errors } = await openViewer(browser, server.url);
    t.after(() => page.close());
    const plain = readCsv(seed);
    await page.evaluate(() => { window.quadfmu.pause(); window.quadfmu.seek(1.5); });
    await framesDrawn(page);
    const s = await page.evaluate(() => window.quadfmu.state());
    assert.equal(s.battery, null);
    assert.equal(s.thrust, null);
    assert.equal((await panel(page)).visible, false);
    // The arrows are kb·ω², 5 cm per newton, as before.
    const arrows = await page.evaluate(() => window.quadfmu.thrustArrows());
    assert.equal(arrows.source, "kb·ω²");
    near(arrows.lengths, [1, 2, 3, 4].map((i) => 0.05 * KB * plain[`plant.omega[${i}]`][1500] ** 2), "arrow lengths", 1e-6);
    assert.deepEqual(await page.evaluate(() => window.quadfmu.plotTitles()), ["position [m]", "attitude [deg]", "rotor speeds [rad/s]"]);
    assert.doesNotMatch(await hud(page), /thrust|battery/);
    const columns = Object.keys(await (await fetch(new URL("api/replay", server.url))).json());
    assert.deepEqual(columns.filter((c) => /thrust|battery/.test(c)), []);
    assert.deepEqual(errors, []);
  });
});

/** A telemetry datagram: QFT1 (pose and rotor speeds) or QFT2 (and thrust, battery). */
function datagram(f, version = 2) {
  const values = [f.time, ...f.position, ...f.attitude, ...f.omega];
  if (version === 2) values.push(...f.thrust, ...f.battery);
  const d = Buffer.alloc(4 + 8 * values.length);
  d.write(version === 2 ? "QFT2" : "QFT1", 0, "ascii");
  values.forEach((v, i) => d.writeDoubleLE(v, 4 + 8 * i));
  return d;
}

describe("live from telemetry datagrams", () => {
  it("shows the thrust and the battery of QFT2 frames, nothing of them for QFT1 or zeros", async (t) => {
    const server = await start(["view", "--listen", "0", "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    t.after(() => stop(server.child));
    const udp = Number(server.out.match(/udp 127\.0\.0\.1:(\d+)/)[1]);
    const browser = await launch();
    t.after(() => browser.close());
    const socket = createSocket("udp4");
    t.after(() => socket.close());
    const send = (d) => new Promise((r) => socket.send(d, udp, "127.0.0.1", r));
    let sent = 0;
    const frame = (time, extra = {}) => ({
      time, position: [0.1 * time, 0, 1], attitude: [0, 0, 0], omega: [440, 441, 442, 443], thrust: [0, 0, 0, 0], battery: [0, 0, 0], ...extra,
    });
    const { page, errors } = await (async () => {
      // The tab waits for the first frame: a QFT1 datagram (an FMU built before QFT2).
      const page = await browser.newPage({ viewport: { width: 1400, height: 850 } });
      const errors = [];
      page.on("pageerror", (e) => errors.push(String(e)));
      await page.goto(server.url);
      await page.waitForFunction(() => window.quadfmu !== undefined, null, { timeout: 0 });
      return { page, errors };
    })();
    t.after(() => page.close());
    for (let k = 0; k <= 10; k++, sent++) await send(datagram(frame(k / 100), 1));
    let s = await until(page, "s => s.ready && s.time === 0.1");
    await framesDrawn(page);
    assert.equal(s.battery, null);
    assert.equal(s.thrust, null);
    assert.equal((await panel(page)).visible, false);
    let arrows = await page.evaluate(() => window.quadfmu.thrustArrows());
    assert.equal(arrows.source, "kb·ω²");
    // QFT2 with zero thrust and battery (a plant without the propulsion model): the same.
    for (let k = 11; k <= 20; k++, sent++) await send(datagram(frame(k / 100)));
    s = await until(page, "s => s.time === 0.2");
    await framesDrawn(page);
    assert.equal(s.battery, null);
    assert.equal((await panel(page)).visible, false);
    assert.equal((await page.evaluate(() => window.quadfmu.thrustArrows())).source, "kb·ω²");
    assert.equal((await page.evaluate(() => window.quadfmu.plotTitles())).length, 3);
    // QFT2 with a propulsion model: the panel and arrows follow the newest frame.
    const full = (k) => frame(k / 100, { thrust: [2.9, 3.0, 3.1, 3.2].map((v) => v + k / 1000), battery: [16.8 - k / 100, 10 + k / 10, 1 - k / 1000] });
    for (let k = 21; k <= 40; k++, sent++) await send(datagram(full(k)));
    const last = full(40);
    s = await until(page, "s => s.time === 0.4");
    near(s.thrust, last.thrust, "thrust");
    near([s.battery.voltage, s.battery.current, s.battery.soc], last.battery, "battery");
    assert.equal(s.battery.power, null, "no power in a datagram");
    const expected = panelText(...last.battery);
    // The panel is written ~10 times a second: it says the newest frame's values soon.
    await page.waitForFunction((text) => window.quadfmu.batteryPanel().text === text, expected, { timeout: 0, polling: 50 });
    assert.equal((await panel(page)).visible, true);
    await framesDrawn(page);
    arrows = await page.evaluate(() => window.quadfmu.thrustArrows());
    assert.equal(arrows.source, "thrust");
    near(arrows.lengths, last.thrust.map((v) => 0.05 * v), "arrow lengths", 1e-6);
    // Live plots take new data at ~4 Hz: the thrust and battery plots appear.
    await page.waitForFunction(() => window.quadfmu.plotTitles().length === 5, null, { timeout: 0, polling: 50 });
    assert.deepEqual((await page.evaluate(() => window.quadfmu.plotTitles())).slice(3), ["rotor thrust [N]", "battery: V (left), A and % (right)"]);
    assert.match(await hud(page), /thrust +2\.94 +3\.04 +3\.14 +3\.24 N/);
    const stats = await (await fetch(new URL("api/stats", server.url))).json();
    assert.deepEqual(stats, { frames: sent, malformed: 0, oversized: 0 });
    // The run starts over (time goes back) without a battery: the panel goes.
    await send(datagram(frame(0)));
    await until(page, "s => s.time === 0 && s.battery === null");
    await page.waitForFunction(() => !window.quadfmu.batteryPanel().visible, null, { timeout: 0, polling: 50 });
    assert.deepEqual(errors, []);
  });
});

describe("live from quadfmu run --view", () => {
  it("forwards the plant's thrust and battery into the frames", async (t) => {
    // A stand-in plant with the propulsion model's outputs, as known functions of time.
    copyFileSync(path.join(ROOT, "viewer/web/tests/browser/fixtures/Propelled.py"), path.join(work, "Propelled.py"));
    execFileSync(PYTHON, ["-m", "pythonfmu", "build", "-f", "Propelled.py", "-d", "."], { cwd: work, stdio: "ignore" });
    // In a system, as the plant (`--view` finds a pose among instances' outputs).
    const system = path.join(work, "Propelled.ssp");
    execFileSync(PACKAGE, ["ssp", system, "--name", "Propelled", "--start", "0", "--stop", "2", "--step", "0.001",
      `plant=${path.join(work, "Propelled.fmu")}`], { cwd: ROOT, stdio: "ignore" });
    const server = await start(["run", system, "--view", "--wait", "--port", "0", "--quiet", "--out", path.join(work, "propelled.csv")],
      /quadfmu viewer \(live\): (http:\/\/\S+)/);
    t.after(() => stop(server.child));
    const browser = await launch();
    t.after(() => browser.close());
    const { page, errors } = await openViewer(browser, server.url);
    // The run's last point always arrives.
    const s = await until(page, "s => s.time === 2");
    near(s.thrust, [3.0, 3.1, 3.2, 3.3], "thrust", 1e-12);
    near([s.battery.voltage, s.battery.current, s.battery.soc], [16.8 - 0.5 * 2, 10 + 2, 1 - 0.05 * 2], "battery", 1e-12);
    await page.waitForFunction((text) => window.quadfmu.batteryPanel().text === text, panelText(15.8, 12, 0.9), { timeout: 0, polling: 50 });
    assert.equal((await panel(page)).visible, true);
    await framesDrawn(page);
    const arrows = await page.evaluate(() => window.quadfmu.thrustArrows());
    assert.equal(arrows.source, "thrust");
    near(arrows.lengths, [3.0, 3.1, 3.2, 3.3].map((v) => 0.05 * v), "arrow lengths", 1e-6);
    assert.deepEqual(errors, []);
    await page.screenshot({ path: path.join(RESULTS, "viewer_propulsion_live.png") });
  });
});
