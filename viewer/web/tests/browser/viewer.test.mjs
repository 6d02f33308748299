// Browser tests of the viewer: Debian's chromium driven by playwright-core, headless, with
// SwiftShader WebGL. Needs target/release/quadfmu, target/fmu/*.fmu, viewer/dist and the
// Python venv (for the live test); `make test` builds them first.

import { after, before, describe, it } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdirSync, mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { createSocket } from "node:dgram";
import { PYTHON, QUADFMU, RESULTS, ROOT, framesDrawn, launch, measureFrames, openViewer, spawnChild, start, stop, until } from "./harness.mjs";

const work = mkdtempSync(path.join(tmpdir(), "quadfmu-viewer-"));
mkdirSync(RESULTS, { recursive: true });

function readCsv(file) {
  const [header, ...rows] = readFileSync(file, "utf8").trim().split("\n");
  const names = header.split(",");
  const columns = Object.fromEntries(names.map((n) => [n, []]));
  for (const row of rows) row.split(",").forEach((v, i) => columns[names[i]].push(Number(v)));
  return columns;
}

/** Pixels of the WebGL canvas that differ from the background colour. */
async function litPixels(page) {
  return page.evaluate(() => {
    const gl = document.getElementById("scene");
    const c = document.createElement("canvas");
    c.width = gl.width;
    c.height = gl.height;
    const ctx = c.getContext("2d");
    ctx.drawImage(gl, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    let lit = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - 0x1b) + Math.abs(d[i + 1] - 0x1f) + Math.abs(d[i + 2] - 0x24) > 30) lit++;
    return lit;
  });
}

describe("replay of the seed run", () => {
  let browser, server, csv, page, errors;

  before(async () => {
    const file = path.join(work, "seed.csv");
    execFileSync(QUADFMU, ["run", "--quiet", "--out", file], { cwd: ROOT });
    csv = readCsv(file);
    server = await start(["view", file, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    browser = await launch();
    ({ page, errors } = await openViewer(browser, server.url));
  });

  after(async () => {
    await browser?.close();
    await stop(server?.child);
  });

  it("renders the scene and fills the plots", async () => {
    await framesDrawn(page);
    assert.ok((await litPixels(page)) > 5000, "the WebGL canvas shows more than background");
    const points = await page.evaluate(() => window.quadfmu.plotPoints());
    // Position, attitude, rotor speeds, and the rotor thrusts the plant outputs.
    assert.equal(points.length, 4);
    for (const n of points) assert.ok(n > 2000, `plot points ${n}`);
    assert.deepEqual(errors, []);
    await page.screenshot({ path: path.join(RESULTS, "viewer_replay.png") });
  });

  it("puts the drone where the CSV says at chosen times", async () => {
    await page.evaluate(() => window.quadfmu.pause());
    for (const t of [0, 1.234, 5, 9.999]) {
      const k = Math.round(t * 1000);
      await page.evaluate((t) => window.quadfmu.seek(t), k / 1000);
      const s = await page.evaluate(() => window.quadfmu.state());
      assert.ok(Math.abs(s.time - k / 1000) < 1e-9, `time ${s.time}`);
      const expected = ["x", "y", "z"].map((v) => csv[`plant.${v}`][k]);
      const attitude = ["phi", "theta", "psi"].map((v) => csv[`plant.${v}`][k]);
      s.position.forEach((p, i) => assert.ok(Math.abs(p - expected[i]) < 1e-9, `t=${t} position ${p} vs ${expected[i]}`));
      s.attitude.forEach((a, i) => assert.ok(Math.abs(a - attitude[i]) < 1e-9, `t=${t} attitude ${a} vs ${attitude[i]}`));
      // The rotor hubs are drawn at position + R·hub (docs/conventions.md; rotor 1 at (−l, −l)).
      const hubs = await page.evaluate(() => window.quadfmu.hubs());
      const [phi, theta, psi] = attitude;
      const [sf, cf, st, ct, sp, cp] = [Math.sin(phi), Math.cos(phi), Math.sin(theta), Math.cos(theta), Math.sin(psi), Math.cos(psi)];
      const R = [[ct * cp, st * cp * sf - sp * cf, st * cp * cf + sp * sf], [ct * sp, st * sp * sf + cp * cf, st * sp * cf - cp * sf], [-st, ct * sf, ct * cf]];
      const hub = [-0.25, -0.25, 0];
      const want = [0, 1, 2].map((i) => expected[i] + R[i][0] * hub[0] + R[i][1] * hub[1] + R[i][2] * hub[2]);
      hubs[0].forEach((h, i) => assert.ok(Math.abs(h - want[i]) < 1e-5, `hub 1 ${hubs[0]} vs ${want}`));
      // The plots' cursors follow the playback time.
      await framesDrawn(page);
      for (const c of await page.evaluate(() => window.quadfmu.cursorTimes())) assert.ok(Math.abs(c - k / 1000) < 0.05, `cursor ${c}`);
    }
  });

  it("plays, pauses and seeks", async () => {
    await page.evaluate(() => window.quadfmu.seek(2));
    await page.evaluate(() => window.quadfmu.play());
    const t0 = (await page.evaluate(() => window.quadfmu.state())).time;
    // Playing advances time (however fast this machine draws).
    await until(page, "(s, t0) => s.time > t0 + 0.2", t0);
    await page.evaluate(() => window.quadfmu.pause());
    const p0 = (await page.evaluate(() => window.quadfmu.state())).time;
    // Paused, time stands still while frames go on being drawn.
    await framesDrawn(page, 5);
    assert.equal((await page.evaluate(() => window.quadfmu.state())).time, p0, "paused time stands still");
    await page.click("#play");
    assert.ok((await page.evaluate(() => window.quadfmu.state())).playing, "the play button plays");
  });

  it("keeps drawing while it plays (frame rate measured)", async () => {
    await page.evaluate(() => window.quadfmu.play());
    const frames = await measureFrames(page, "replay, 10 s run at 1 kHz");
    assert.ok(frames > 0, "the render loop draws");
  });
});

describe("replay of a flight on the estimate, in wind", () => {
  let browser, server, csv, page, errors;

  before(async () => {
    const file = path.join(work, "sensors.csv");
    execFileSync(QUADFMU, ["run", path.join(ROOT, "target/fmu/CircleTrackingSensors.ssp"), "--quiet", "--out", file], { cwd: ROOT });
    csv = readCsv(file);
    server = await start(["view", file, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    browser = await launch();
    ({ page, errors } = await openViewer(browser, server.url));
  });

  after(async () => {
    await browser?.close();
    await stop(server?.child);
  });

  it("draws the estimated pose as a ghost and the wind as an arrow", async () => {
    await page.evaluate(() => window.quadfmu.pause());
    for (const t of [2, 6.5]) {
      const k = Math.round(t * 1000);
      await page.evaluate((t) => window.quadfmu.seek(t), t);
      const s = await page.evaluate(() => window.quadfmu.state());
      // The truth is the plant's pose, the ghost the Ekf's.
      ["x", "y", "z"].forEach((v, i) => assert.ok(Math.abs(s.position[i] - csv[`plant.${v}`][k]) < 1e-9, `plant.${v}`));
      ["x", "y", "z"].forEach((v, i) => assert.ok(Math.abs(s.estimate.position[i] - csv[`ekf.${v}`][k]) < 1e-9, `ekf.${v}`));
      ["x", "y", "z"].forEach((v, i) => assert.ok(Math.abs(s.wind[i] - csv[`wind.wind_${v}`][k]) < 1e-9, `wind_${v}`));
      await framesDrawn(page);
      const ghost = await page.evaluate(() => window.quadfmu.ghost());
      assert.ok(ghost.visible);
      ghost.position.forEach((p, i) => assert.ok(Math.abs(p - s.estimate.position[i]) < 1e-6));
      const arrow = await page.evaluate(() => window.quadfmu.windArrow());
      const speed = Math.hypot(...s.wind);
      assert.ok(arrow.visible && Math.abs(arrow.length - Math.min(0.5 * speed, 2.5)) < 1e-6, JSON.stringify({ arrow, speed }));
      const hud = await page.evaluate(() => document.getElementById("hud").textContent);
      assert.match(hud, /estimate .* off by 0\.0\d\d m/);
      assert.match(hud, /wind .* m\/s \|w\|/);
    }
    assert.deepEqual(errors, []);
    await page.screenshot({ path: path.join(RESULTS, "viewer_sensors_wind.png") });
  });

  it("the seed run has neither", async () => {
    const seed = path.join(work, "plain.csv");
    execFileSync(QUADFMU, ["run", "--quiet", "--out", seed], { cwd: ROOT });
    const plain = await start(["view", seed, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    try {
      const other = await openViewer(browser, plain.url);
      await framesDrawn(other.page);
      const s = await other.page.evaluate(() => window.quadfmu.state());
      assert.equal(s.estimate, null);
      assert.equal(s.wind, null);
      assert.equal((await other.page.evaluate(() => window.quadfmu.ghost())).visible, false);
      await other.page.close();
    } finally {
      await stop(plain.child);
    }
  });
});

/** Only the columns `names` of a (large) results CSV. */
function readColumns(file, names) {
  const [header, ...rows] = readFileSync(file, "utf8").trim().split("\n");
  const all = header.split(",");
  const at = names.map((n) => all.indexOf(n));
  at.forEach((i, k) => assert.ok(i >= 0, `${names[k]} in ${file}`));
  const columns = Object.fromEntries(names.map((n) => [n, []]));
  for (const row of rows) {
    const f = row.split(",");
    at.forEach((i, k) => columns[names[k]].push(Number(f[i])));
  }
  return columns;
}

describe("replay of a formation of nine among obstacles", () => {
  let browser, server, csv, world, page, errors;
  const names = Array.from({ length: 9 }, (_, k) => `plant_${k + 1}`);

  before(async () => {
    const file = path.join(work, "formation.csv");
    // Contact on: the World also marks vehicle 9's hit on the crate a crash (it flies on).
    const printed = execFileSync(QUADFMU, ["run", path.join(ROOT, "target/fmu/FormationWorld.ssp"), "--quiet", "--out", file,
      "--set", "world.contact=true"], { cwd: ROOT }).toString();
    assert.match(printed, /world: 2 collision\(s\)/);
    world = JSON.parse(readFileSync(path.join(work, "formation.world.json"), "utf8"));
    csv = readColumns(file, ["time", ...names.flatMap((n) => ["x", "y", "z"].map((a) => `${n}.${a}`)), "world.collision_9", "world.clearance_9",
      "world.crashed_9"]);
    server = await start(["view", file, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    browser = await launch();
    ({ page, errors } = await openViewer(browser, server.url));
    await page.evaluate(() => window.quadfmu.pause());
  });

  after(async () => {
    await browser?.close();
    await stop(server?.child);
  });

  it("draws every vehicle in its own colour with its own trail, where the results put it", async () => {
    for (const t of [1.5, 6.5]) {
      const k = Math.round(t * 1000);
      await page.evaluate((t) => window.quadfmu.seek(t), t);
      await framesDrawn(page);
      const vehicles = await page.evaluate(() => window.quadfmu.vehicles());
      assert.deepEqual(vehicles.map((v) => v.name), names);
      assert.equal(new Set(vehicles.map((v) => v.colour)).size, 9, "nine colours");
      for (const v of vehicles) {
        ["x", "y", "z"].forEach((a, i) => assert.ok(Math.abs(v.position[i] - csv[`${v.name}.${a}`][k]) < 1e-9, `${v.name}.${a} at ${t}`));
        assert.ok(v.trail > 1, `${v.name} has a trail`);
      }
    }
    const legend = await page.evaluate(() => document.getElementById("legend").innerText);
    assert.match(legend, /a colour and a trail per vehicle/);
    assert.match(legend, /obstacle/);
    assert.match(legend, /collision/);
  });

  it("draws the obstacles, marks each collision where it began and lights the vehicle in it", async () => {
    const obstacles = await page.evaluate(() => window.quadfmu.obstacles());
    assert.deepEqual(obstacles.map((o) => o.name), world.scene.obstacles.map((o) => o.name));
    const crate = obstacles.find((o) => o.name === "crate");
    assert.deepEqual(crate.position, [2, -3, 0.5]);
    const first = world.collisions[0];
    assert.equal(first.vehicle, "plant_9");
    assert.equal(first.with, 'obstacle "crate"');
    // Before it: no marker, no collision.
    await page.evaluate((t) => window.quadfmu.seek(t), first.start - 0.5);
    await framesDrawn(page);
    let marks = await page.evaluate(() => window.quadfmu.collisions());
    assert.equal(marks.length, 2);
    assert.ok(marks.every((m) => !m.visible));
    assert.equal((await page.evaluate(() => window.quadfmu.vehicles()))[8].collision, false);
    // During it: the marker where vehicle 9 was when it began, the vehicle lit, the HUD says so.
    const t = (first.start + first.end) / 2;
    await page.evaluate((t) => window.quadfmu.seek(t), t);
    await framesDrawn(page);
    marks = await page.evaluate(() => window.quadfmu.collisions());
    assert.ok(marks[0].visible && !marks[1].visible);
    const k0 = Math.round(first.start * 1000);
    ["x", "y", "z"].forEach((a, i) => assert.ok(Math.abs(marks[0].position[i] - csv[`plant_9.${a}`][k0]) < 1e-9));
    const v9 = (await page.evaluate(() => window.quadfmu.vehicles()))[8];
    const k = Math.round(t * 1000);
    assert.equal(csv["world.collision_9"][k], 1);
    assert.ok(v9.collision && Math.abs(v9.clearance - csv["world.clearance_9"][k]) < 1e-9 && v9.clearance < 0);
    const hud = await page.evaluate(() => document.getElementById("hud").textContent);
    assert.match(hud, /vehicles  9/);
    assert.match(hud, /collisions 1 of 2 so far   now: plant_9/);
    assert.match(hud, /last: plant_9 with obstacle "crate" at 2\.460 s/);
    assert.deepEqual(errors, []);
    await page.screenshot({ path: path.join(RESULTS, "viewer_formation.png") });
    await page.click('#camera-modes button[data-camera="top"]');
    await framesDrawn(page);
    await page.screenshot({ path: path.join(RESULTS, "viewer_formation_top.png") });
    await page.click('#camera-modes button[data-camera="orbit"]');
  });

  it("draws a crashed vehicle grey and counts the crashes", async () => {
    const [crash] = world.crashes;
    assert.equal(crash.vehicle, "plant_9");
    const crashedAt = csv.time[csv["world.crashed_9"].findIndex((c) => c === 1)];
    assert.ok(Math.abs(crashedAt - crash.time) < 1e-9, `${crashedAt} vs ${crash.time}`);
    // Without the rays, the crashed vehicle stands out.
    await page.evaluate(() => window.quadfmu.setRays(false));
    for (const [when, expect] of [[crashedAt - 0.3, false], [crashedAt + 0.3, true]]) {
      await page.evaluate((t) => window.quadfmu.seek(t), when);
      await framesDrawn(page);
      const vehicles = await page.evaluate(() => window.quadfmu.vehicles());
      assert.equal(vehicles[8].crashed, expect, `plant_9 at ${when}`);
      assert.equal(vehicles[8].body === "#5a5a5a", expect, `plant_9's body ${vehicles[8].body}`);
      assert.equal(vehicles[8].crashMark, expect, "the cross above plant_9");
      assert.ok(vehicles.slice(0, 8).every((v) => !v.crashed && v.body !== "#5a5a5a"));
      // The detailed drone is vehicle 1, which does not crash.
      assert.equal(await page.evaluate(() => window.quadfmu.crashedDrawn()), false);
      const hud = await page.evaluate(() => document.getElementById("hud").textContent);
      assert.match(hud, expect ? /crashes +1 so far: plant_9/ : /crashes +0 so far/);
    }
    assert.deepEqual(errors, []);
    await page.screenshot({ path: path.join(RESULTS, "viewer-crash.png") });
    await page.evaluate(() => window.quadfmu.setRays(true));
  });
});

describe("what a user of Gazebo or the PyBullet GUI expects", () => {
  let browser, server, csv, page, errors;

  before(async () => {
    const file = path.join(work, "ux.csv");
    execFileSync(QUADFMU, ["run", "--quiet", "--out", file], { cwd: ROOT });
    csv = readCsv(file);
    server = await start(["view", file, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    browser = await launch();
    ({ page, errors } = await openViewer(browser, server.url));
    await page.evaluate(() => window.quadfmu.pause());
  });

  after(async () => {
    await browser?.close();
    await stop(server?.child);
  });

  it("labels the axes and the ground, says what each line is, and drops a line to the ground", async () => {
    const labels = await page.evaluate(() => window.quadfmu.labels());
    for (const l of ["x", "y", "z", "2 m", "-4 m"]) assert.ok(labels.includes(l), `${l} in ${labels}`);
    const legend = await page.evaluate(() => document.getElementById("legend").innerText);
    assert.match(legend, /reference/);
    assert.match(legend, /flown/);
    assert.match(legend, /grid 0\.5 m/);
    assert.doesNotMatch(legend, /estimate|wind/, "no estimate or wind in the seed run");
    await page.evaluate(() => window.quadfmu.seek(5));
    await framesDrawn(page);
    const [top, bottom] = await page.evaluate(() => window.quadfmu.dropLine());
    const k = 5000;
    assert.ok(Math.abs(top[2] - csv["plant.z"][k]) < 1e-6 && bottom[2] === 0 && top[0] === bottom[0], JSON.stringify([top, bottom]));
    // The favicon is inline: no request for one fails.
    assert.ok(await page.evaluate(() => document.querySelector("link[rel=icon]")?.href.startsWith("data:image/svg+xml")));
    assert.deepEqual(errors, []);
  });

  it("plots attitude in degrees, shows values without hovering, seeks on a click", async () => {
    const titles = await page.evaluate(() => window.quadfmu.plotTitles());
    assert.deepEqual(titles, ["position [m]", "attitude [deg]", "rotor speeds [rad/s]", "rotor thrust [N]"]);
    const phi0 = await page.evaluate(() => window.quadfmu.firstPlotValue(1));
    assert.ok(Math.abs(phi0 - (csv["plant.phi"][0] * 180) / Math.PI) < 1e-9);
    await page.evaluate(() => window.quadfmu.seek(3));
    await framesDrawn(page, 10);
    const legends = await page.evaluate(() => window.quadfmu.plotLegends());
    for (const l of legends) assert.doesNotMatch(l, /--/, `a value in every legend: ${l}`);
    // A click at the middle of the position plot seeks to the middle of the run.
    const over = (await page.$$(".u-over"))[0];
    const box = await over.boundingBox();
    await page.mouse.click(box.x + box.width / 2, box.y + box.height / 2);
    const t = (await page.evaluate(() => window.quadfmu.state())).time;
    assert.ok(Math.abs(t - 5) < 0.1, `clicked to ${t}`);
  });

  it("plays and pauses with Space", async () => {
    await page.evaluate(() => window.quadfmu.pause());
    await page.locator("#scene").click({ position: { x: 5, y: 5 } });
    await page.keyboard.press("Space");
    assert.equal((await page.evaluate(() => window.quadfmu.state())).playing, true);
    await page.keyboard.press("Space");
    assert.equal((await page.evaluate(() => window.quadfmu.state())).playing, false);
  });

  it("records one pass of the replay as a WebM video", async () => {
    // Twice real time: at 10x the pass lasted a second of wall time, in which a loaded
    // machine's page drew no frame at all and the video came out empty.
    await page.evaluate(() => window.quadfmu.setSpeed(2));
    const download = page.waitForEvent("download", { timeout: 0 });
    await page.click("#record");
    assert.equal(await page.evaluate(() => window.quadfmu.recording()), true);
    const file = await download;
    assert.equal(file.suggestedFilename(), "ux.webm");
    const saved = path.join(RESULTS, "viewer_replay.webm");
    await file.saveAs(saved);
    const [video] = await page.evaluate(() => window.quadfmu.recordings());
    assert.match(video.type, /^video\/webm/);
    assert.ok(video.size > 1000 && readFileSync(saved).length === video.size, JSON.stringify(video));
    // WebM is Matroska: the EBML magic.
    assert.deepEqual([...readFileSync(saved).subarray(0, 4)], [0x1a, 0x45, 0xdf, 0xa3]);
    const s = await page.evaluate(() => window.quadfmu.state());
    assert.equal(s.playing, false, "the recording stops at the end of the run");
    await page.evaluate(() => window.quadfmu.setSpeed(1));
  });

  it("still fits at 1024x640", async () => {
    const small = await openViewer(browser, server.url, { width: 1024, height: 640 });
    await framesDrawn(small.page);
    const fit = await small.page.evaluate(() => {
      const r = (id) => document.getElementById(id).getBoundingClientRect();
      const plots = [...document.querySelectorAll("#plots .uplot")].map((p) => p.getBoundingClientRect());
      return {
        scroll: document.documentElement.scrollHeight, controls: r("controls").bottom, scene: r("scene").width,
        plotsBottom: Math.max(...plots.map((p) => p.bottom)), plotsRight: Math.max(...plots.map((p) => p.right)), hud: r("hud").right,
      };
    });
    assert.ok(fit.scroll <= 640 && fit.controls <= 640, JSON.stringify(fit));
    assert.ok(fit.plotsBottom <= fit.controls && fit.plotsRight <= 1024, JSON.stringify(fit));
    assert.ok(fit.scene >= 600 && fit.hud < fit.scene, JSON.stringify(fit));
    await small.page.screenshot({ path: path.join(RESULTS, "viewer_1024x640.png") });
    await small.page.close();
  });
});

// The World has some 430 outputs: a replay records only what the viewer draws of a fleet
// of up to 9 (slots 1–9): poses, rotor speeds, and the World's rays, crash and collision flags.
const FLEET_RECORD = [
  ...["x", "y", "z", "phi", "theta", "psi", "omega[?]"].map((n) => `plant_?.${n}`),
  "world.ray_?_?", "world.crashed_?", "world.collision_?", "world.clearance_?",
].flatMap((p) => ["--record", p]);

/** A short run of `system` with a row every 10 ms, its CSV's columns and its World file. */
function shortRun(system, name, stop, extra = []) {
  const file = path.join(work, `${name}.csv`);
  execFileSync(QUADFMU, ["run", path.join(ROOT, `target/fmu/${system}.ssp`), "--quiet", "--out", file, "--stop", String(stop),
    "--output-interval", "0.01", ...FLEET_RECORD, ...extra], { cwd: ROOT });
  return { file, csv: readCsv(file), world: JSON.parse(readFileSync(path.join(work, `${name}.world.json`), "utf8")) };
}

/** The row of `csv` at time t. */
const rowAt = (csv, t) => csv.time.findIndex((s) => Math.abs(s - t) < 1e-9);

/** R = Rz(psi)·Ry(theta)·Rx(phi) applied to v. */
function turn([phi, theta, psi], v) {
  const [sf, cf, st, ct, sp, cp] = [Math.sin(phi), Math.cos(phi), Math.sin(theta), Math.cos(theta), Math.sin(psi), Math.cos(psi)];
  const R = [[ct * cp, st * cp * sf - sp * cf, st * cp * cf + sp * sf], [ct * sp, st * sp * sf + cp * cf, st * sp * cf - cp * sf], [-st, ct * sf, ct * cf]];
  return R.map((r) => r[0] * v[0] + r[1] * v[1] + r[2] * v[2]);
}

const near = (a, b, what, eps = 1e-9) => a.forEach((v, i) => assert.ok(Math.abs(v - b[i]) < eps, `${what}: ${a} vs ${b}`));

describe("replay of the avoidance among obstacles: rays and corrections", () => {
  let browser, server, run, page, errors;
  const names = Array.from({ length: 9 }, (_, k) => `plant_${k + 1}`);

  before(async () => {
    // 3 s: vehicle 9's Avoidance acts from 1.5 s, steering it round the crate.
    // Contact on: a crash would be marked (there is none).
    const record = ["trajectory_?.?_ref", "avoidance_?.correction_?", "avoidance_?.avoiding"].flatMap((p) => ["--record", p]);
    run = shortRun("FormationWorldAvoid", "avoid", 3, [...record, "--set", "world.contact=true"]);
    server = await start(["view", run.file, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    browser = await launch();
    ({ page, errors } = await openViewer(browser, server.url));
    await page.evaluate(() => window.quadfmu.pause());
  });

  after(async () => {
    await browser?.close();
    await stop(server?.child);
  });

  it("draws every vehicle's rays along its attitude, as long as the World's ranges", async () => {
    const { csv, world } = run;
    const t = 2.2;
    const k = rowAt(csv, t);
    await page.evaluate((t) => { window.quadfmu.setRays(true); window.quadfmu.seek(t); }, t);
    await framesDrawn(page);
    const drawn = await page.evaluate(() => window.quadfmu.rays());
    assert.equal(drawn.visible, true);
    // The World's own directions (ArduPilot's six) and maximum range, from its world.json.
    assert.deepEqual(drawn.directions, world.scene.rays);
    assert.equal(world.scene.rays.length, 6);
    assert.equal(drawn.maxRange, world.scene.ray_max_range);
    assert.deepEqual(drawn.vehicles.map((v) => v.name), names);
    let hits = 0;
    let misses = 0;
    for (const [n, v] of drawn.vehicles.entries()) {
      const position = ["x", "y", "z"].map((a) => csv[`${v.name}.${a}`][k]);
      const attitude = ["phi", "theta", "psi"].map((a) => csv[`${v.name}.${a}`][k]);
      v.rays.forEach((ray, j) => {
        const range = csv[`world.ray_${j + 1}_${n + 1}`][k];
        const d = turn(attitude, world.scene.rays[j]);
        near(ray.from, position, `${v.name} ray ${j + 1} from`);
        near(ray.to, position.map((p, i) => p + d[i] * range), `${v.name} ray ${j + 1} to`);
        assert.equal(ray.range, range);
        assert.equal(ray.hit, range < world.scene.ray_max_range, `${v.name} ray ${j + 1}: ${range} m`);
        if (ray.hit) hits++;
        else misses++;
      });
      // The down ray meets the ground about z below (the vehicle hardly tilts).
      assert.ok(v.rays[5].hit && Math.abs(v.rays[5].range - position[2]) < 0.05, `${v.name} down ${v.rays[5].range} at z ${position[2]}`);
    }
    assert.ok(hits > 9 && misses > 9, `${hits} hits, ${misses} misses`);
    const states = await page.evaluate(() => window.quadfmu.vehicles());
    assert.deepEqual(states[0].rays, [1, 2, 3, 4, 5, 6].map((j) => csv[`world.ray_${j}_1`][k]));
    const legend = await page.evaluate(() => document.getElementById("legend").innerText);
    assert.match(legend, /ray hit/);
    assert.match(legend, /ray at max range/);
  });

  it("shows and hides the rays with the checkbox and the R key", async () => {
    await page.evaluate(() => window.quadfmu.setRays(false));
    await framesDrawn(page);
    let drawn = await page.evaluate(() => window.quadfmu.rays());
    assert.equal(drawn.visible, false);
    assert.deepEqual(drawn.vehicles, []);
    assert.equal(await page.isChecked("#rays"), false);
    await page.locator("#scene").click({ position: { x: 5, y: 5 } });
    await page.keyboard.press("r");
    await framesDrawn(page);
    drawn = await page.evaluate(() => window.quadfmu.rays());
    assert.equal(drawn.visible, true);
    assert.equal(drawn.vehicles.length, 9);
    await page.click("#rays");
    assert.equal((await page.evaluate(() => window.quadfmu.rays())).visible, false);
    await page.click("#rays");
    assert.equal((await page.evaluate(() => window.quadfmu.rays())).visible, true);
  });

  it("marks each reference and draws the Avoidance's correction while it acts", async () => {
    const { csv } = run;
    const ref = (n, k) => ["x", "y", "z"].map((a) => csv[`trajectory_${n}.${a}_ref`][k]);
    const correction = (n, k) => ["x", "y", "z"].map((a) => csv[`avoidance_${n}.correction_${a}`][k]);
    // Where vehicle 9's correction is largest (it steers round the crate).
    let k = -1;
    let most = 0;
    csv.time.forEach((_, i) => {
      const size = Math.hypot(...correction(9, i));
      if (csv["avoidance_9.avoiding"][i] === 1 && size > most) [k, most] = [i, size];
    });
    assert.ok(k >= 0 && most > 0.1, `vehicle 9 avoids (${most} m/s²)`);
    await page.evaluate((t) => window.quadfmu.seek(t), csv.time[k]);
    await framesDrawn(page);
    const vehicles = await page.evaluate(() => window.quadfmu.vehicles());
    const markers = await page.evaluate(() => window.quadfmu.referenceMarkers());
    for (const [i, v] of vehicles.entries()) {
      const n = i + 1;
      near(v.reference, ref(n, k), `${v.name} reference`);
      near(v.correction, correction(n, k), `${v.name} correction`);
      assert.equal(v.avoiding, csv[`avoidance_${n}.avoiding`][k] === 1, `${v.name} avoiding`);
      near(markers[i].reference, v.reference, `${v.name} reference marker`, 1e-6);
      // The arrow only while the filter acts: from the reference along the correction,
      // 0.25 m per m/s² up to 2.5 m.
      const size = Math.hypot(...v.correction);
      if (v.avoiding && size > 1e-6) {
        near(markers[i].correction.from, v.reference, `${v.name} arrow from`, 1e-6);
        near(markers[i].correction.direction, v.correction.map((c) => c / size), `${v.name} arrow direction`, 1e-6);
        assert.ok(Math.abs(markers[i].correction.length - Math.min(0.25 * size, 2.5)) < 1e-6, `${v.name} arrow length`);
      } else assert.equal(markers[i].correction, null, `${v.name} arrow`);
    }
    assert.equal(vehicles[8].avoiding, true);
    assert.ok(markers[8].correction, "vehicle 9's arrow is drawn");
    const hud = await page.evaluate(() => document.getElementById("hud").textContent);
    assert.match(hud, /avoiding +\d+ now: .*plant_9.*largest correction \d+\.\d\d m\/s²/);
    // No vehicle crashes where the Avoidance acts, contact on.
    assert.deepEqual(run.world.crashes, []);
    assert.ok(vehicles.every((v) => !v.crashed));
    assert.match(hud, /crashes +0 so far/);
    const legend = await page.evaluate(() => document.getElementById("legend").innerText);
    assert.match(legend, /avoidance correction/);
    assert.deepEqual(errors, []);
    await page.click('#camera-modes [data-camera="top"]');
    await framesDrawn(page);
    await page.screenshot({ path: path.join(RESULTS, "viewer-avoidance-rays.png") });
    await page.click('#camera-modes [data-camera="orbit"]');
  });
});

describe("the swap scenario: eight vehicles from one Swarm", () => {
  let browser, server, run, page, errors;
  const names = Array.from({ length: 8 }, (_, k) => `plant_${k + 1}`);

  before(async () => {
    // 5 s: they take off, then leave at 2 s for the antipodal points.
    run = shortRun("SwarmSwap", "swap", 5, ["--record", "swarm.?_ref_?"]);
    server = await start(["view", run.file, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    browser = await launch();
    ({ page, errors } = await openViewer(browser, server.url));
    await page.evaluate(() => window.quadfmu.pause());
  });

  after(async () => {
    await browser?.close();
    await stop(server?.child);
  });

  it("plays every vehicle with its trail and the reference the Swarm gives it", async () => {
    const { csv } = run;
    for (const t of [1, 4.5]) {
      const k = rowAt(csv, t);
      await page.evaluate((t) => window.quadfmu.seek(t), t);
      await framesDrawn(page);
      const vehicles = await page.evaluate(() => window.quadfmu.vehicles());
      assert.deepEqual(vehicles.map((v) => v.name), names);
      assert.equal(new Set(vehicles.map((v) => v.colour)).size, 8, "eight colours");
      for (const [n, v] of vehicles.entries()) {
        near(v.position, ["x", "y", "z"].map((a) => csv[`${v.name}.${a}`][k]), `${v.name} at ${t}`);
        near(v.reference, ["x", "y", "z"].map((a) => csv[`swarm.${a}_ref_${n + 1}`][k]), `${v.name}'s reference at ${t}`);
        assert.ok(v.trail > 1, `${v.name} has a trail`);
        assert.equal(v.correction, null);
        assert.equal(v.crashed, false);
        assert.equal(v.rays.length, 6);
      }
    }
    // Vehicle 1 started on +x and is on its way to −x.
    const v1 = (await page.evaluate(() => window.quadfmu.vehicles()))[0];
    assert.ok(v1.position[0] < 3.5, JSON.stringify(v1.position));
    // The plots carry the detailed vehicle's reference (the Swarm's x_ref_1).
    const legends = await page.evaluate(() => window.quadfmu.plotLegends());
    assert.match(legends[0], /x_ref:? ?-?\d/);
    assert.deepEqual(errors, []);
    await page.click('#camera-modes [data-camera="top"]');
    await framesDrawn(page);
    await page.screenshot({ path: path.join(RESULTS, "viewer-swarm-swap.png") });
  });

  it("shows quadfmu run --view of it live, every vehicle", async (t) => {
    const live = await start(["run", "target/fmu/SwarmSwap.ssp", "--view", "--wait", "--port", "0", "--stop", "1", "--quiet",
      "--out", path.join(work, "swap-live.csv"), "--record", "plant_1.*"], /quadfmu viewer \(live\): (http:\/\/\S+)/);
    t.after(() => stop(live.child));
    const { page, errors } = await openViewer(browser, live.url);
    t.after(() => page.close());
    const s = await until(page, "s => s.time > 0.5");
    assert.equal(s.mode, "live");
    // Every vehicle, each with its trail, on the circle of 4 m; the detailed drone is vehicle 1.
    await page.waitForFunction(() => window.quadfmu.vehicles().every((v) => v.trail > 1), null, { timeout: 0, polling: 50 });
    // One read of both: live frames keep coming between two evaluate calls.
    const [vehicles, now] = await page.evaluate(() => [window.quadfmu.vehicles(), window.quadfmu.state()]);
    assert.deepEqual(vehicles.map((v) => v.name), names);
    for (const v of vehicles) assert.ok(Math.abs(Math.hypot(v.position[0], v.position[1]) - 4) < 0.2, `${v.name} at ${v.position}`);
    near(vehicles[0].position, now.position, "the detailed drone is vehicle 1", 0.05);
    assert.deepEqual(errors, []);
    await page.screenshot({ path: path.join(RESULTS, "viewer-swarm-swap-live.png") });
  });
});

describe("replay of a 10-minute run", () => {
  let browser, server, page;

  before(async () => {
    const file = path.join(work, "long.csv");
    execFileSync(QUADFMU, ["run", "--quiet", "--out", file, "--stop", "600", "--step", "0.002"], { cwd: ROOT });
    server = await start(["view", file, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    browser = await launch();
    ({ page } = await openViewer(browser, server.url));
  });

  after(async () => {
    await browser?.close();
    await stop(server?.child);
  });

  it("keeps drawing while it plays (frame rate measured)", async () => {
    await page.evaluate(() => { window.quadfmu.setSpeed(10); window.quadfmu.seek(300); window.quadfmu.play(); });
    const frames = await measureFrames(page, "replay, 10-minute run at 500 Hz, 10x speed");
    assert.ok(frames > 0, "the render loop draws");
    const s = await until(page, "s => s.time > 300");
    assert.ok(s.samples > 40000, JSON.stringify(s));
    await page.screenshot({ path: path.join(RESULTS, "viewer_long_run.png") });
  });
});

describe("live from an FMI master", () => {
  it("shows the plant flying in fmpy with telemetry_port set", async (t) => {
    const server = await start(["view", "--listen", "0", "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    t.after(() => stop(server.child));
    const udp = Number(server.out.match(/udp 127\.0\.0\.1:(\d+)/)[1]);
    const browser = await launch();
    t.after(() => browser.close());
    // The tab is open before any data arrives: it waits, then shows it.
    const page = await browser.newPage({ viewport: { width: 1200, height: 800 } });
    await page.goto(server.url);
    await page.waitForFunction(() => window.quadfmu !== undefined, null, { timeout: 0 });
    assert.equal((await page.evaluate(() => window.quadfmu.state())).ready, false);
    const script = `
from fmpy import simulate_fmu
w = (1.2 * 9.81 / (4 * 1.5e-5)) ** 0.5
simulate_fmu("${path.join(ROOT, "target/fmu/Quadrotor.fmu")}", stop_time=3.0, output_interval=1e-3,
             start_values={"z0": 0.5, "omega_cmd[1]": w * 1.01, "omega_cmd[2]": w * 1.01, "omega_cmd[3]": w * 1.01,
                           "omega_cmd[4]": w * 1.01, "telemetry_port": ${udp}, "realtime_factor": 1.0})
`;
    // Junk first: a short datagram, one with the wrong magic, one far too long.
    const junk = createSocket("udp4");
    for (const d of [Buffer.from("hello"), Buffer.alloc(92, 7), Buffer.alloc(1500)]) {
      await new Promise((r) => junk.send(d, udp, "127.0.0.1", r));
    }
    junk.close();
    const fmpy = spawnChild(PYTHON, ["-c", script]);
    t.after(() => stop(fmpy));
    const finished = new Promise((r) => fmpy.on("exit", r));
    await page.waitForFunction(() => window.quadfmu.state().ready === true, null, { timeout: 0 });
    const a = await page.evaluate(() => window.quadfmu.state());
    // Live time advances and the drone climbs (1 % above hover thrust).
    const b = await until(page, "(s, t0) => s.time > t0 + 0.3 && s.position[2] > 0.5", a.time);
    assert.ok(b.position[2] > 0.5, `z = ${b.position[2]}`);
    await page.screenshot({ path: path.join(RESULTS, "viewer_live.png") });
    // Live: nothing to play, loop or scrub.
    for (const id of ["play", "loop", "scrub"]) {
      assert.equal(await page.evaluate((id) => getComputedStyle(document.getElementById(id)).display === "none"
        || getComputedStyle(document.getElementById(id).closest(".replay-only")).display === "none", id), true, id);
    }
    assert.equal(await finished, 0);
    const stats = await (await fetch(new URL("api/stats", server.url))).json();
    assert.ok(stats.frames > 100, JSON.stringify(stats));
    assert.equal(stats.malformed, 2, JSON.stringify(stats));
    assert.equal(stats.oversized, 1, JSON.stringify(stats));
  });

  it("shows quadfmu run --view live, paced by --realtime", async (t) => {
    // The run cannot start before it is spawned: paced at 1x, its simulated time can never
    // exceed the wall time since then (a load only slows it; the page may show it later).
    const spawned = performance.now();
    const server = await start(["run", "--view", "--realtime", "1", "--port", "0", "--stop", "4", "--quiet", "--out", path.join(work, "live.csv")],
      /quadfmu viewer \(live\): (http:\/\/\S+)/);
    t.after(() => stop(server.child));
    const browser = await launch();
    t.after(() => browser.close());
    const { page } = await openViewer(browser, server.url);
    const b = await until(page, "s => s.time > 1");
    const wall = (performance.now() - spawned) / 1000;
    assert.ok(b.time <= wall + 0.05, `${b.time.toFixed(3)} s simulated ${wall.toFixed(3)} s after the run was started`);
    await measureFrames(page, "live, quadfmu run --view --realtime 1", 1000);
    await page.screenshot({ path: path.join(RESULTS, "viewer_run_live.png") });
  });

  it("shows Betaflight SITL flying live in quadfmu run --view", async (t) => {
    // BetaflightCircle.ssp: the bridge starts the SITL (target/betaflight, built by make
    // betaflight) and Betaflight's attitude loops fly the seed circle; --wait holds the
    // run until the page is there, so it is seen from the start.
    const out = path.join(work, "betaflight.csv");
    const server = await start(["run", "target/fmu/BetaflightCircle.ssp", "--view", "--wait", "--port", "0", "--quiet", "--out", out],
      /quadfmu viewer \(live\): (http:\/\/\S+)/);
    t.after(() => stop(server.child));
    const browser = await launch();
    t.after(() => browser.close());
    const { page } = await openViewer(browser, server.url);
    // Up to the circle's 1 m after Betaflight arms at 1.5 s, and round it.
    const s = await until(page, "s => s.time > 4 && s.position[2] > 0.8");
    assert.ok(Math.hypot(s.position[0], s.position[1]) > 0.8, JSON.stringify(s.position));
    await page.screenshot({ path: path.join(RESULTS, "viewer_betaflight_live.png") });
  });

  it("with --wait, starts stepping when the first viewer connects", async (t) => {
    const out = path.join(work, "waited.csv");
    const server = await start(["run", "--view", "--wait", "--port", "0", "--stop", "1", "--quiet", "--out", out],
      /quadfmu viewer \(live\): (http:\/\/\S+)/);
    t.after(() => stop(server.child));
    // Nothing is stepped before a viewer is there: the CSV holds at most its header.
    await until_printed(server, /waiting for a viewer/);
    const rows = () => { try { return readFileSync(out, "utf8").trim().split("\n").length - 1; } catch { return 0; } };
    assert.ok(rows() <= 0, `${rows()} rows before any viewer`);
    const browser = await launch();
    t.after(() => browser.close());
    const { page } = await openViewer(browser, server.url);
    const s = await until(page, "s => s.time > 0.5");
    assert.ok(s.time > 0.5);
  });
});

/** Waits until `server`'s output so far, and what follows, matches `pattern`. */
function until_printed(server, pattern) {
  return new Promise((resolve) => {
    if (pattern.test(server.out)) return resolve();
    const check = (d) => {
      server.out += d;
      if (pattern.test(server.out)) resolve();
    };
    server.child.stdout.on("data", check);
  });
}

/** An ASCII STL of an axis-aligned box centred at the origin. */
function boxStl(name, [a, b, c]) {
  const v = (i) => [(i & 1 ? 1 : -1) * a / 2, (i & 2 ? 1 : -1) * b / 2, (i & 4 ? 1 : -1) * c / 2];
  const faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
  let s = `solid ${name}\n`;
  for (const [p, q, r, t] of faces) {
    for (const tri of [[p, q, r], [p, r, t]]) {
      s += "facet normal 0 0 0\nouter loop\n" + tri.map((i) => `vertex ${v(i).join(" ")}\n`).join("") + "endloop\nendfacet\n";
    }
  }
  return s + `endsolid ${name}\n`;
}

describe("CAD meshes from the plant FMU", () => {
  it("draws resources/body.stl and resources/rotor.stl instead of the procedural model", async () => {
    const body = path.join(work, "body.stl");
    const rotor = path.join(work, "rotor.stl");
    writeFileSync(body, boxStl("body", [0.3, 0.3, 0.08]));
    writeFileSync(rotor, boxStl("rotor", [0.25, 0.03, 0.01]));
    const fmu = path.join(work, "QuadrotorCad.fmu");
    execFileSync(PYTHON, ["-c", `
import shutil, sys, zipfile
shutil.copy(sys.argv[1], sys.argv[2])
with zipfile.ZipFile(sys.argv[2], "a") as z:
    z.write(sys.argv[3], "resources/body.stl")
    z.write(sys.argv[4], "resources/rotor.stl")
`, path.join(ROOT, "target/fmu/Quadrotor.fmu"), fmu, body, rotor]);
    const file = path.join(work, "seed.csv");
    const server = await start(["view", file, "--port", "0", "--fmu", fmu], /quadfmu viewer: (http:\/\/\S+)/);
    const browser = await launch();
    try {
      const { page, errors } = await openViewer(browser, server.url);
      await page.waitForFunction(() => window.quadfmu.meshes().body && window.quadfmu.meshes().rotor, null, { timeout: 0 });
      await page.evaluate(() => { window.quadfmu.pause(); window.quadfmu.seek(4); });
      await framesDrawn(page);
      assert.ok((await litPixels(page)) > 5000);
      assert.deepEqual(errors, []);
      await page.screenshot({ path: path.join(RESULTS, "viewer_cad_meshes.png") });
    } finally {
      await browser.close();
      await stop(server.child);
    }
  });

  it("draws the meshes of a vehicle made by quadfmu import", async () => {
    const fmu = path.join(work, "Imported.fmu");
    execFileSync(QUADFMU, ["import", path.join(ROOT, "tests/cad/quad.urdf"), "-o", fmu], { cwd: ROOT, stdio: "ignore" });
    const server = await start(["view", path.join(work, "seed.csv"), "--port", "0", "--fmu", fmu], /quadfmu viewer: (http:\/\/\S+)/);
    const browser = await launch();
    try {
      const { page, errors } = await openViewer(browser, server.url);
      await page.waitForFunction(() => window.quadfmu.meshes().body && window.quadfmu.meshes().rotor, null, { timeout: 0 });
      // The arm comes from the imported vehicle (l = 0.2 m, not Table 1's 0.25 m).
      const info = await (await fetch(new URL("api/info", page.url()))).json();
      assert.equal(info.l, 0.2);
      await page.evaluate(() => { window.quadfmu.pause(); window.quadfmu.seek(6); });
      await framesDrawn(page);
      assert.ok((await litPixels(page)) > 5000);
      assert.deepEqual(errors, []);
      await page.screenshot({ path: path.join(RESULTS, "viewer_imported_vehicle.png") });
    } finally {
      await browser.close();
      await stop(server.child);
    }
  });
});
