// A browser test that fails leaves nothing running: the harness kills its quadfmu and
// chromium, so `node --test` ends (it hung when they were left behind).

import { it } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { mkdtempSync, readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));

function alive(pid) {
  try {
    process.kill(pid, 0);
    return true;
  } catch (e) {
    return e.code !== "ESRCH";
  }
}

it("a failing test's quadfmu and chromium are gone when it ends", async () => {
  const dir = mkdtempSync(path.join(tmpdir(), "quadfmu-cleanup-"));
  const pids = path.join(dir, "pids.json");
  // A test run of its own: without the variable by which node marks its test processes.
  const { NODE_TEST_CONTEXT: _, ...env } = process.env;
  const child = spawn(process.execPath, ["--test", path.join(here, "fixtures/fails-with-children.mjs")], {
    env: { ...env, QUADFMU_FIXTURE_PIDS: pids, QUADFMU_FIXTURE_OUT: path.join(dir, "run.csv") },
    stdio: ["ignore", "pipe", "pipe"],
  });
  let out = "";
  child.stdout.on("data", (d) => (out += d));
  child.stderr.on("data", (d) => (out += d));
  try {
    const code = await new Promise((r) => child.on("exit", r));
    assert.notEqual(code, 0, "the fixture test fails");
    assert.match(out, /on purpose, with children running/);
    const [server, browser] = JSON.parse(readFileSync(pids, "utf8"));
    // Killed processes are reaped by init a moment later: wait for that, however long.
    while (alive(server) || alive(browser)) await new Promise((r) => setTimeout(r, 50));
  } finally {
    if (child.exitCode === null) child.kill("SIGKILL");
  }
});
