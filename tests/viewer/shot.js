// Screenshots of Rerun's web viewer in headless Chromium (software WebGL through SwiftShader),
// each taken once the picture has stopped changing. Part of the opt-in viewer test
// (scripts/dashboard-shots.sh, tests/viewer/dashboard_shots.py).
//
// Usage: node shot.js CHROMIUM WIDTHxHEIGHT MIN_MS MAX_MS URL OUT.png [URL OUT.png ...]
//
// Each page is given MIN_MS to load its recording, then screenshotted every two seconds until
// two shots in a row are the same or MAX_MS have passed; the last shot is written to OUT.png.
// Needs playwright-core on NODE_PATH.
const fs = require("fs");
const { chromium } = require("playwright-core");

// Software WebGL on a busy machine can take long over one frame: generous timeouts.
const SHOT = { timeout: 180000 };

async function settle(page, minMs, maxMs) {
  await page.waitForTimeout(minMs);
  let last = await page.screenshot(SHOT);
  const t0 = Date.now();
  while (Date.now() - t0 < maxMs - minMs) {
    await page.waitForTimeout(2000);
    const next = await page.screenshot(SHOT);
    if (next.equals(last)) {
      return { shot: next, settled: true };
    }
    last = next;
  }
  return { shot: last, settled: false };
}

async function main() {
  const [exe, size, minArg, maxArg, ...pairs] = process.argv.slice(2);
  const [width, height] = (size || "").split("x").map(Number);
  const [minMs, maxMs] = [Number(minArg), Number(maxArg)];
  if (!exe || !(width > 0 && height > 0) || !(minMs >= 0 && maxMs >= minMs) || pairs.length % 2 || !pairs.length) {
    throw new Error("usage: node shot.js CHROMIUM WIDTHxHEIGHT MIN_MS MAX_MS URL OUT.png [URL OUT.png ...]");
  }
  const browser = await chromium.launch({
    executablePath: exe,
    args: [
      "--no-sandbox",
      "--disable-gpu",
      "--use-gl=angle",
      "--use-angle=swiftshader",
      "--enable-unsafe-swiftshader",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
  });
  try {
    for (let i = 0; i < pairs.length; i += 2) {
      const [url, out] = [pairs[i], pairs[i + 1]];
      const page = await browser.newPage({ viewport: { width, height } });
      await page.goto(url, { timeout: 180000 });
      const { shot, settled } = await settle(page, minMs, maxMs);
      fs.writeFileSync(out, shot);
      console.log(`${out}: ${settled ? "settled" : "still changing after " + maxMs + " ms"}`);
      await page.close();
    }
  } finally {
    await browser.close();
  }
}

main().catch((e) => {
  console.error(`shot.js: ${e.message}`);
  process.exit(1);
});
