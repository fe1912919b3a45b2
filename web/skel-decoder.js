// A decoder of the skeleton codec's bitstream (application/x-ti-skel, version 3;
// docs/bitstream.md) for Node and the browser: one frame's bytes to the skeleton's pose and the
// decoded points, as lib/codec/skel_decoder.cpp decodes them.
//
//   const decoder = new SkelDecoder();          // {upsample: 1} by default
//   const out = decoder.decode(frameBytes);     // throws an Error naming a malformed frame
//   out.status: 'decoded' | 'need-key-frame' | 'config'
//
// One point per shown cell at the cell's centre (upsample 1), or upsample x upsample points per
// cell spread over it with their radius and colour blended from the neighbouring shown cells
// (tiskeldec's default is 2), in the C++ decoder's order: links in order, each link's rows in
// order, the shown cells of a row left to right (and each cell's sub-cells row by row).
//
// The arrays of a result (positions, colors, joints) are views of the decoder's own buffers:
// they hold until the next call of decode().

import { crc32 } from './crc32.js';
import { JpegDecoder } from './jpeg.js';
import { decodePngGray8, inflateExactly } from './png.js';
import { ByteReader, PoseCoder, dequantisePose, forwardKinematics, lround, readPose, readSkeleton } from './pose.js';

const VERSION = 3;
const DELTA_TAG = 0xd0 + VERSION;
const HEADER_BYTES = 16;
const DELTA_HEADER_BYTES = 3;
const TRAILER_BYTES = 4;
const MAX_GRID_SIDE = 4096;
const MAX_GRID_CELLS = 1 << 20;
const MAX_ATLAS_PIXELS = 1 << 24;
const MAX_COORDINATE = 1000;
const ALIGN = 16;
const RESIDUAL_ZERO = 128;
const HIDDEN = 1e30;
const RADIUS_STEP_F = Math.fround(1e-4);

const roundUp = (v, to) => Math.ceil(v / to) * to;

// ---------------------------------------------------------------------------------------------
// Frame header

function fail(what, message) {
  throw new Error(`${what}: ${message}`);
}

function checkCrc(frame) {
  const end = frame.length - TRAILER_BYTES;
  const stored = (frame[end] | (frame[end + 1] << 8) | (frame[end + 2] << 16) |
    (frame[end + 3] << 24)) >>> 0;
  if (stored !== crc32(frame.subarray(0, end))) fail('tiskel frame', 'CRC mismatch (corrupt frame)');
}

// {type: 'key' | 'delta' | 'config', frameNumber, bodyStart, bodyEnd}; throws for a frame whose
// magic, version, type, flags, size or CRC is wrong.
export function parseFrameHeader(frame) {
  const what = 'tiskel frame';
  if (frame.length > 0 && frame[0] === DELTA_TAG) {
    const least = DELTA_HEADER_BYTES + 1 + TRAILER_BYTES;
    if (frame.length < least) {
      fail(what, `truncated (${frame.length} bytes, a delta frame has at least ${least})`);
    }
    checkCrc(frame);
    return {
      type: 'delta', frameNumber: frame[1] | (frame[2] << 8),
      bodyStart: DELTA_HEADER_BYTES, bodyEnd: frame.length - TRAILER_BYTES,
    };
  }
  if (frame.length > 0 && frame[0] >= 0xd0 && frame[0] < 0xe0) {
    fail(what, `a delta frame of version ${frame[0] - 0xd0} is not supported (this decoder reads ${VERSION})`);
  }
  if (frame.length < HEADER_BYTES + TRAILER_BYTES) {
    fail(what, `truncated (${frame.length} bytes, a frame has at least ${HEADER_BYTES + TRAILER_BYTES})`);
  }
  if (frame[0] !== 0x54 || frame[1] !== 0x49 || frame[2] !== 0x53 || frame[3] !== 0x4b) {
    fail(what, 'bad magic (not a tiskel frame)');
  }
  if (frame[4] !== VERSION) fail(what, `version ${frame[4]} is not supported (this decoder reads ${VERSION})`);
  const type = frame[5];
  if (type !== 0 && type !== 2) {
    fail(what, `unknown frame type ${type}${type === 1 ? ' (delta frames have their own header)' : ''}`);
  }
  const view = new DataView(frame.buffer, frame.byteOffset, frame.byteLength);
  const flags = view.getUint16(6, true);
  if (flags !== 0) fail(what, `unknown flags ${flags}`);
  const frameNumber = view.getUint32(8, true);
  const body = view.getUint32(12, true);
  const actual = frame.length - HEADER_BYTES - TRAILER_BYTES;
  if (body !== actual) {
    fail(what, `the header says ${body} body bytes, the frame has ${actual} (truncated or joined frames)`);
  }
  checkCrc(frame);
  return {
    type: type === 0 ? 'key' : 'config', frameNumber,
    bodyStart: HEADER_BYTES, bodyEnd: frame.length - TRAILER_BYTES,
  };
}

// ---------------------------------------------------------------------------------------------
// Grids and atlas

// Link l's cylinder frame: origin, axis, e1, e2 (float32 values, as the C++ holds them).
function linkFrame(link) {
  const f = Math.fround;
  const d = [link.tip[0] - link.joint[0], link.tip[1] - link.joint[1], link.tip[2] - link.joint[2]];
  const n = Math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  const axis = d.map((v) => f(v / n));
  let best = 0;
  for (let k = 1; k < 3; k++) if (Math.abs(axis[k]) < Math.abs(axis[best])) best = k;
  const e = [0, 0, 0];
  e[best] = 1;
  const dot = f(axis[best]);
  let e1 = e.map((v, k) => f(v - f(dot * axis[k])));
  const m = Math.sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
  e1 = e1.map((v) => f(v / m));
  const e2 = [
    f(axis[1] * e1[2] - axis[2] * e1[1]),
    f(axis[2] * e1[0] - axis[0] * e1[2]),
    f(axis[0] * e1[1] - axis[1] * e1[0]),
  ];
  return { origin: link.joint.slice(), axis, e1, e2 };
}

// Boxes of the grids (sizes [w, h]; 0 x 0 for none) in shelves, tallest first.
function packAtlas(sizes) {
  const boxes = sizes.map(() => ({ x: 0, y: 0, width: 0, height: 0 }));
  const order = [];
  let area = 0, widest = 0;
  sizes.forEach(([w, h], i) => {
    if (w <= 0 || h <= 0) return;
    order.push(i);
    area += roundUp(w, ALIGN) * roundUp(h, ALIGN);
    widest = Math.max(widest, roundUp(w, ALIGN));
  });
  if (order.length === 0) return { width: 0, height: 0, boxes };
  order.sort((p, q) => sizes[q][1] - sizes[p][1]);  // stable: equal heights keep link order
  const width = Math.max(widest, roundUp(Math.ceil(Math.sqrt(area)), ALIGN));
  let x = 0, y = 0, shelf = 0;
  for (const i of order) {
    const w = roundUp(sizes[i][0], ALIGN), h = roundUp(sizes[i][1], ALIGN);
    if (x + w > width) {
      y += shelf;
      x = 0;
      shelf = 0;
    }
    boxes[i] = { x, y, width: sizes[i][0], height: sizes[i][1] };
    x += w;
    shelf = Math.max(shelf, h);
  }
  return { width, height: y + shelf, boxes };
}

function scaledSide(side, level) {
  if (side <= 0) return 0;
  const f = Math.sqrt(Math.min(Math.max(level, 1), 100) / 100);
  return Math.min(Math.max(lround(side * f), 1), side);
}

// The coarse cells of residual level `level`: per link its fine column / row -> coarse maps,
// its first block, the coarse atlas, and per block whether the model has a cell in it.
function makeLevelMap(m, level) {
  const n = m.shapes.length;
  const sizes = [], cols = [], rows = [], blockStart = new Array(n).fill(0), blockWidth = new Array(n).fill(0);
  let blocks = 0;
  for (let l = 0; l < n; l++) {
    const g = m.shapes[l];
    blockStart[l] = blocks;
    if (g.width === 0) {
      sizes.push([0, 0]);
      cols.push(null);
      rows.push(null);
      continue;
    }
    const w = scaledSide(g.width, level), h = scaledSide(g.height, level);
    sizes.push([w, h]);
    blockWidth[l] = w;
    blocks += w * h;
    const c = new Int32Array(g.width), r = new Int32Array(g.height);
    for (let i = 0; i < g.width; i++) c[i] = Math.floor((i * w) / g.width);
    for (let j = 0; j < g.height; j++) r[j] = Math.floor((j * h) / g.height);
    cols.push(c);
    rows.push(r);
  }
  const atlas = packAtlas(sizes);
  const modelAny = new Uint8Array(blocks);
  for (let l = 0; l < n; l++) {
    const g = m.shapes[l], b = m.atlas.boxes[l];
    for (let j = 0; j < g.height; j++) {
      const row = (b.y + j) * m.atlas.width + b.x;
      const blockRow = blockStart[l] + rows[l][j] * blockWidth[l];
      for (let i = 0; i < g.width; i++) modelAny[blockRow + cols[l][i]] |= m.occupied[row + i];
    }
  }
  return { level, atlas, cols, rows, blockStart, blockWidth, blocks, modelAny };
}

// ---------------------------------------------------------------------------------------------
// The decoder

export class SkelDecoder {
  constructor(options = {}) {
    const upsample = options.upsample ?? 1;
    if (!Number.isInteger(upsample) || upsample < 1 || upsample > 4) {
      throw new Error(`SkelDecoder: upsample ${upsample} is not in 1..4`);
    }
    this.upsample = upsample;
    this.blendLimit = Math.fround(options.blendLimit ?? 0.02);
    this.model = null;
    this.chainOk = false;
    this.lastFrame = 0;
    this.poses = new PoseCoder();
    this.jpeg = new JpegDecoder();
    this.positions = new Float32Array(0);
    this.colors = new Uint8Array(0);
  }

  // Forgets the model (a new stream).
  reset() {
    this.model = null;
    this.chainOk = false;
  }

  decode(frame) {
    if (!(frame instanceof Uint8Array)) frame = new Uint8Array(frame);
    const header = parseFrameHeader(frame);
    const what = `tiskel frame ${header.frameNumber}`;
    if (header.type === 'config') {
      const r = new ByteReader(frame, `tiskel config frame ${header.frameNumber}`, header.bodyStart, header.bodyEnd);
      const skeleton = readSkeleton(r);
      if (r.remaining() !== 0) r.fail(`${r.remaining()} bytes left after the skeleton`);
      return this.empty('config', header.frameNumber, skeleton);
    }
    if (header.type === 'delta' &&
        (!this.model || !this.chainOk || header.frameNumber !== ((this.lastFrame + 1) & 0xffff))) {
      return this.empty('need-key-frame', header.frameNumber, this.model ? this.model.skeleton : null);
    }
    const number = header.type === 'delta' ? (this.lastFrame + 1) >>> 0 : header.frameNumber;
    const r = new ByteReader(frame, what, header.bodyStart, header.bodyEnd);
    let out;
    try {
      out = header.type === 'delta' ? this.decodeDelta(r) : this.decodeKey(r, number);
    } catch (e) {
      this.chainOk = false;
      throw e;
    }
    this.lastFrame = number;
    this.chainOk = true;
    out.frameNumber = number;
    return out;
  }

  empty(status, frameNumber, skeleton) {
    return {
      status, key: false, frameNumber, residualLevel: 0, skeleton,
      positions: new Float32Array(0), colors: new Uint8Array(0), joints: new Float32Array(0),
      links: skeleton ? skeleton.links.map((l) => l.name) : [],
    };
  }

  decodeKey(r, frameNumber) {
    const skeleton = readSkeleton(r);
    const links = skeleton.links.length;
    const pose = readPose(r, links);
    const tolerance = r.u8('pose tolerance');
    if (tolerance < 1) r.fail('the pose tolerance is 0');
    const shapes = [], radiusBase = [], sizes = [];
    for (let l = 0; l < links; l++) {
      const g = {
        width: r.u16('grid width'), height: r.u16('grid height'),
        hMin: r.f32('grid h_min'), hMax: r.f32('grid h_max'),
      };
      if ((g.width === 0) !== (g.height === 0) || g.width > MAX_GRID_SIDE || g.height > MAX_GRID_SIDE ||
          !(Math.abs(g.hMin) <= MAX_COORDINATE) || !(Math.abs(g.hMax) <= MAX_COORDINATE) || g.hMax < g.hMin) {
        r.fail(`link ${l} has an invalid grid (${g.width}x${g.height})`);
      }
      radiusBase.push(r.u16('radius base'));
      shapes.push(g);
      sizes.push([g.width, g.height]);
    }
    const step = r.u8('model radius step');
    if (step < 1) r.fail('the model radius step is 0');
    let cells = 0;
    for (const g of shapes) cells += g.width * g.height;
    if (cells > MAX_GRID_CELLS) {
      r.fail(`the link grids have ${cells} cells, more than the ${MAX_GRID_CELLS} a frame may hold`);
    }
    const atlas = packAtlas(sizes);
    const pixels = atlas.width * atlas.height;
    if (pixels > MAX_ATLAS_PIXELS) {
      r.fail(`the link grids need an atlas of ${atlas.width}x${atlas.height} pixels, more than allowed`);
    }
    const m = {
      skeleton, keyFrame: frameNumber, frames: skeleton.links.map(linkFrame), shapes, atlas, radiusBase,
      occupied: new Uint8Array(pixels), stateRadius: new Uint16Array(pixels),
      stateColour: new Uint8Array(3 * pixels).fill(RESIDUAL_ZERO), on: null,
      blocksLevel: 0, blocks: null, levels: new Map(), dirs: [],
    };
    if (pixels > 0) {
      let bits;
      try {
        bits = inflateExactly(r.block('model occupancy'), (pixels + 7) >> 3, 'the model occupancy');
      } catch (e) {
        r.fail(e.message);
      }
      const codes = new Uint8Array(pixels);
      const radiusJpeg = r.block('model radius'), colourJpeg = r.block('model colour');
      try {
        this.jpeg.decode(radiusJpeg, atlas.width, atlas.height, 1, codes);
        this.jpeg.decode(colourJpeg, atlas.width, atlas.height, 3, m.stateColour);
      } catch (e) {
        r.fail(`model maps: ${e.message}`);
      }
      if (r.remaining() !== 0) r.fail(`${r.remaining()} bytes left after the key frame`);
      // Only grid cells are cells: a bit set in the padding is no surface.
      for (let l = 0; l < links; l++) {
        const g = shapes[l], b = atlas.boxes[l], base = radiusBase[l];
        for (let j = 0; j < g.height; j++) {
          const row = (b.y + j) * atlas.width + b.x;
          for (let i = 0; i < g.width; i++) {
            const k = row + i;
            m.occupied[k] = (bits[k >> 3] >> (k & 7)) & 1;
            const v = base + (codes[k] - RESIDUAL_ZERO) * step;
            m.stateRadius[k] = v < 1 ? 1 : v > 65535 ? 65535 : v;
          }
        }
      }
    } else if (r.remaining() !== 0) {
      r.fail(`${r.remaining()} bytes left after the key frame`);
    }
    m.on = m.occupied.slice();
    this.model = m;
    this.poses.reset(skeleton, pose, tolerance);
    const out = this.reconstruct(dequantisePose(pose));
    out.key = true;
    out.residualLevel = 0;
    return out;
  }

  level(m, level) {
    let map = m.levels.get(level);
    if (!map) {
      map = makeLevelMap(m, level);
      m.levels.set(level, map);
    }
    return map;
  }

  decodeDelta(r) {
    const m = this.model;
    const level = r.u8('residual level');
    if (level > 100) r.fail(`residual level ${level} is not in 0..100`);
    const section = level === 0 ? r.bytesOf(r.remaining(), 'pose') : r.bytesOf(r.varint('pose size'), 'pose');
    const pose = this.poses.decode(section, (message) => r.fail(message));
    const pixels = m.atlas.width * m.atlas.height;
    let om = null, lm = null, now = null, stepUnits = 0, radius = null, colour = null;
    if (level > 0 && pixels > 0) {
      const occupancyLevel = r.u8('occupancy level');
      stepUnits = r.u8('depth step');
      if (occupancyLevel < 1 || occupancyLevel > level || stepUnits < 1) {
        r.fail(`occupancy level ${occupancyLevel} or depth step ${stepUnits} is out of range`);
      }
      om = this.level(m, occupancyLevel);
      let bits;
      try {
        bits = inflateExactly(r.block('occupancy'), (om.blocks + 7) >> 3, 'the occupancy mask');
      } catch (e) {
        r.fail(e.message);
      }
      now = (m.blocksLevel === om.level ? m.blocks : om.modelAny).slice();
      for (let b = 0; b < om.blocks; b++) now[b] ^= (bits[b >> 3] >> (b & 7)) & 1;
      lm = this.level(m, level);
      const lp = lm.atlas.width * lm.atlas.height;
      radius = new Uint8Array(lp);
      colour = new Uint8Array(3 * lp);
      const radiusPng = r.block('radius residual'), colourJpeg = r.block('colour residual');
      try {
        decodePngGray8(radiusPng, lm.atlas.width, lm.atlas.height, radius);
        this.jpeg.decode(colourJpeg, lm.atlas.width, lm.atlas.height, 3, colour);
      } catch (e) {
        r.fail(`residual maps: ${e.message}`);
      }
    }
    if (r.remaining() !== 0) r.fail(`${r.remaining()} bytes left after the delta frame`);
    // Everything read and checked: now the state moves.
    if (lm) {
      this.applyOccupancy(m, om, now);
      this.applyResiduals(m, lm, radius, colour, stepUnits);
    }
    const out = this.reconstruct(pose);
    out.key = false;
    out.residualLevel = level;
    return out;
  }

  applyOccupancy(m, om, now) {
    const aw = m.atlas.width;
    for (let l = 0; l < m.shapes.length; l++) {
      const g = m.shapes[l], b = m.atlas.boxes[l];
      if (g.width === 0) continue;
      const cols = om.cols[l];
      for (let j = 0; j < g.height; j++) {
        const blockRow = om.blockStart[l] + om.rows[l][j] * om.blockWidth[l];
        const row = (b.y + j) * aw + b.x;
        for (let i = 0; i < g.width; i++) {
          const bk = blockRow + cols[i], k = row + i;
          m.on[k] = now[bk] & (m.occupied[k] | (om.modelAny[bk] ^ 1));
        }
      }
    }
    m.blocks = now;
    m.blocksLevel = om.level;
  }

  applyResiduals(m, lm, radius, colour, stepUnits) {
    const aw = m.atlas.width, pixels = m.atlas.width * m.atlas.height;
    const lw = lm.atlas.width, lp = lm.atlas.width * lm.atlas.height;
    const sr = m.stateRadius, sc = m.stateColour;
    for (let l = 0; l < m.shapes.length; l++) {
      const g = m.shapes[l], b = m.atlas.boxes[l], cb = lm.atlas.boxes[l];
      if (g.width === 0) continue;
      const cols = lm.cols[l], rows = lm.rows[l];
      for (let j = 0; j < g.height; j++) {
        const coarseRow = (cb.y + rows[j]) * lw + cb.x;
        const row = (b.y + j) * aw + b.x;
        for (let i = 0; i < g.width; i++) {
          const q = coarseRow + cols[i], k = row + i;
          const v = sr[k] + (radius[q] - RESIDUAL_ZERO) * stepUnits;
          sr[k] = v < 0 ? 0 : v > 65535 ? 65535 : v;
          for (let ch = 0; ch < 3; ch++) {
            const c = sc[ch * pixels + k] + colour[ch * lp + q] - RESIDUAL_ZERO;
            sc[ch * pixels + k] = c < 0 ? 0 : c > 255 ? 255 : c;
          }
        }
      }
    }
  }

  // The points of the shown cells, the links at `pose`.
  reconstruct(pose) {
    const m = this.model;
    const { transforms, joints } = forwardKinematics(m.skeleton, pose);
    const u = this.upsample, uu = u * u;
    const aw = m.atlas.width, pixels = aw * m.atlas.height;
    let shown = 0;
    for (let k = 0; k < pixels; k++) shown += m.on[k];
    const n = shown * uu;
    if (this.positions.length < 3 * n) {
      this.positions = new Float32Array(Math.ceil(3 * n * 1.25));
      this.colors = new Uint8Array(this.positions.length);
    }
    const xyz = this.positions, rgb = this.colors;
    if (u > 1) this.prepareBlend(m);
    let out = 0;
    for (let l = 0; l < m.shapes.length; l++) {
      const g = m.shapes[l];
      if (g.width === 0) continue;
      const f = m.frames[l], T = transforms[l], R = T.r;
      const rot = (v) => [
        Math.fround(R[0] * v[0] + R[1] * v[1] + R[2] * v[2]),
        Math.fround(R[3] * v[0] + R[4] * v[1] + R[5] * v[2]),
        Math.fround(R[6] * v[0] + R[7] * v[1] + R[8] * v[2]),
      ];
      const o = f.origin;
      const origin = [
        R[0] * o[0] + R[1] * o[1] + R[2] * o[2] + T.t[0],
        R[3] * o[0] + R[4] * o[1] + R[5] * o[2] + T.t[1],
        R[6] * o[0] + R[7] * o[1] + R[8] * o[2] + T.t[2],
      ];
      const axis = rot(f.axis), e1 = rot(f.e1), e2 = rot(f.e2);
      const subW = g.width * u;
      const dirs = this.directions(m, l, subW, e1, e2);
      const dh = Math.fround(Math.fround(g.hMax - g.hMin) / (g.height * u));
      const box = m.atlas.boxes[l];
      const link = { g, box, aw, pixels, origin, axis, dirs, dh, subW };
      out = u === 1 ? this.emitLink(m, link, out) : this.emitLinkUpsampled(m, link, out);
    }
    const jointArray = new Float32Array(3 * joints.length);
    joints.forEach((j, i) => jointArray.set(j, 3 * i));
    return {
      status: 'decoded', key: false, frameNumber: 0, residualLevel: 0, skeleton: m.skeleton,
      positions: xyz.subarray(0, 3 * out), colors: rgb.subarray(0, 3 * out), joints: jointArray,
      links: m.skeleton.links.map((x) => x.name),
    };
  }

  // Sub-column i's direction about the posed axis, per coordinate: dirs[c * subW + i].
  directions(m, l, subW, e1, e2) {
    let trig = m.dirs[l];
    if (!trig || trig.n !== subW) {
      trig = { n: subW, cos: new Float32Array(subW), sin: new Float32Array(subW), out: new Float64Array(3 * subW) };
      for (let i = 0; i < subW; i++) {
        const t = (2 * Math.PI * (i + 0.5)) / subW;
        trig.cos[i] = Math.cos(t);
        trig.sin[i] = Math.sin(t);
      }
      m.dirs[l] = trig;
    }
    const d = trig.out;
    for (let c = 0; c < 3; c++) {
      const a = e1[c], b = e2[c], base = c * subW;
      for (let i = 0; i < subW; i++) d[base + i] = Math.fround(trig.cos[i] * a + trig.sin[i] * b);
    }
    return d;
  }

  emitLink(m, link, out) {
    const { g, box, aw, pixels, origin, axis, dirs, dh } = link;
    const w = g.width;
    const xyz = this.positions, rgb = this.colors;
    const on = m.on, sr = m.stateRadius, sc = m.stateColour;
    for (let j = 0; j < g.height; j++) {
      const row = (box.y + j) * aw + box.x;
      const h = Math.fround(g.hMin + Math.fround((j + 0.5) * dh));
      const bx = origin[0] + h * axis[0], by = origin[1] + h * axis[1], bz = origin[2] + h * axis[2];
      for (let i = 0; i < w; i++) {
        const k = row + i;
        if (!on[k]) continue;
        const r = Math.fround(sr[k] * RADIUS_STEP_F);
        const p = 3 * out;
        xyz[p] = bx + r * dirs[i];
        xyz[p + 1] = by + r * dirs[w + i];
        xyz[p + 2] = bz + r * dirs[2 * w + i];
        rgb[p] = sc[k];
        rgb[p + 1] = sc[pixels + k];
        rgb[p + 2] = sc[2 * pixels + k];
        out++;
      }
    }
    return out;
  }

  // Per atlas pixel the frame's radius in metres where shown, HIDDEN elsewhere; and the
  // sub-cells' weights.
  prepareBlend(m) {
    const pixels = m.atlas.width * m.atlas.height;
    if (!this.radiusM || this.radiusM.length < pixels) this.radiusM = new Float32Array(pixels);
    const rm = this.radiusM, on = m.on, sr = m.stateRadius;
    for (let k = 0; k < pixels; k++) rm[k] = on[k] ? Math.fround(sr[k] * RADIUS_STEP_F) : HIDDEN;
    if (!this.sub || this.sub.u !== this.upsample) {
      const u = this.upsample, f = Math.fround;
      const cells = [];
      for (let b = 0; b < u; b++) {
        for (let a = 0; a < u; a++) {
          const ox = f(f((a + 0.5) / u) - 0.5), oy = f(f((b + 0.5) / u) - 0.5);
          const wx = Math.abs(ox), wy = Math.abs(oy);
          cells.push({
            a, b, dx: ox < 0 ? -1 : 1, dy: oy < 0 ? -1 : 1,
            w0: f(f(1 - wx) * f(1 - wy)), w1: f(wx * f(1 - wy)), w2: f(f(1 - wx) * wy), w3: f(wx * wy),
          });
        }
      }
      this.sub = { u, cells };
    }
  }

  emitLinkUpsampled(m, link, out) {
    const { g, box, aw, pixels, origin, axis, dirs, dh, subW } = link;
    const w = g.width, u = this.upsample;
    const xyz = this.positions, rgb = this.colors;
    const rm = this.radiusM, sc = m.stateColour, on = m.on;
    const blend = this.blendLimit;
    const cells = this.sub.cells;
    const f = Math.fround;
    const bases = [];
    for (let j = 0; j < g.height; j++) {
      const row = (box.y + j) * aw + box.x;
      const rowUp = j > 0 ? row - aw : -1, rowDown = j + 1 < g.height ? row + aw : -1;
      for (let b = 0; b < u; b++) {
        const h = f(g.hMin + f((j * u + b + 0.5) * dh));
        bases[b] = [origin[0] + h * axis[0], origin[1] + h * axis[1], origin[2] + h * axis[2]];
      }
      for (let i = 0; i < w; i++) {
        const k = row + i;
        if (!on[k]) continue;
        const r = rm[k];
        const cr = sc[k], cg = sc[pixels + k], cbl = sc[2 * pixels + k];
        for (const s of cells) {
          // The horizontal neighbour wraps round the seam; a row beyond the grid is hidden.
          const ii = s.dx < 0 ? (i === 0 ? w - 1 : i - 1) : (i === w - 1 ? 0 : i + 1);
          const vRow = s.dy < 0 ? rowUp : rowDown;
          const kh = row + ii;
          const r1 = rm[kh];
          const r2 = vRow < 0 ? HIDDEN : rm[vRow + i];
          const r3 = vRow < 0 ? HIDDEN : rm[vRow + ii];
          // A neighbour blends in when shown and within the blend limit; else the cell counts.
          const m1 = Math.abs(f(r1 - r)) <= blend;
          const m2 = Math.abs(f(r2 - r)) <= blend;
          const m3 = Math.abs(f(r3 - r)) <= blend;
          const rr = f(f(f(f(s.w0 * r) + f(s.w1 * (m1 ? r1 : r))) + f(s.w2 * (m2 ? r2 : r))) +
            f(s.w3 * (m3 ? r3 : r)));
          const kv = vRow + i, kd = vRow + ii;
          const p = 3 * out;
          const column = i * u + s.a;
          const base = bases[s.b];
          xyz[p] = base[0] + rr * dirs[column];
          xyz[p + 1] = base[1] + rr * dirs[subW + column];
          xyz[p + 2] = base[2] + rr * dirs[2 * subW + column];
          for (let ch = 0; ch < 3; ch++) {
            const plane = ch * pixels;
            const c0 = ch === 0 ? cr : ch === 1 ? cg : cbl;
            const c1 = m1 ? sc[plane + kh] : c0;
            const c2 = m2 ? sc[plane + kv] : c0;
            const c3 = m3 ? sc[plane + kd] : c0;
            rgb[p + ch] = Math.trunc(f(f(f(f(f(s.w0 * c0) + f(s.w1 * c1)) + f(s.w2 * c2)) + f(s.w3 * c3)) + 0.5));
          }
          out++;
        }
      }
    }
    return out;
  }
}
