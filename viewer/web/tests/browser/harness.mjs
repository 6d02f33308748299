// What every browser test shares: starting quadfmu and chromium so that they always go
// away, whatever the test does. Every child process and browser is registered; the
// file's `after` hook, and the process's exit, kill whatever is still running, so that a
// failed test cannot leave a server behind that keeps `node --test` from ending.

import { after } from "node:test";
import { spawn } from "node:child_process";
import { mkdirSync, writeFileSync } from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

export const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "../../../..");
export const QUADFMU = process.env.QUADFMU_BIN ?? path.join(ROOT, "target/release/quadfmu");
export const RESULTS = path.join(ROOT, "results");
export const PYTHON = path.join(ROOT, ".venv/bin/python");

const children = new Set();
const servers = new Set();

function killAll() {
  for (const child of children) {
    if (child.exitCode === null && child.signalCode === null) child.kill("SIGKILL");
  }
  children.clear();
  for (const s of servers) s.process().kill("SIGKILL");
  servers.clear();
}

process.on("exit", killAll);
for (const signal of ["SIGINT", "SIGTERM"]) {
  process.on(signal, () => {
    killAll();
    process.exit(130);
  });
}
after(async () => {
  for (const s of servers) await s.close().catch(() => {});
  killAll();
});

/** A child process, registered for cleanup. */
export function spawnChild(command, args, options = {}) {
  const child = spawn(command, args, options);
  children.add(child);
  child.on("exit", () => children.delete(child));
  return child;
}

/** Stops a child (if still running) and waits until it has gone. */
export async function stop(child) {
  if (!child || child.exitCode !== null || child.signalCode !== null) return;
  const gone = new Promise((r) => child.once("exit", r));
  child.kill("SIGTERM");
  await gone;
}

/** Starts `quadfmu …` and resolves with the process and what it printed so far, once
 * the output matches `ready`; rejects if it exits first. No clock: a slow machine just
 * takes longer (node's test timeout is the guard against a hang). */
export function start(args, ready, options = {}) {
  return new Promise((resolve, reject) => {
    const child = spawnChild(QUADFMU, args, { cwd: ROOT, ...options });
    let out = "";
    let done = false;
    child.stdout.on("data", (d) => {
      out += d;
      if (!done && ready.test(out)) {
        done = true;
        resolve({ child, out, url: out.match(ready)[1] });
      }
    });
    child.stderr.on("data", (d) => (out += d));
    child.on("exit", (code) => {
      if (!done) reject(new Error(`quadfmu ${args.join(" ")} exited with ${code}: ${out}`));
    });
  });
}

/** Headless Debian chromium with SwiftShader WebGL, registered for cleanup. It runs as
 * a browser server, so that its process is known and can be killed; `close()` on the
 * browser closes the server too. */
export async function launch() {
  const server = await chromium.launchServer({
    executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
    headless: true,
    args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-background-networking",
      "--disable-component-update", "--disable-sync", "--no-first-run"],
  });
  servers.add(server);
  server.process().once("exit", () => servers.delete(server));
  const browser = await chromium.connect(server.wsEndpoint());
  const disconnect = browser.close.bind(browser);
  browser.close = async () => {
    await disconnect().catch(() => {});
    await server.close().catch(() => {});
  };
  browser.pid = server.process().pid;
  return browser;
}

/** A page at `url` once the viewer says it is ready, and the page errors it reports. */
export async function openViewer(browser, url, viewport = { width: 1400, height: 850 }) {
  const page = await browser.newPage({ viewport });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.quadfmu?.state().ready === true, null, { timeout: 0 });
  return { page, errors };
}

/** Waits (no deadline of its own) until the viewer's state satisfies `predicate`, a
 * function of the state given as source text, e.g. "s => s.time > 2". */
export async function until(page, predicate, arg) {
  await page.waitForFunction(
    ([source, arg]) => (0, eval)(source)(window.quadfmu.state(), arg),
    [predicate, arg],
    { timeout: 0, polling: 50 },
  );
  return page.evaluate(() => window.quadfmu.state());
}

// Frame rates are measured and reported (results/viewer_fps.json), not held to a bound:
// the check is only that the render loop keeps drawing.
const FPS = {};

/** Frames drawn over `ms` of wall clock, and the rate, recorded under `label`. */
export async function measureFrames(page, label, ms = 3000) {
  const before = await page.evaluate(() => window.quadfmu.frames());
  await page.waitForTimeout(ms);
  const frames = (await page.evaluate(() => window.quadfmu.frames())) - before;
  const fps = await page.evaluate(() => window.quadfmu.fps());
  FPS[label] = Math.round(fps * 10) / 10;
  mkdirSync(RESULTS, { recursive: true });
  writeFileSync(path.join(RESULTS, "viewer_fps.json"), JSON.stringify(FPS, null, 2) + "\n");
  console.log(`${label}: ${fps.toFixed(1)} fps (${frames} frames in ${ms} ms)`);
  return frames;
}

/** Waits until the page has drawn `n` more frames (what a change needs to show). */
export async function framesDrawn(page, n = 3) {
  const drawn = await page.evaluate(() => window.quadfmu.frames());
  await page.waitForFunction(([d, n]) => window.quadfmu.frames() >= d + n, [drawn, n], { timeout: 0 });
}
