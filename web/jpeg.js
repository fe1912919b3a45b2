// A baseline JPEG decoder that gives the samples libjpeg-turbo gives with its defaults, as the
// skeleton codec needs (docs/bitstream.md, "The state both ends keep": the colour state adds up
// decoded JPEG pixels, so both ends must decode alike):
//
// - baseline or extended sequential Huffman coding, 8-bit samples, 1 or 3 components, one or
//   more scans, restart intervals;
// - the accurate integer inverse DCT (libjpeg's "islow": Loeffler, Ligtenberg and Moschytz's
//   algorithm with 13-bit constants, two passes, results saturated to 0..255);
// - 4:2:0 chroma upsampled by the "fancy" triangle filter (3/4 of the nearer and 1/4 of the
//   farther sample in each direction, its biases of 8 and 7 alternating; edges replicated),
//   4:4:4 as it is;
// - YCbCr to RGB in 16-bit fixed point with libjpeg's rounded tables.
//
// JpegDecoder keeps its buffers from image to image (one object per stream). Output is planar:
// greyscale width * height bytes, RGB three planes of width * height bytes (R, G, B).

// Zig-zag position -> natural position, with 16 spare entries for a run past the end (as
// libjpeg does: a corrupt run lands on the last coefficient instead of out of bounds).
const NATURAL = new Int32Array([
  0, 1, 8, 16, 9, 2, 3, 10, 17, 24, 32, 25, 18, 11, 4, 5,
  12, 19, 26, 33, 40, 48, 41, 34, 27, 20, 13, 6, 7, 14, 21, 28,
  35, 42, 49, 56, 57, 50, 43, 36, 29, 22, 15, 23, 30, 37, 44, 51,
  58, 59, 52, 45, 38, 31, 39, 46, 53, 60, 61, 54, 47, 55, 62, 63,
  63, 63, 63, 63, 63, 63, 63, 63, 63, 63, 63, 63, 63, 63, 63, 63,
]);

// Saturation to a sample: CLAMP[v + 512] for v in -512 .. 1535.
const CLAMP = new Uint8Array(2048);
for (let i = 0; i < 2048; i++) CLAMP[i] = Math.min(255, Math.max(0, i - 512));

// YCbCr -> RGB tables (16 fractional bits).
const SCALE = 16;
const HALF = 1 << (SCALE - 1);
const fix = (x) => Math.floor(x * (1 << SCALE) + 0.5);
const CR_R = new Int32Array(256), CB_B = new Int32Array(256);
const CR_G = new Int32Array(256), CB_G = new Int32Array(256);
for (let i = 0; i < 256; i++) {
  const x = i - 128;
  CR_R[i] = (fix(1.402) * x + HALF) >> SCALE;
  CB_B[i] = (fix(1.772) * x + HALF) >> SCALE;
  CR_G[i] = -fix(0.71414) * x;
  CB_G[i] = -fix(0.34414) * x + HALF;
}

// Canonical Huffman table: a 9-bit look-up of (length << 8 | symbol) for short codes, and
// libjpeg's maxcode / valoffset for the longer ones.
const LOOKAHEAD = 9;
function buildHuffman(counts, symbols) {
  const fast = new Uint16Array(1 << LOOKAHEAD);
  const maxcode = new Int32Array(18).fill(-1);
  const valoffset = new Int32Array(18);
  let code = 0, k = 0;
  for (let len = 1; len <= 16; len++) {
    valoffset[len] = k - code;
    for (let i = 0; i < counts[len - 1]; i++, k++, code++) {
      if (len <= LOOKAHEAD) {
        const shift = LOOKAHEAD - len;
        const base = code << shift;
        for (let j = 0; j < 1 << shift; j++) fast[base + j] = (len << 8) | symbols[k];
      }
    }
    if (code > 1 << len) throw new Error('jpeg: cannot decode: bad Huffman table');
    maxcode[len] = counts[len - 1] ? code - 1 : -1;
    code <<= 1;
  }
  maxcode[17] = 0x7fffffff;  // ends the search of a bad code
  return { fast, maxcode, valoffset, symbols };
}

function u16be(b, at) {
  return (b[at] << 8) | b[at + 1];
}

export class JpegDecoder {
  constructor() {
    this.coef = new Int32Array(64);
    this.ws = new Int32Array(64);
    this.planes = [];
    this.rowsum = [new Int32Array(0), new Int32Array(0)];
  }

  // Decodes `jpeg` (a whole JPEG file) into `out`: `channels` 1 (greyscale: a one-component
  // image) or 3 (RGB planes). The image must be width x height. Throws an Error "jpeg: ...".
  decode(jpeg, width, height, channels, out) {
    if (jpeg.length < 4 || jpeg[0] !== 0xff || jpeg[1] !== 0xd8) {
      throw new Error('jpeg: not a JPEG image');
    }
    this.data = jpeg;
    this.qt = [null, null, null, null];
    this.dc = [null, null, null, null];
    this.ac = [null, null, null, null];
    this.frame = null;
    this.restart = 0;
    let pos = 2;
    let done = false;
    while (!done) {
      if (pos + 2 > jpeg.length) throw new Error('jpeg: cannot decode: truncated (no end marker)');
      if (jpeg[pos] !== 0xff) throw new Error('jpeg: cannot decode: corrupt data before a marker');
      const marker = jpeg[pos + 1];
      if (marker === 0xff) {
        pos++;
        continue;
      }
      pos += 2;
      if (marker === 0xd9) break;
      if ((marker >= 0xd0 && marker <= 0xd8) || marker === 0x01) {
        throw new Error(`jpeg: cannot decode: an unexpected marker 0x${marker.toString(16)}`);
      }
      if (pos + 2 > jpeg.length) throw new Error('jpeg: cannot decode: truncated');
      const length = u16be(jpeg, pos);
      if (length < 2 || pos + length > jpeg.length) throw new Error('jpeg: cannot decode: truncated');
      const seg = jpeg.subarray(pos + 2, pos + length);
      pos += length;
      switch (marker) {
        case 0xdb:
          this.readQuantTables(seg);
          break;
        case 0xc4:
          this.readHuffmanTables(seg);
          break;
        case 0xc0:
        case 0xc1:
          this.readFrame(seg, width, height, channels);
          break;
        case 0xdd:
          if (seg.length !== 2) throw new Error('jpeg: cannot decode: bad DRI');
          this.restart = u16be(seg, 0);
          break;
        case 0xda:
          pos = this.readScan(seg, pos);
          break;
        default:
          if ((marker >= 0xc2 && marker <= 0xcf && marker !== 0xc4 && marker !== 0xc8 &&
               marker !== 0xcc)) {
            throw new Error('jpeg: cannot decode: only baseline (sequential Huffman) JPEG is read');
          }
          // APPn, COM and others: skipped.
      }
    }
    if (!this.frame) throw new Error('jpeg: cannot decode: no image');
    for (const c of this.frame.components) {
      if (!c.scanned) throw new Error('jpeg: cannot decode: a component has no scan');
    }
    this.output(out);
  }

  readQuantTables(seg) {
    let p = 0;
    while (p < seg.length) {
      const pq = seg[p] >> 4, tq = seg[p] & 15;
      p++;
      if (tq > 3 || pq > 1 || p + 64 * (pq + 1) > seg.length) {
        throw new Error('jpeg: cannot decode: bad quantisation table');
      }
      const q = new Int32Array(64);
      for (let k = 0; k < 64; k++) {
        q[NATURAL[k]] = pq ? u16be(seg, p + 2 * k) : seg[p + k];
      }
      p += 64 * (pq + 1);
      this.qt[tq] = q;
    }
  }

  readHuffmanTables(seg) {
    let p = 0;
    while (p < seg.length) {
      if (p + 17 > seg.length) throw new Error('jpeg: cannot decode: bad Huffman table');
      const tc = seg[p] >> 4, th = seg[p] & 15;
      const counts = seg.subarray(p + 1, p + 17);
      let n = 0;
      for (const c of counts) n += c;
      p += 17;
      if (tc > 1 || th > 3 || n > 256 || p + n > seg.length) {
        throw new Error('jpeg: cannot decode: bad Huffman table');
      }
      const table = buildHuffman(counts, seg.slice(p, p + n));
      p += n;
      (tc ? this.ac : this.dc)[th] = table;
    }
  }

  readFrame(seg, width, height, channels) {
    if (this.frame) throw new Error('jpeg: cannot decode: two frames');
    if (seg.length < 6 || seg[0] !== 8) throw new Error('jpeg: cannot decode: not 8-bit samples');
    const h = u16be(seg, 1), w = u16be(seg, 3), n = seg[5];
    if (seg.length !== 6 + 3 * n) throw new Error('jpeg: cannot decode: bad frame header');
    if (w !== width || h !== height) {
      throw new Error(`jpeg: the image is ${w}x${h}; expected ${width}x${height}`);
    }
    if (channels === 1 && n !== 1) {
      throw new Error('jpeg: a colour image where a greyscale one was expected');
    }
    if (channels === 3 && n !== 3) {
      throw new Error(`jpeg: ${n} components where a colour image was expected`);
    }
    const components = [];
    let hmax = 1, vmax = 1;
    for (let i = 0; i < n; i++) {
      const hs = seg[7 + 3 * i] >> 4, vs = seg[7 + 3 * i] & 15, tq = seg[8 + 3 * i];
      if (hs < 1 || hs > 4 || vs < 1 || vs > 4 || tq > 3) {
        throw new Error('jpeg: cannot decode: bad component');
      }
      hmax = Math.max(hmax, hs);
      vmax = Math.max(vmax, vs);
      components.push({ id: seg[6 + 3 * i], h: hs, v: vs, tq, scanned: false });
    }
    const mcusX = Math.ceil(w / (8 * hmax)), mcusY = Math.ceil(h / (8 * vmax));
    components.forEach((c, i) => {
      c.width = Math.ceil((w * c.h) / hmax);  // downsampled size
      c.height = Math.ceil((h * c.v) / vmax);
      c.blocksX = Math.ceil(c.width / 8);
      c.blocksY = Math.ceil(c.height / 8);
      c.stride = mcusX * c.h * 8;
      c.rows = mcusY * c.v * 8;
      const size = c.stride * c.rows;
      if (!this.planes[i] || this.planes[i].length < size) this.planes[i] = new Uint8Array(size);
      c.plane = this.planes[i];
      c.pred = 0;
    });
    if (n === 3) {
      const [y, cb, cr] = components;
      const s444 = y.h === 1 && y.v === 1;
      const s420 = y.h === 2 && y.v === 2;
      const chroma = cb.h === 1 && cb.v === 1 && cr.h === 1 && cr.v === 1;
      if (!chroma || !(s444 || s420)) {
        throw new Error('jpeg: cannot decode: only 4:2:0 and 4:4:4 colour images are read');
      }
    }
    this.frame = { width: w, height: h, components, hmax, vmax, mcusX, mcusY };
  }

  // The scan whose header is `seg` and whose entropy-coded data starts at `pos`; returns the
  // position of the marker after it.
  readScan(seg, pos) {
    const f = this.frame;
    if (!f) throw new Error('jpeg: cannot decode: a scan before the frame header');
    const ns = seg[0];
    if (ns < 1 || ns > f.components.length || seg.length !== 4 + 2 * ns) {
      throw new Error('jpeg: cannot decode: bad scan header');
    }
    const comps = [];
    for (let i = 0; i < ns; i++) {
      const c = f.components.find((x) => x.id === seg[1 + 2 * i]);
      if (!c || comps.includes(c)) throw new Error('jpeg: cannot decode: bad scan component');
      c.dcTable = this.dc[seg[2 + 2 * i] >> 4];
      c.acTable = this.ac[seg[2 + 2 * i] & 15];
      c.quant = this.qt[c.tq];
      if (!c.dcTable || !c.acTable || !c.quant) {
        throw new Error('jpeg: cannot decode: a table the scan needs is missing');
      }
      c.pred = 0;
      c.scanned = true;
      comps.push(c);
    }
    const ss = seg[1 + 2 * ns], se = seg[2 + 2 * ns], a = seg[3 + 2 * ns];
    if (ss !== 0 || se !== 63 || a !== 0) throw new Error('jpeg: cannot decode: not a sequential scan');
    // The bit reader's state.
    this.pos = pos;
    this.bits = 0;
    this.count = 0;
    this.zeros = 0;  // bytes of zeros fed at a marker
    let units, perRow;
    if (ns === 1) {
      units = comps[0].blocksX * comps[0].blocksY;
      perRow = comps[0].blocksX;
    } else {
      units = f.mcusX * f.mcusY;
      perRow = f.mcusX;
    }
    let sinceRestart = 0;
    let nextRst = 0;
    for (let u = 0; u < units; u++) {
      if (this.restart && sinceRestart === this.restart) {
        this.readRestart(nextRst);
        nextRst = (nextRst + 1) & 7;
        sinceRestart = 0;
        for (const c of comps) c.pred = 0;
      }
      const ux = u % perRow, uy = (u - ux) / perRow;
      if (ns === 1) {
        const c = comps[0];
        this.decodeBlock(c, c.plane, uy * 8 * c.stride + ux * 8, c.stride);
      } else {
        for (const c of comps) {
          for (let by = 0; by < c.v; by++) {
            for (let bx = 0; bx < c.h; bx++) {
              const row = (uy * c.v + by) * 8, col = (ux * c.h + bx) * 8;
              this.decodeBlock(c, c.plane, row * c.stride + col, c.stride);
            }
          }
        }
      }
      sinceRestart++;
    }
    if (this.zeros * 8 - this.count > 0) {
      throw new Error('jpeg: cannot decode: premature end of data segment');
    }
    // Past the scan's last byte: the marker that follows.
    let p = this.pos;
    while (p < this.data.length && this.data[p] !== 0xff) p++;
    if (p !== this.pos) throw new Error('jpeg: cannot decode: corrupt data after a scan');
    return p;
  }

  readRestart(n) {
    if (this.zeros * 8 - this.count > 0) {
      throw new Error('jpeg: cannot decode: premature end of data segment');
    }
    const d = this.data;
    let p = this.pos;
    if (p + 1 >= d.length || d[p] !== 0xff || d[p + 1] !== 0xd0 + n) {
      throw new Error('jpeg: cannot decode: a restart marker is missing');
    }
    this.pos = p + 2;
    this.bits = 0;
    this.count = 0;
    this.zeros = 0;
  }

  // Tops the bit buffer up to at least 25 bits; past the data or at a marker, with zeros.
  fill() {
    const d = this.data;
    while (this.count <= 24) {
      let byte = 0;
      const p = this.pos;
      if (this.zeros === 0 && p < d.length) {
        byte = d[p];
        if (byte === 0xff) {
          const next = p + 1 < d.length ? d[p + 1] : 0xd9;
          if (next === 0) {
            this.pos = p + 2;
          } else {
            byte = 0;
            this.zeros++;
          }
        } else {
          this.pos = p + 1;
        }
      } else {
        this.zeros++;
      }
      this.bits = (this.bits << 8) | byte;
      this.count += 8;
    }
  }

  huffman(t) {
    if (this.count < 16) this.fill();
    const look = (this.bits >>> (this.count - LOOKAHEAD)) & ((1 << LOOKAHEAD) - 1);
    const e = t.fast[look];
    if (e) {
      this.count -= e >> 8;
      return e & 255;
    }
    let len = LOOKAHEAD + 1;
    let code = (this.bits >>> (this.count - len)) & ((1 << len) - 1);
    while (code > t.maxcode[len]) {
      len++;
      if (len > 16) throw new Error('jpeg: cannot decode: corrupt data (a bad Huffman code)');
      code = (this.bits >>> (this.count - len)) & ((1 << len) - 1);
    }
    this.count -= len;
    return t.symbols[code + t.valoffset[len]];
  }

  // s bits as a signed value (JPEG's EXTEND).
  receive(s) {
    if (this.count < s) this.fill();
    this.count -= s;
    const v = (this.bits >>> this.count) & ((1 << s) - 1);
    return v < 1 << (s - 1) ? v - (1 << s) + 1 : v;
  }

  decodeBlock(c, plane, at, stride) {
    const coef = this.coef;
    const q = c.quant;
    coef.fill(0);
    const s0 = this.huffman(c.dcTable);
    if (s0) {
      if (s0 > 11) throw new Error('jpeg: cannot decode: corrupt data (a bad DC difference)');
      c.pred += this.receive(s0);
    }
    coef[0] = c.pred * q[0];
    let acs = false;
    const ac = c.acTable;
    for (let k = 1; k < 64; k++) {
      const rs = this.huffman(ac);
      const r = rs >> 4, s = rs & 15;
      if (s) {
        k += r;
        const z = NATURAL[k];
        coef[z] = this.receive(s) * q[z];
        acs = true;
      } else if (r === 15) {
        k += 15;
      } else {
        break;
      }
    }
    if (!acs) {
      const v = CLAMP[((coef[0] * 4 + 16) >> 5) + 640];
      for (let y = 0; y < 8; y++) plane.fill(v, at + y * stride, at + y * stride + 8);
      return;
    }
    idct(coef, this.ws, plane, at, stride);
  }

  output(out) {
    const f = this.frame;
    const w = f.width, h = f.height;
    const comps = f.components;
    if (comps.length === 1) {
      const c = comps[0];
      for (let y = 0; y < h; y++) out.set(c.plane.subarray(y * c.stride, y * c.stride + w), y * w);
      return;
    }
    const [cy, cb, cr] = comps;
    const pixels = w * h;
    if (cy.h === 1) {
      for (let y = 0; y < h; y++) {
        convertRow(cy.plane, y * cy.stride, cb.plane, cr.plane, y * cb.stride, w, out, y * w, pixels);
      }
      return;
    }
    // 4:2:0: each output row from its nearer and farther chroma rows, then across.
    const cw = cb.width, ch = cb.height;
    if (!this.upCb || this.upCb.length < 2 * cw) {
      this.upCb = new Uint8Array(2 * cw);
      this.upCr = new Uint8Array(2 * cw);
    }
    for (let y = 0; y < h; y++) {
      const near = y >> 1;
      const far = y & 1 ? Math.min(near + 1, ch - 1) : Math.max(near - 1, 0);
      upsampleRow(cb.plane, near * cb.stride, far * cb.stride, cw, this.upCb);
      upsampleRow(cr.plane, near * cr.stride, far * cr.stride, cw, this.upCr);
      convertRow(cy.plane, y * cy.stride, this.upCb, this.upCr, 0, w, out, y * w, pixels);
    }
  }
}

// One row of h2v2 "fancy" upsampling: 2 * cw samples from the nearer row (weight 3) and the
// farther (weight 1), then across (3 : 1, biases 8 and 7).
function upsampleRow(plane, near, far, cw, out) {
  if (cw <= 2) {
    // libjpeg's plain replication for images this narrow.
    for (let x = 0; x < cw; x++) out[2 * x] = out[2 * x + 1] = plane[near + x];
    return;
  }
  let last = plane[near] * 3 + plane[far];
  let now = last;
  let next = plane[near + 1] * 3 + plane[far + 1];
  out[0] = (now * 4 + 8) >> 4;
  out[1] = (now * 3 + next + 7) >> 4;
  for (let x = 1; x < cw - 1; x++) {
    last = now;
    now = next;
    next = plane[near + x + 1] * 3 + plane[far + x + 1];
    out[2 * x] = (now * 3 + last + 8) >> 4;
    out[2 * x + 1] = (now * 3 + next + 7) >> 4;
  }
  out[2 * cw - 2] = (next * 3 + now + 8) >> 4;
  out[2 * cw - 1] = (next * 4 + 7) >> 4;
}

function convertRow(yp, ya, cbp, crp, ca, w, out, oa, pixels) {
  for (let x = 0; x < w; x++) {
    const y = yp[ya + x] + 512, cb = cbp[ca + x], cr = crp[ca + x];
    out[oa + x] = CLAMP[y + CR_R[cr]];
    out[pixels + oa + x] = CLAMP[y + ((CB_G[cb] + CR_G[cr]) >> SCALE)];
    out[2 * pixels + oa + x] = CLAMP[y + CB_B[cb]];
  }
}

// The accurate integer inverse DCT of a dequantised block (natural order) into 8 x 8 samples.
const C0_298 = 2446, C0_390 = 3196, C0_541 = 4433, C0_765 = 6270, C0_899 = 7373;
const C1_175 = 9633, C1_501 = 12299, C1_847 = 15137, C1_961 = 16069, C2_053 = 16819;
const C2_562 = 20995, C3_072 = 25172;

function idct(c, ws, plane, at, stride) {
  // Columns, scaled up by 2^2.
  for (let i = 0; i < 8; i++) {
    const d1 = c[8 + i], d2 = c[16 + i], d3 = c[24 + i], d4 = c[32 + i];
    const d5 = c[40 + i], d6 = c[48 + i], d7 = c[56 + i];
    if ((d1 | d2 | d3 | d4 | d5 | d6 | d7) === 0) {
      const dc = c[i] * 4;
      for (let k = 0; k < 64; k += 8) ws[k + i] = dc;
      continue;
    }
    let z1 = (d2 + d6) * C0_541;
    let tmp2 = z1 - d6 * C1_847;
    let tmp3 = z1 + d2 * C0_765;
    let tmp0 = (c[i] + d4) * 8192;
    let tmp1 = (c[i] - d4) * 8192;
    const tmp10 = tmp0 + tmp3, tmp13 = tmp0 - tmp3;
    const tmp11 = tmp1 + tmp2, tmp12 = tmp1 - tmp2;
    let z4 = d5 + d1, z3 = d7 + d3, z2 = d5 + d3;
    z1 = d7 + d1;
    const z5 = (z3 + z4) * C1_175;
    tmp3 = d1 * C1_501;
    tmp2 = d3 * C3_072;
    tmp1 = d5 * C2_053;
    tmp0 = d7 * C0_298;
    z4 = z5 - z4 * C0_390;
    z3 = z5 - z3 * C1_961;
    z1 = -z1 * C0_899;
    z2 = -z2 * C2_562;
    tmp3 += z1 + z4;
    tmp2 += z2 + z3;
    tmp1 += z2 + z4;
    tmp0 += z1 + z3;
    ws[i] = (tmp10 + tmp3 + 1024) >> 11;
    ws[56 + i] = (tmp10 - tmp3 + 1024) >> 11;
    ws[8 + i] = (tmp11 + tmp2 + 1024) >> 11;
    ws[48 + i] = (tmp11 - tmp2 + 1024) >> 11;
    ws[16 + i] = (tmp12 + tmp1 + 1024) >> 11;
    ws[40 + i] = (tmp12 - tmp1 + 1024) >> 11;
    ws[24 + i] = (tmp13 + tmp0 + 1024) >> 11;
    ws[32 + i] = (tmp13 - tmp0 + 1024) >> 11;
  }
  // Rows, descaled by 2^(13 + 2 + 3), centred and saturated.
  const R = 131072 + 640 * 262144;  // rounding, and the +128 and CLAMP's +512 before the shift
  for (let k = 0; k < 64; k += 8) {
    const o = at + (k >> 3) * stride;
    const w0 = ws[k], w1 = ws[k + 1], w2 = ws[k + 2], w3 = ws[k + 3];
    const w4 = ws[k + 4], w5 = ws[k + 5], w6 = ws[k + 6], w7 = ws[k + 7];
    if ((w1 | w2 | w3 | w4 | w5 | w6 | w7) === 0) {
      const v = CLAMP[((w0 + 16) >> 5) + 640];
      plane.fill(v, o, o + 8);
      continue;
    }
    let z1 = (w2 + w6) * C0_541;
    let tmp2 = z1 - w6 * C1_847;
    let tmp3 = z1 + w2 * C0_765;
    let tmp0 = (w0 + w4) * 8192;
    let tmp1 = (w0 - w4) * 8192;
    const tmp10 = tmp0 + tmp3 + R, tmp13 = tmp0 - tmp3 + R;
    const tmp11 = tmp1 + tmp2 + R, tmp12 = tmp1 - tmp2 + R;
    let z4 = w5 + w1, z3 = w7 + w3, z2 = w5 + w3;
    z1 = w7 + w1;
    const z5 = (z3 + z4) * C1_175;
    tmp3 = w1 * C1_501;
    tmp2 = w3 * C3_072;
    tmp1 = w5 * C2_053;
    tmp0 = w7 * C0_298;
    z4 = z5 - z4 * C0_390;
    z3 = z5 - z3 * C1_961;
    z1 = -z1 * C0_899;
    z2 = -z2 * C2_562;
    tmp3 += z1 + z4;
    tmp2 += z2 + z3;
    tmp1 += z2 + z4;
    tmp0 += z1 + z3;
    plane[o] = CLAMP[(tmp10 + tmp3) >> 18];
    plane[o + 7] = CLAMP[(tmp10 - tmp3) >> 18];
    plane[o + 1] = CLAMP[(tmp11 + tmp2) >> 18];
    plane[o + 6] = CLAMP[(tmp11 - tmp2) >> 18];
    plane[o + 2] = CLAMP[(tmp12 + tmp1) >> 18];
    plane[o + 5] = CLAMP[(tmp12 - tmp1) >> 18];
    plane[o + 3] = CLAMP[(tmp13 + tmp0) >> 18];
    plane[o + 4] = CLAMP[(tmp13 - tmp0) >> 18];
  }
}
