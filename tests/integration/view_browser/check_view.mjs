// Loads the firl view page in Debian's chromium (headless, via playwright-core), waits until the
// page has drawn the expected number of agents, checks the panel, saves a screenshot and prints
// one JSON line with what it saw. Exit codes: 0 ok, 1 check failed, 3 browser could not start.
//
// node check_view.mjs URL EXPECTED SCREENSHOT.png [TIMEOUT_S]
import { chromium } from "playwright-core";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

const [url, expectedArg, shot, timeoutArg] = process.argv.slice(2);
const expected = Number(expectedArg);
const timeoutMs = 1000 * Number(timeoutArg || 60);
if (!url || !Number.isInteger(expected) || !shot) {
  console.error("usage: node check_view.mjs URL EXPECTED SCREENSHOT.png [TIMEOUT_S]");
  process.exit(2);
}

const profile = mkdtempSync(join(tmpdir(), "firl-view-chromium-"));
let browser;  // a persistent context on a fresh, empty profile (playwright's --user-data-dir)
try {
  browser = await chromium.launchPersistentContext(profile, {
    executablePath: process.env.FIRL_CHROMIUM || "/usr/bin/chromium",
    headless: true,
    viewport: { width: 1200, height: 800 },
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  });
} catch (e) {
  console.error("cannot start chromium: " + e.message);
  rmSync(profile, { recursive: true, force: true });
  process.exit(3);
}

let rc = 1;
const seen = {};
try {
  const page = await browser.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  const t0 = Date.now();
  // Not "load": the page's event stream stays open.
  await page.goto(url, { waitUntil: "domcontentloaded", timeout: timeoutMs });
  seen.loaded_ms = Date.now() - t0;
  // The canvas publishes how many agent dots it drew in its last paint.
  try {
    await page.waitForFunction(
      (n) => Number(document.getElementById("view").dataset.drawnAgents) === n &&
             Number(document.getElementById("missing").dataset.count) === 0,
      expected, { timeout: timeoutMs, polling: 250 });
  } catch (e) {
    seen.wait_error = e.message.split("\n")[0];
  }
  seen.agents_ms = Date.now() - t0;
  // Let a few more frames arrive, so the screenshot shows the swarm moving away from round 0.
  await page.waitForTimeout(1500);
  Object.assign(seen, await page.evaluate(() => ({
    drawn: Number(document.getElementById("view").dataset.drawnAgents),
    body_drawn: Number(document.body.dataset.agentsDrawn),
    expected: Number(document.body.dataset.expected),
    round: document.getElementById("round").textContent,
    episode: document.getElementById("episode").textContent,
    coverage: document.getElementById("coverage").textContent,
    inside: document.getElementById("inside").textContent,
    missing: document.getElementById("missing").textContent,
    links: document.getElementById("links").textContent,
    phenomenon: document.getElementById("phenomenon").textContent,
    conn: document.getElementById("conn").textContent,
  })));
  seen.errors = errors;
  await page.screenshot({ path: shot, timeout: timeoutMs });
  seen.screenshot = shot;
  rc = seen.drawn === expected && seen.expected === expected && errors.length === 0 ? 0 : 1;
} catch (e) {
  seen.error = String(e);
} finally {
  await browser.close();
  rmSync(profile, { recursive: true, force: true });
}
console.log(JSON.stringify(seen));
process.exit(rc);
