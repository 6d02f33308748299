// The README's picture of the viewer: the seed run replayed in Debian's chromium at a
// chosen time, saved as docs/images/viewer.png (small: the README is a front page).
//
//   node viewer/web/scripts/readme-images.mjs      (after make fmus master viewer)
//
// The compare plot beside it is `quadfmu compare`'s results/compare_circle.png, copied
// to docs/images/ by hand. quadfmu and chromium are stopped whatever happens (the
// browser tests' harness).

import { execFileSync } from "node:child_process";
import { mkdirSync } from "node:fs";
import path from "node:path";
import { ROOT, QUADFMU, RESULTS, start, stop, launch, openViewer, until } from "../tests/browser/harness.mjs";

const csv = path.join(RESULTS, "CircleTracking.csv");
const out = path.join(ROOT, "docs", "images", "viewer.png");
mkdirSync(path.dirname(out), { recursive: true });
execFileSync(QUADFMU, ["run", "--quiet", "--out", csv], { cwd: ROOT });
// Relative to the checkout, as the HUD shows it.
const server = await start(["view", path.relative(ROOT, csv), "--port", "0"], /quadfmu viewer: (http:\/\/\S+)/);
let browser;
try {
  browser = await launch();
  const { page } = await openViewer(browser, server.url, { width: 1200, height: 700 });
  await page.evaluate(() => {
    window.quadfmu.pause();
    window.quadfmu.seek(7.5);
  });
  await until(page, "s => Math.abs(s.time - 7.5) < 1e-6");
  await page.waitForTimeout(500);
  await page.screenshot({ path: out });
  console.log(`wrote ${out}`);
} finally {
  await browser?.close();
  await stop(server.child);
}
