// The viewer page (web/, docs/viewer.md) in headless Chromium, loaded from a live ti-serve (the
// studio site): the page's own statistics (window.tiStats) show frames decoded without errors,
// a screenshot shows the person (compared with the same page showing nothing), and with the
// drawing paused the mouse orbits and zooms the view while frames are still decoded.
// Usage: node tests/web/web_viewer.mjs TI_SERVE OUT_DIR [HTTP_PORT] [RTSP_PORT]
import { writeFileSync } from 'node:fs';
import path from 'node:path';

import {
  decodeScreenshot, difference, launchBrowser, sleep, startServe, stopServe,
} from './browser.mjs';

const [bin, outDir, httpPort = '28780', rtspPort = '28781'] = process.argv.slice(2);
if (!bin || !outDir) {
  console.error('usage: web_viewer.mjs TI_SERVE OUT_DIR [HTTP_PORT] [RTSP_PORT]');
  process.exit(2);
}
const WANT_FRAMES = 45;
const base = `http://127.0.0.1:${httpPort}/`;
let failed = false;
const check = (ok, what) => {
  console.log(`${ok ? 'ok' : 'FAIL'}: ${what}`);
  if (!ok) failed = true;
};
const stats = (page) => page.evaluate(() => ({ ...window.tiStats }));
const hideOverlay = (page) => page.addStyleTag({ content: '#overlay { display: none; }' });

const serve = await startServe(bin, ['--rtsp-port', rtspPort, '--http-port', httpPort]);
const browser = await launchBrowser();
try {
  const viewport = { width: 960, height: 720 };
  // The same page with no stream (a port nothing listens on): the room without the person.
  const empty = await browser.newPage({ viewport });
  await empty.goto(`${base}?stream=ws://127.0.0.1:9/none`);
  await hideOverlay(empty);
  await sleep(1500);
  const background = decodeScreenshot(await empty.screenshot());
  await empty.close();

  const page = await browser.newPage({ viewport });
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(e.message));
  await page.goto(base);
  let s = await stats(page);
  const deadline = Date.now() + 120000;
  while (s.framesDecoded < WANT_FRAMES && Date.now() < deadline) {
    await sleep(500);
    s = await stats(page);
  }
  console.log(`page statistics: ${JSON.stringify(s)}`);
  check(s.framesDecoded >= WANT_FRAMES, `the page decoded ${s.framesDecoded} frames (at least ${WANT_FRAMES})`);
  check(s.errors === 0 && pageErrors.length === 0,
    `no decoding or page errors (${s.errors}: '${s.lastError}'; ${pageErrors.join('; ')})`);
  check(s.keyFrames >= 1 && s.points > 10000, `${s.keyFrames} key frames, ${s.points} points in the last frame`);
  check(s.bytesReceived > 0 && s.messages >= s.framesDecoded,
    `${s.messages} messages, ${s.bytesReceived} bytes received`);

  await hideOverlay(page);
  await sleep(200);
  const png = await page.screenshot();
  writeFileSync(path.join(outDir, 'viewer.png'), png);
  const shot = decodeScreenshot(png);
  const d = difference(background, shot);
  const area = shot.width * shot.height;
  console.log(`the person: ${d.pixels} pixels changed, box ${JSON.stringify(d.box)}, colour spread ${d.spread.map((v) => v.toFixed(1)).join(', ')}`);
  check(d.pixels > 0.02 * area, `the screenshot differs from the empty room in ${(100 * d.pixels / area).toFixed(1)} % of its pixels (more than 2 %)`);
  const w = d.box ? d.box.x1 - d.box.x0 + 1 : 0, h = d.box ? d.box.y1 - d.box.y0 + 1 : 0;
  check(h > 1.5 * w && h > 0.3 * shot.height, `what changed is a standing figure: ${w} x ${h} pixels`);
  check(d.spread.some((v) => v > 15), 'it has colours (not one flat colour)');

  // Paused: the drawing stops, decoding goes on, and the mouse moves the view.
  await page.keyboard.press('Space');
  const p0 = await stats(page);
  await sleep(2000);
  const p1 = await stats(page);
  check(p1.paused && p1.framesDecoded > p0.framesDecoded,
    `paused, frames still decoded (${p0.framesDecoded} -> ${p1.framesDecoded})`);
  const still = decodeScreenshot(await page.screenshot());
  await page.mouse.move(480, 360);
  await page.mouse.down();
  await page.mouse.move(640, 340, { steps: 8 });
  await page.mouse.up();
  await sleep(300);
  const orbited = decodeScreenshot(await page.screenshot());
  const dOrbit = difference(still, orbited);
  check(dOrbit.pixels > 0.01 * area, `a drag orbits the view (${dOrbit.pixels} pixels changed)`);
  await page.mouse.wheel(0, -600);
  await sleep(500);
  const zoomed = decodeScreenshot(await page.screenshot());
  const dZoom = difference(orbited, zoomed);
  check(dZoom.pixels > 0.01 * area, `the wheel zooms (${dZoom.pixels} pixels changed)`);
  await page.keyboard.press('Space');
  check(!(await stats(page)).paused, 'space resumes');

  // The web server: files of the web root only, GET and HEAD only, and the stream only for its
  // own pages (a page of another origin is refused before its socket opens).
  const status = async (p, init) => (await fetch(`${base.slice(0, -1)}${p}`, init)).status;
  check(await status('/viewer.js') === 200, 'a file of the web root is served');
  check(await status('/%2e%2e/README.md') !== 200 && await status('/../README.md') !== 200,
    'no file outside the web root');
  check(await status('/', { method: 'POST' }) === 405, 'POST is refused');
  const other = await browser.newPage();
  await other.goto('about:blank');
  const refused = await other.evaluate((url) => new Promise((resolve) => {
    const ws = new WebSocket(url);
    let opened = false, messages = 0;
    ws.onopen = () => { opened = true; };
    ws.onmessage = () => { messages++; };
    ws.onclose = () => resolve({ opened, messages });
    setTimeout(() => resolve({ opened, messages, open: true }), 5000);
  }), `ws://127.0.0.1:${httpPort}/stream`);
  check(!refused.opened && !refused.open && refused.messages === 0,
    `a page of another origin is refused the stream (${JSON.stringify(refused)})`);
  await other.close();
} finally {
  await browser.close();
  await stopServe(serve);
}
const served = serve.log.match(/viewers: \d+ RTSP, (\d+) web/g) || [];
console.log(`ti-serve: ${served.length ? served[served.length - 1] : 'no statistics'}`);
process.exit(failed ? 1 : 0);
