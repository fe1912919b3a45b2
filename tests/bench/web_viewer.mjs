// The viewer page in headless Chromium: the frames per second it decodes and draws, its decode
// time, and its download against the skeleton stream's own bitrate.
//
// Starts build/pipelines/ti-serve (a recording with --replay FILE, played at its 15 frames/s, or
// the live studio site), loads the page, and for each run of SECONDS reads the page's own
// statistics (window.tiStats) every second and counts the WebSocket messages it received
// (playwright's framereceived events) and the page's files. The download is the messages'
// payloads plus their WebSocket framing (RFC 6455: 2, 4 or 10 bytes a server message) against the
// payloads alone, which are the stream's coded frames byte for byte; the page's files (three.js
// and the decoder) are counted apart, once per load.
//
// Usage: node tests/bench/web_viewer.mjs [--serve build/pipelines/ti-serve] [--replay FILE]
//            [--runs 3] [--seconds 10] [--upsample 1]
// GST_PLUGIN_PATH must point at build/plugins; needs web/node_modules and /usr/bin/chromium.
import { launchBrowser, sleep, startServe, stopServe } from '../web/browser.mjs';

const opts = { serve: 'build/pipelines/ti-serve', replay: '', runs: 3, seconds: 10, upsample: 1 };
for (let i = 2; i < process.argv.length; i += 2) {
  const k = process.argv[i].replace(/^--/, '');
  if (!(k in opts)) {
    console.error(`web_viewer: unknown option ${process.argv[i]}`);
    process.exit(2);
  }
  opts[k] = typeof opts[k] === 'number' ? Number(process.argv[i + 1]) : process.argv[i + 1];
}
const median = (a) => {
  const s = [...a].sort((x, y) => x - y);
  return s.length ? (s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2) : NaN;
};
const framing = (n) => (n < 126 ? 2 : n < 65536 ? 4 : 10);

const args = ['--http-port', '28790', '--rtsp-port', '28791', '--quiet'];
if (opts.replay) args.push('--replay', opts.replay);
const serve = await startServe(opts.serve, args);
const browser = await launchBrowser();
const results = [];
try {
  for (let run = 0; run < opts.runs; run++) {
    const page = await browser.newPage({ viewport: { width: 960, height: 720 } });
    let payload = 0, framed = 0, messages = 0, files = 0;
    page.on('websocket', (ws) => ws.on('framereceived', (f) => {
      if (typeof f.payload === 'string') return;  // the server's hello
      payload += f.payload.length;
      framed += f.payload.length + framing(f.payload.length);
      messages++;
    }));
    page.on('response', async (r) => {
      try {
        files += (await r.body()).length;
      } catch {
        // the WebSocket upgrade has no body
      }
    });
    await page.goto(`http://127.0.0.1:28790/?upsample=${opts.upsample}`);
    // Warm up: the first key frame in, a second of drawing.
    for (let i = 0; i < 30 && (await page.evaluate(() => window.tiStats.framesDecoded)) < 15; i++)
      await sleep(500);
    await sleep(1000);
    const fps = [], decodeMs = [];
    const p0 = payload, f0 = framed, s0 = await page.evaluate(() => ({ ...window.tiStats }));
    const t0 = Date.now();
    for (let i = 0; i < opts.seconds; i++) {
      await sleep(1000);
      const s = await page.evaluate(() => ({ ...window.tiStats }));
      fps.push(s.fps);
      decodeMs.push(s.decodeMs);
    }
    const s1 = await page.evaluate(() => ({ ...window.tiStats }));
    const secs = (Date.now() - t0) / 1000;
    const r = {
      fps: median(fps), decodeMs: median(decodeMs),
      frames: (s1.framesDecoded - s0.framesDecoded) / secs,
      streamKbps: ((payload - p0) * 8) / 1000 / secs,
      downloadKbps: ((framed - f0) * 8) / 1000 / secs,
      errors: s1.errors, points: s1.points, files,
    };
    r.ratio = r.downloadKbps / r.streamKbps;
    results.push(r);
    console.log(`run ${run}: ${r.fps.toFixed(1)} frames/s (median of the page's per-second figure; ` +
      `${r.frames.toFixed(1)} decoded/s over ${secs.toFixed(1)} s), decode ${r.decodeMs.toFixed(1)} ms, ` +
      `${r.points} points; stream ${r.streamKbps.toFixed(0)} kbit/s, download ${r.downloadKbps.toFixed(0)} kbit/s ` +
      `(${r.ratio.toFixed(4)} x), page files ${(files / 1e6).toFixed(2)} MB once, errors ${r.errors}`);
    await page.close();
  }
} finally {
  await browser.close();
  await stopServe(serve);
}
console.log(`median of ${results.length} runs: ${median(results.map((r) => r.fps)).toFixed(1)} frames/s, ` +
  `decode ${median(results.map((r) => r.decodeMs)).toFixed(1)} ms, download ` +
  `${median(results.map((r) => r.ratio)).toFixed(4)} x the stream's bitrate ` +
  `(${median(results.map((r) => r.streamKbps)).toFixed(0)} kbit/s)`);
