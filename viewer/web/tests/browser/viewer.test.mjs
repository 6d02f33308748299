// Browser tests of the viewer: Debian's chromium driven by playwright-core, headless, with
// SwiftShader WebGL. Needs target/release/quadfmu, target/fmu/*.fmu, viewer/dist and the
// Python venv (for the live test); `make test` builds them first.

import { after, before, describe, it } from "node:test";
import assert from "node:assert/strict";
import { spawn, execFileSync } from "node:child_process";
import { mkdirSync, mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { createSocket } from "node:dgram";
import { chromium } from "playwright-core";

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "../../../..");
const QUADFMU = path.join(ROOT, "target/release/quadfmu");
const RESULTS = path.join(ROOT, "results");
const PYTHON = path.join(ROOT, ".venv/bin/python");
const work = mkdtempSync(path.join(tmpdir(), "quadfmu-viewer-"));
mkdirSync(RESULTS, { recursive: true });

/** Starts `quadfmu …` and resolves with the process and the lines it printed so far, once
 * a line matches `ready`. */
function start(args, ready) {
  return new Promise((resolve, reject) => {
    const child = spawn(QUADFMU, args, { cwd: ROOT });
    let out = "";
    const timer = setTimeout(() => reject(new Error(`quadfmu ${args.join(" ")}: no "${ready}" in ${out}`)), 20000);
    child.stdout.on("data", (d) => {
      out += d;
      if (ready.test(out)) {
        clearTimeout(timer);
        resolve({ child, out });
      }
    });
    child.stderr.on("data", (d) => (out += d));
    child.on("exit", (code) => reject(new Error(`quadfmu exited with ${code}: ${out}`)));
  });
}

function readCsv(file) {
  const [header, ...rows] = readFileSync(file, "utf8").trim().split("\n");
  const names = header.split(",");
  const columns = Object.fromEntries(names.map((n) => [n, []]));
  for (const row of rows) row.split(",").forEach((v, i) => columns[names[i]].push(Number(v)));
  return columns;
}

async function launch() {
  return chromium.launch({
    executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
    headless: true,
    args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-background-networking",
      "--disable-component-update", "--disable-sync", "--no-first-run"],
  });
}

async function openViewer(browser, url) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 850 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.quadfmu?.state().ready === true, null, { timeout: 20000 });
  return { page, errors };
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

// Frame rates are measured and reported (results/viewer_fps.json and the note), not held
// to a wall-clock bound: the check is only that the render loop keeps drawing.
const FPS = {};

async function measureFps(page, label, ms = 3000) {
  await page.waitForTimeout(ms);
  const fps = await page.evaluate(() => window.quadfmu.fps());
  FPS[label] = Math.round(fps * 10) / 10;
  writeFileSync(path.join(RESULTS, "viewer_fps.json"), JSON.stringify(FPS, null, 2) + "\n");
  console.log(`${label}: ${fps.toFixed(1)} fps`);
  return fps;
}

describe("replay of the seed run", () => {
  let browser, server, csv, page, errors;

  before(async () => {
    const file = path.join(work, "seed.csv");
    execFileSync(QUADFMU, ["run", "--quiet", "--out", file], { cwd: ROOT });
    csv = readCsv(file);
    server = await start(["view", file, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    const url = server.out.match(/quadfmu viewer: (http:\/\/\S+)/)[1];
    browser = await launch();
    ({ page, errors } = await openViewer(browser, url));
  });

  after(async () => {
    await browser?.close();
    server?.child.kill();
  });

  it("renders the scene and fills the plots", async () => {
    await page.waitForTimeout(500);
    assert.ok((await litPixels(page)) > 5000, "the WebGL canvas shows more than background");
    const points = await page.evaluate(() => window.quadfmu.plotPoints());
    assert.equal(points.length, 3);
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
      await page.waitForTimeout(50);
      for (const c of await page.evaluate(() => window.quadfmu.cursorTimes())) assert.ok(Math.abs(c - k / 1000) < 0.05, `cursor ${c}`);
    }
  });

  it("plays, pauses and seeks", async () => {
    await page.evaluate(() => window.quadfmu.seek(2));
    await page.evaluate(() => window.quadfmu.play());
    const t0 = (await page.evaluate(() => window.quadfmu.state())).time;
    await page.waitForTimeout(600);
    const t1 = (await page.evaluate(() => window.quadfmu.state())).time;
    assert.ok(t1 > t0 + 0.2, `playing advances time: ${t0} → ${t1}`);
    await page.evaluate(() => window.quadfmu.pause());
    const p0 = (await page.evaluate(() => window.quadfmu.state())).time;
    await page.waitForTimeout(400);
    const p1 = (await page.evaluate(() => window.quadfmu.state())).time;
    assert.equal(p1, p0, "paused time stands still");
    await page.click("#play");
    await page.waitForTimeout(300);
    assert.ok((await page.evaluate(() => window.quadfmu.state())).playing, "the play button plays");
  });

  it("keeps drawing while it plays (frame rate measured)", async () => {
    await page.evaluate(() => window.quadfmu.play());
    const fps = await measureFps(page, "replay, 10 s run at 1 kHz");
    assert.ok(fps > 5, `${fps} fps`);
  });
});

describe("replay of a 10-minute run", () => {
  let browser, server, page;

  before(async () => {
    const file = path.join(work, "long.csv");
    execFileSync(QUADFMU, ["run", "--quiet", "--out", file, "--stop", "600", "--step", "0.002"], { cwd: ROOT });
    server = await start(["view", file, "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    browser = await launch();
    ({ page } = await openViewer(browser, server.out.match(/quadfmu viewer: (http:\/\/\S+)/)[1]));
  });

  after(async () => {
    await browser?.close();
    server?.child.kill();
  });

  it("keeps drawing while it plays (frame rate measured)", async () => {
    await page.evaluate(() => { window.quadfmu.setSpeed(10); window.quadfmu.seek(300); window.quadfmu.play(); });
    const fps = await measureFps(page, "replay, 10-minute run at 500 Hz, 10x speed");
    assert.ok(fps > 5, `${fps} fps`);
    const s = await page.evaluate(() => window.quadfmu.state());
    assert.ok(s.time > 300 && s.samples > 40000, JSON.stringify(s));
    await page.screenshot({ path: path.join(RESULTS, "viewer_long_run.png") });
  });
});

describe("live from an FMI master", () => {
  let browser, server, page;

  it("shows the plant flying in fmpy with telemetry_port set", async () => {
    server = await start(["view", "--listen", "0", "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
    const udp = Number(server.out.match(/udp 127\.0\.0\.1:(\d+)/)[1]);
    const url = server.out.match(/quadfmu viewer: (http:\/\/\S+)/)[1];
    browser = await launch();
    // The tab is open before any data arrives: it waits, then shows it.
    page = await browser.newPage({ viewport: { width: 1200, height: 800 } });
    await page.goto(url);
    await page.waitForFunction(() => window.quadfmu !== undefined, null, { timeout: 20000 });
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
    const fmpy = spawn(PYTHON, ["-c", script]);
    await page.waitForFunction(() => window.quadfmu.state().ready === true, null, { timeout: 20000 });
    const a = await page.evaluate(() => window.quadfmu.state());
    await page.waitForTimeout(800);
    const b = await page.evaluate(() => window.quadfmu.state());
    assert.ok(b.time > a.time + 0.3, `live time advances: ${a.time} → ${b.time}`);
    assert.ok(b.position[2] > 0.5, `the drone climbs: z = ${b.position[2]}`);
    await page.screenshot({ path: path.join(RESULTS, "viewer_live.png") });
    await new Promise((r) => fmpy.on("exit", r));
    const stats = await (await fetch(new URL("api/stats", url))).json();
    assert.ok(stats.frames > 100, JSON.stringify(stats));
    assert.equal(stats.malformed, 2, JSON.stringify(stats));
    assert.equal(stats.oversized, 1, JSON.stringify(stats));
    await browser.close();
    server.child.kill();
  });

  it("shows quadfmu run --view live, paced by --realtime", async () => {
    server = await start(["run", "--view", "--realtime", "1", "--port", "0", "--stop", "4", "--quiet", "--out", path.join(work, "live.csv")],
      /quadfmu viewer \(live\): (http:\/\/\S+)/);
    const url = server.out.match(/quadfmu viewer \(live\): (http:\/\/\S+)/)[1];
    browser = await launch();
    ({ page } = await openViewer(browser, url));
    const a = await page.evaluate(() => window.quadfmu.state());
    await page.waitForTimeout(1000);
    const b = await page.evaluate(() => window.quadfmu.state());
    // Paced at 1x: about one simulated second per wall second, not the whole run at once.
    assert.ok(b.time > a.time + 0.5 && b.time < 4, `${a.time} → ${b.time}`);
    await measureFps(page, "live, quadfmu run --view --realtime 1", 1000);
    await page.screenshot({ path: path.join(RESULTS, "viewer_run_live.png") });
    await browser.close();
    server.child.kill();
  });
});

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
      const { page, errors } = await openViewer(browser, server.out.match(/quadfmu viewer: (http:\/\/\S+)/)[1]);
      await page.waitForFunction(() => window.quadfmu.meshes().body && window.quadfmu.meshes().rotor, null, { timeout: 20000 });
      await page.evaluate(() => { window.quadfmu.pause(); window.quadfmu.seek(4); });
      await page.waitForTimeout(300);
      assert.ok((await litPixels(page)) > 5000);
      assert.deepEqual(errors, []);
      await page.screenshot({ path: path.join(RESULTS, "viewer_cad_meshes.png") });
    } finally {
      await browser.close();
      server.child.kill();
    }
  });

  it("draws the meshes of a vehicle made by quadfmu import", async () => {
    const fmu = path.join(work, "Imported.fmu");
    execFileSync(QUADFMU, ["import", path.join(ROOT, "tests/cad/quad.urdf"), "-o", fmu], { cwd: ROOT, stdio: "ignore" });
    const server = await start(["view", path.join(work, "seed.csv"), "--port", "0", "--fmu", fmu], /quadfmu viewer: (http:\/\/\S+)/);
    const browser = await launch();
    try {
      const { page, errors } = await openViewer(browser, server.out.match(/quadfmu viewer: (http:\/\/\S+)/)[1]);
      await page.waitForFunction(() => window.quadfmu.meshes().body && window.quadfmu.meshes().rotor, null, { timeout: 20000 });
      // The arm comes from the imported vehicle (l = 0.2 m, not Table 1's 0.25 m).
      const info = await (await fetch(new URL("api/info", page.url()))).json();
      assert.equal(info.l, 0.2);
      await page.evaluate(() => { window.quadfmu.pause(); window.quadfmu.seek(6); });
      await page.waitForTimeout(300);
      assert.ok((await litPixels(page)) > 5000);
      assert.deepEqual(errors, []);
      await page.screenshot({ path: path.join(RESULTS, "viewer_imported_vehicle.png") });
    } finally {
      await browser.close();
      server.child.kill();
    }
  });
});
