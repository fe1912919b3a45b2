// The JavaScript decoder of the skeleton bitstream (web/skel-decoder.js) against the C++ one.
//
//   node tests/web/decoder_agrees.mjs RECORDING.gdp REF_DIR [--upsample N]
//
// RECORDING.gdp: gdppay's output of application/x-ti-skel frames. REF_DIR: the C++ decoder's
// clouds of the same frames, one PLY file per decoded frame (tiskeldec ! tiplyenc !
// multifilesink location=REF_DIR/cloud-%04d.ply), in name order. The JS decoder decodes every
// frame of the recording; each frame it decodes is compared with the next cloud: the same point
// count, and point by point in order positions within 0.5 mm (float32 against double rounding),
// colours within 2 per channel and a mean colour difference below 0.5. --upsample is the C++
// decoder's upsample (tiskeldec's is 2); without it, the ratio of the first frame's point counts
// says it. Then malformed frames (truncated, a flipped byte, a flipped CRC, a wrong version) must
// throw Errors with messages, and the decoder must recover at the next key frame.
//
// Exits 0 when all agree, 1 with a message naming the first mismatch.

import { readFileSync, readdirSync } from 'node:fs';
import { join } from 'node:path';
import { performance } from 'node:perf_hooks';

import { SkelDecoder } from '../../web/skel-decoder.js';

const MAX_POSITION_M = 0.0005;
const MAX_COLOUR = 2;
const MAX_MEAN_COLOUR = 0.5;

function die(message) {
  console.error(`decoder_agrees: FAIL: ${message}`);
  process.exit(1);
}

// The buffers (payload type 1) of a GStreamer data protocol 1.0 file.
export function readGdp(bytes) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const buffers = [];
  let pos = 0;
  while (pos < bytes.length) {
    if (bytes.length - pos < 62) die(`${bytes.length - pos} bytes at the end of the GDP file are no packet header`);
    const type = view.getUint16(pos + 4, false);
    const length = view.getUint32(pos + 6, false);
    if (bytes[pos] !== 1) die(`GDP packet at ${pos}: version ${bytes[pos]}.${bytes[pos + 1]}, not 1.0`);
    if (pos + 62 + length > bytes.length) die(`GDP packet at ${pos}: truncated payload`);
    if (type === 1) buffers.push(bytes.subarray(pos + 62, pos + 62 + length));
    pos += 62 + length;
  }
  return buffers;
}

// tiplyenc's PLY (docs/ply.md): {count, xyz: Float32Array, rgb: Uint8Array}.
export function readPly(bytes, name) {
  const headerEnd = (() => {
    const marker = Buffer.from('end_header\n');
    const at = Buffer.from(bytes.buffer, bytes.byteOffset, bytes.byteLength).indexOf(marker);
    if (at < 0) die(`${name}: no end_header`);
    return at + marker.length;
  })();
  const header = Buffer.from(bytes.subarray(0, headerEnd)).toString('latin1').split('\n');
  if (header[0] !== 'ply') die(`${name}: not a PLY file`);
  let format = '', count = -1, inVertex = false;
  const props = [];
  for (const line of header) {
    const w = line.trim().split(/\s+/);
    if (w[0] === 'format') format = w[1];
    else if (w[0] === 'element') {
      inVertex = w[1] === 'vertex';
      if (inVertex) count = Number(w[2]);
      else if (count >= 0 && Number(w[2]) > 0) die(`${name}: an element after vertex is not read`);
    } else if (w[0] === 'property' && inVertex) {
      if (w[1] === 'list') die(`${name}: list properties are not read`);
      props.push({ type: w[1], name: w[2] });
    }
  }
  const sizes = { float: 4, float32: 4, uchar: 1, uint8: 1, double: 8, float64: 8 };
  for (const p of props) if (!(p.type in sizes)) die(`${name}: property type ${p.type} is not read`);
  const stride = props.reduce((s, p) => s + sizes[p.type], 0);
  const xyz = new Float32Array(3 * count), rgb = new Uint8Array(3 * count).fill(255);
  const slot = { x: [xyz, 0], y: [xyz, 1], z: [xyz, 2], red: [rgb, 0], green: [rgb, 1], blue: [rgb, 2] };
  if (format === 'binary_little_endian') {
    if (bytes.length - headerEnd !== stride * count) {
      die(`${name}: ${bytes.length - headerEnd} data bytes for ${count} points`);
    }
    const view = new DataView(bytes.buffer, bytes.byteOffset + headerEnd, stride * count);
    let at = 0;
    for (let i = 0; i < count; i++) {
      for (const p of props) {
        let v;
        if (p.type === 'float' || p.type === 'float32') v = view.getFloat32(at, true);
        else if (p.type === 'double' || p.type === 'float64') v = view.getFloat64(at, true);
        else v = view.getUint8(at);
        at += sizes[p.type];
        const s = slot[p.name];
        if (s) s[0][3 * i + s[1]] = v;
      }
    }
  } else if (format === 'ascii') {
    const words = Buffer.from(bytes.subarray(headerEnd)).toString('latin1').trim().split(/\s+/);
    if (words.length !== props.length * count) die(`${name}: ${words.length} values for ${count} points`);
    let at = 0;
    for (let i = 0; i < count; i++) {
      for (const p of props) {
        const s = slot[p.name];
        if (s) s[0][3 * i + s[1]] = Number(words[at]);
        at++;
      }
    }
  } else {
    die(`${name}: format ${format} is not read`);
  }
  return { count, xyz, rgb };
}

function compare(js, ref, label) {
  const n = js.positions.length / 3;
  if (n !== ref.count) die(`${label}: the JS decoder made ${n} points, the C++ one ${ref.count}`);
  let maxPos = 0, maxPosAt = -1, maxCol = 0, maxColAt = -1, sumCol = 0;
  const p = js.positions, c = js.colors;
  for (let i = 0; i < 3 * n; i++) {
    const d = Math.abs(p[i] - ref.xyz[i]);
    if (!(d <= maxPos)) {
      maxPos = d;
      maxPosAt = i;
    }
    const e = Math.abs(c[i] - ref.rgb[i]);
    sumCol += e;
    if (e > maxCol) {
      maxCol = e;
      maxColAt = i;
    }
  }
  const meanCol = n ? sumCol / (3 * n) : 0;
  const stats = { points: n, maxPos, meanCol, maxCol };
  const where = (i) => `point ${Math.floor(i / 3)} channel ${i % 3}`;
  if (!(maxPos <= MAX_POSITION_M)) {
    const i = maxPosAt;
    die(`${label}: position ${where(i)} is ${p[i]} m in JS, ${ref.xyz[i]} m in C++ ` +
      `(${(maxPos * 1000).toFixed(3)} mm apart, more than ${MAX_POSITION_M * 1000} mm)`);
  }
  if (maxCol > MAX_COLOUR) {
    const i = maxColAt;
    die(`${label}: colour ${where(i)} is ${c[i]} in JS, ${ref.rgb[i]} in C++ (more than ${MAX_COLOUR} apart)`);
  }
  if (!(meanCol < MAX_MEAN_COLOUR)) {
    die(`${label}: the mean colour difference is ${meanCol.toFixed(3)}, not below ${MAX_MEAN_COLOUR}`);
  }
  return stats;
}

function expectThrow(label, fn) {
  try {
    fn();
  } catch (e) {
    if (!(e instanceof Error) || !e.message) die(`${label}: threw something without a message`);
    console.log(`  malformed: ${label}: "${e.message}"`);
    return e.message;
  }
  die(`${label}: the decoder accepted it`);
}

function malformedTests(frames) {
  const keyAt = frames.findIndex((f) => f[0] === 0x54 && f[5] === 0);
  const deltaAt = frames.findIndex((f, i) => i > keyAt && f[0] === 0xd3);
  if (keyAt < 0) die('the recording has no key frame');
  const key = frames[keyAt];
  const d = new SkelDecoder();
  expectThrow('empty frame', () => d.decode(new Uint8Array(0)));
  expectThrow('truncated key frame', () => d.decode(key.subarray(0, key.length - 10)));
  expectThrow('key frame cut to its header', () => d.decode(key.subarray(0, 18)));
  const flipped = key.slice();
  flipped[Math.floor(flipped.length / 2)] ^= 0x40;
  const m = expectThrow('a byte flipped in a key frame', () => d.decode(flipped));
  if (!/CRC/.test(m)) die(`a flipped byte: the message does not name the CRC: ${m}`);
  const crc = key.slice();
  crc[crc.length - 1] ^= 1;
  expectThrow('a flipped CRC byte', () => d.decode(crc));
  const version = key.slice();
  version[4] = 2;
  expectThrow('version 2', () => d.decode(version));
  expectThrow('a version 2 delta tag', () => d.decode(new Uint8Array([0xd2, 0, 0, 0, 0, 0, 0, 0])));
  // The same bytes with a valid CRC but a body cut short: the body's own checks must catch it.
  const resealed = reseal(key.subarray(0, key.length - 40));
  expectThrow('a key frame whose body is cut (CRC resealed)', () => d.decode(resealed));
  // After all that, the decoder still decodes the key frame and the delta after it.
  const ok = d.decode(key);
  if (ok.status !== 'decoded') die(`the key frame after malformed ones: ${ok.status}`);
  if (deltaAt === keyAt + 1) {
    const delta = frames[deltaAt];
    // A flipped byte is refused by its CRC before anything moves: the same frame intact follows.
    const bad = delta.slice();
    bad[bad.length - 5] ^= 0x10;
    expectThrow('a byte flipped in a delta frame', () => d.decode(bad));
    // A delta frame whose residual level is out of range (its CRC made right) is refused by the
    // body's checks, and breaks the chain: the next delta frame waits for a key frame.
    const body = delta.slice(0, delta.length - 4);
    body[3] = 101;
    expectThrow('a delta frame of residual level 101 (CRC resealed)', () => d.decode(reseal(body)));
    const after = d.decode(delta);
    if (after.status !== 'need-key-frame') {
      die(`a delta frame after a corrupt one: ${after.status}, not need-key-frame`);
    }
    if (d.decode(key).status !== 'decoded') die('the key frame after a broken chain was not decoded');
    if (d.decode(delta).status !== 'decoded') die('the delta frame after the key frame was not decoded');
  }
  configFrameTests(key, frames[keyAt + 1]);
  corruptionTests(key, frames[keyAt + 1]);
  // A delta frame that skips one waits for a key frame.
  const skip = frames.findIndex((f, i) => i > keyAt + 1 && f[0] === 0xd3);
  if (skip === keyAt + 2 && frames[keyAt + 1][0] === 0xd3) {
    const e = new SkelDecoder();
    e.decode(key);
    if (e.decode(frames[skip]).status !== 'need-key-frame') die('a delta frame after a lost one was decoded');
  }
}

// A config frame made of the key frame's skeleton section: decoded as the topology alone, it
// changes neither the model nor the chain of frames.
function configFrameTests(key, next) {
  let pos = 17;
  for (let l = 0; l < key[16]; l++) pos += 1 + key[pos] + 1 + 28;
  const config = key.slice(0, pos);
  config[5] = 2;
  const d = new SkelDecoder();
  const k = d.decode(key);
  const names = k.links.join(',');
  const c = d.decode(reseal(config));
  if (c.status !== 'config') die(`a config frame: status ${c.status}`);
  if (c.links.join(',') !== names) die(`a config frame: links ${c.links.join(',')}, the key frame's ${names}`);
  if (next[0] === 0xd3 && d.decode(next).status !== 'decoded') {
    die('the delta frame after a config frame was not decoded');
  }
  const longer = new Uint8Array(pos + 1);
  longer.set(config);
  expectThrow('a config frame with a byte after the skeleton', () => d.decode(reseal(longer)));
  console.log(`  config frame: ${key[16]} links, the chain kept`);
}

// Random bytes of key and delta frames changed, their CRC made right: each frame must be
// decoded or refused with an Error that has a message (never another exception or a hang).
function corruptionTests(key, next) {
  let seed = 12345;
  const random = (n) => {
    seed ^= seed << 13;
    seed ^= seed >>> 17;
    seed ^= seed << 5;
    return (seed >>> 0) % n;
  };
  let accepted = 0, refused = 0;
  const t0 = performance.now();
  for (let trial = 0; trial < 200; trial++) {
    const delta = next[0] === 0xd3 && trial % 2 === 1;
    const frame = (delta ? next : key).slice(0, -4);
    const header = delta ? 3 : 16;
    for (let k = 1 + random(3); k > 0; k--) frame[header + random(frame.length - header)] ^= 1 << random(8);
    const d = new SkelDecoder();
    if (delta) d.decode(key);
    try {
      d.decode(reseal(frame));
      accepted++;
    } catch (e) {
      if (!(e instanceof Error) || !e.message) die(`a corrupt frame (trial ${trial}) threw ${e}`);
      refused++;
    }
  }
  console.log(`  corrupt frames (CRC resealed): ${refused} refused with a message, ${accepted} decoded ` +
    `(bits the format cannot check), ${(performance.now() - t0).toFixed(0)} ms`);
}

// A frame's bytes with its body size (key and config frames) and CRC made right again.
function reseal(frame) {
  const out = new Uint8Array(frame.length + 4);
  out.set(frame);
  const view = new DataView(out.buffer);
  if (frame[0] === 0x54) view.setUint32(12, frame.length - 16, true);
  let c = 0xffffffff;
  for (let i = 0; i < frame.length; i++) {
    c ^= out[i];
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  }
  view.setUint32(frame.length, (c ^ 0xffffffff) >>> 0, true);
  return out;
}

function main() {
  const args = process.argv.slice(2);
  let upsample = 0;
  const u = args.indexOf('--upsample');
  if (u >= 0) {
    upsample = Number(args[u + 1]);
    args.splice(u, 2);
  }
  if (args.length !== 2) {
    console.error('usage: node tests/web/decoder_agrees.mjs RECORDING.gdp REF_DIR [--upsample N]');
    process.exit(2);
  }
  const [recording, refDir] = args;
  const frames = readGdp(new Uint8Array(readFileSync(recording)));
  const refs = readdirSync(refDir).filter((f) => f.endsWith('.ply')).sort();
  if (frames.length === 0) die(`${recording} holds no buffers`);
  if (refs.length === 0) die(`${refDir} holds no PLY clouds: nothing to compare`);
  const first = readPly(new Uint8Array(readFileSync(join(refDir, refs[0]))), refs[0]);
  if (!upsample) {
    // The first decoded frame at upsample 1: the reference has upsample^2 points per cell.
    const probe = new SkelDecoder();
    let n = -1;
    for (const f of frames) {
      const r = probe.decode(f);
      if (r.status === 'decoded') {
        n = r.positions.length / 3;
        break;
      }
    }
    for (let k = 1; k <= 4; k++) if (n > 0 && first.count === n * k * k) upsample = k;
    if (!upsample) {
      die(`the first cloud has ${first.count} points; the JS decoder shows ${n} cells (no upsample 1..4 fits)`);
    }
    console.log(`decoder_agrees: the reference is at upsample ${upsample} (${first.count} points for ${n} cells)`);
  }
  const decoder = new SkelDecoder({ upsample });
  let compared = 0;
  const keyMs = [], deltaMs = [];
  let worst = { maxPos: 0, meanCol: 0, maxCol: 0 };
  const statuses = { decoded: 0, 'need-key-frame': 0, config: 0 };
  const levels = new Map();
  frames.forEach((frame, index) => {
    const t0 = performance.now();
    let out;
    try {
      out = decoder.decode(frame);
    } catch (e) {
      die(`frame ${index} of the recording: the JS decoder threw: ${e.message}`);
    }
    const ms = performance.now() - t0;
    statuses[out.status]++;
    if (out.status !== 'decoded') return;
    (out.key ? keyMs : deltaMs).push(ms);
    const kind = out.key ? 'key' : `level ${out.residualLevel}`;
    levels.set(kind, (levels.get(kind) ?? 0) + 1);
    if (compared >= refs.length) {
      die(`the JS decoder decoded more frames than the ${refs.length} clouds in ${refDir}`);
    }
    const name = refs[compared];
    const ref = compared === 0 ? first : readPly(new Uint8Array(readFileSync(join(refDir, name))), name);
    const label = `frame ${out.frameNumber} (${out.key ? 'key' : `delta, level ${out.residualLevel}`}) vs ${name}`;
    const s = compare(out, ref, label);
    console.log(`  ${label}: ${s.points} points, max position difference ${(s.maxPos * 1000).toFixed(4)} mm, ` +
      `colour max ${s.maxCol} mean ${s.meanCol.toFixed(4)}`);
    worst = {
      maxPos: Math.max(worst.maxPos, s.maxPos), meanCol: Math.max(worst.meanCol, s.meanCol),
      maxCol: Math.max(worst.maxCol, s.maxCol),
    };
    compared++;
  });
  if (compared !== refs.length) die(`the JS decoder decoded ${compared} frames, the C++ one ${refs.length}`);
  const mean = (a) => (a.length ? a.reduce((x, y) => x + y, 0) / a.length : 0);
  console.log(`decoder_agrees: ${compared} frames compared (${statuses.decoded} decoded, ` +
    `${statuses.config} config, ` +
    `${statuses['need-key-frame']} waiting for a key frame), upsample ${upsample}; ` +
    [...levels].map(([k, n]) => `${n} ${k}`).join(', '));
  console.log(`decoder_agrees: worst: max position difference ${(worst.maxPos * 1000).toFixed(4)} mm, ` +
    `max colour difference ${worst.maxCol}, worst mean colour difference ${worst.meanCol.toFixed(4)}`);
  console.log(`decoder_agrees: JS decode ${mean(keyMs).toFixed(1)} ms per key frame (${keyMs.length}), ` +
    `${mean(deltaMs).toFixed(1)} ms per delta frame (${deltaMs.length})`);
  malformedTests(frames);
  console.log('decoder_agrees: OK');
}

main();
