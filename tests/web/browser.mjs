// What the browser tests share (tests/web/web_viewer.mjs, tests/bench/web_viewer.mjs): ti-serve
// started and stopped, headless Chromium (Debian's, driven by playwright-core from web/), and
// a screenshot's pixels (8-bit RGB or RGBA PNG, as Chromium writes them).
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import zlib from 'node:zlib';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const require = createRequire(path.join(root, 'web', 'package.json'));
const { chromium } = require('playwright-core');

export const CHROMIUM = process.env.TI_CHROMIUM || '/usr/bin/chromium';

// Starts ti-serve with `args`; resolves when it serves (its "serving" line), with the process
// and its output so far (kept up to date in .log).
export function startServe(bin, args) {
  return new Promise((resolve, reject) => {
    const proc = spawn(bin, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    const out = { proc, log: '' };
    const onData = (d) => {
      out.log += d.toString();
      if (/^ti-serve: serving/m.test(out.log) && !out.ready) {
        out.ready = true;
        resolve(out);
      }
    };
    proc.stdout.on('data', onData);
    proc.stderr.on('data', onData);
    proc.on('exit', (code) => {
      if (!out.ready) reject(new Error(`ti-serve ended (${code}) before serving:\n${out.log}`));
    });
    setTimeout(() => {
      if (!out.ready) {
        proc.kill('SIGKILL');
        reject(new Error(`ti-serve did not serve within 60 s:\n${out.log}`));
      }
    }, 60000);
  });
}

export async function stopServe(serve) {
  if (serve.proc.exitCode !== null) return;
  const ended = new Promise((r) => serve.proc.on('exit', r));
  serve.proc.kill('SIGINT');
  const timer = setTimeout(() => serve.proc.kill('SIGKILL'), 5000);
  await ended;
  clearTimeout(timer);
}

// Headless Chromium with software WebGL (SwiftShader; there is no GPU) and none of its own
// network traffic (this machine has no network beyond loopback).
export async function launchBrowser() {
  return chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--use-gl=angle', '--use-angle=swiftshader',
      '--enable-unsafe-swiftshader', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// A PNG screenshot -> { width, height, rgb: Uint8Array (3 per pixel) }.
export function decodeScreenshot(png) {
  const sig = [137, 80, 78, 71, 13, 10, 26, 10];
  if (!sig.every((b, i) => png[i] === b)) throw new Error('screenshot: not a PNG');
  let pos = 8, width = 0, height = 0, colour = 0, idat = [];
  while (pos + 8 <= png.length) {
    const len = png.readUInt32BE(pos);
    const type = png.toString('latin1', pos + 4, pos + 8);
    const data = png.subarray(pos + 8, pos + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      colour = data[9];
      if (data[8] !== 8 || (colour !== 2 && colour !== 6) || data[12] !== 0)
        throw new Error(`screenshot: unexpected PNG (depth ${data[8]}, colour type ${colour}, interlace ${data[12]})`);
    } else if (type === 'IDAT') {
      idat.push(data);
    }
    pos += 12 + len;
  }
  const bpp = colour === 6 ? 4 : 3;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * bpp;
  const img = new Uint8Array(stride * height);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)];
    const src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    const cur = img.subarray(y * stride, (y + 1) * stride);
    const prev = y > 0 ? img.subarray((y - 1) * stride, y * stride) : new Uint8Array(stride);
    for (let x = 0; x < stride; x++) {
      const a = x >= bpp ? cur[x - bpp] : 0, b = prev[x], c = x >= bpp ? prev[x - bpp] : 0;
      let p;
      if (f === 0) p = 0;
      else if (f === 1) p = a;
      else if (f === 2) p = b;
      else if (f === 3) p = (a + b) >> 1;
      else if (f === 4) {
        const q = a + b - c, pa = Math.abs(q - a), pb = Math.abs(q - b), pc = Math.abs(q - c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      } else throw new Error(`screenshot: PNG filter ${f}`);
      cur[x] = (src[x] + p) & 255;
    }
  }
  const rgb = new Uint8Array(width * height * 3);
  for (let i = 0; i < width * height; i++)
    for (let k = 0; k < 3; k++) rgb[3 * i + k] = img[bpp * i + k];
  return { width, height, rgb };
}

// Where two screenshots of the same size differ (by more than `threshold` summed over r, g, b):
// the changed pixels' count, bounding box and colours' spread.
export function difference(a, b, threshold = 60) {
  let n = 0, x0 = a.width, y0 = a.height, x1 = -1, y1 = -1;
  const sum = [0, 0, 0], sq = [0, 0, 0];
  for (let y = 0; y < a.height; y++) {
    for (let x = 0; x < a.width; x++) {
      const i = 3 * (y * a.width + x);
      const d = Math.abs(a.rgb[i] - b.rgb[i]) + Math.abs(a.rgb[i + 1] - b.rgb[i + 1]) +
        Math.abs(a.rgb[i + 2] - b.rgb[i + 2]);
      if (d <= threshold) continue;
      n++;
      x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
      for (let k = 0; k < 3; k++) {
        sum[k] += b.rgb[i + k];
        sq[k] += b.rgb[i + k] * b.rgb[i + k];
      }
    }
  }
  const spread = sum.map((s, k) => (n ? Math.sqrt(Math.max(0, sq[k] / n - (s / n) ** 2)) : 0));
  return { pixels: n, box: n ? { x0, y0, x1, y1 } : null, spread };
}
