// A reader of the PNG images the skeleton codec sends (docs/bitstream.md: the delta frames'
// radius residuals): 8-bit greyscale, not interlaced; every chunk's CRC is checked, the image
// data inflated with fflate (its Adler-32 checked here) and the rows unfiltered (None, Sub, Up,
// Average, Paeth).

import { unzlibSync } from 'fflate';

import { crc32 } from './crc32.js';

const SIGNATURE = [137, 80, 78, 71, 13, 10, 26, 10];

export function adler32(bytes) {
  let a = 1, b = 0;
  const n = bytes.length;
  for (let i = 0; i < n;) {
    const end = Math.min(n, i + 3800);
    for (; i < end; i++) {
      a += bytes[i];
      b += a;
    }
    a %= 65521;
    b %= 65521;
  }
  return ((b << 16) | a) >>> 0;
}

// The zlib stream `packed` inflated to exactly `size` bytes, or an Error naming what is wrong.
export function inflateExactly(packed, size, what) {
  let out;
  try {
    out = unzlibSync(packed);
  } catch (e) {
    throw new Error(`${what} does not inflate to ${size} bytes (${e.message})`);
  }
  if (out.length !== size) {
    throw new Error(`${what} does not inflate to ${size} bytes (${out.length})`);
  }
  const n = packed.length;
  if (n < 6) throw new Error(`${what} does not inflate to ${size} bytes (no checksum)`);
  const stored = ((packed[n - 4] << 24) | (packed[n - 3] << 16) | (packed[n - 2] << 8) |
    packed[n - 1]) >>> 0;
  if (stored !== adler32(out)) {
    throw new Error(`${what} does not inflate to ${size} bytes (Adler-32 mismatch)`);
  }
  return out;
}

function u32be(b, at) {
  return ((b[at] << 24) | (b[at + 1] << 16) | (b[at + 2] << 8) | b[at + 3]) >>> 0;
}

function paeth(a, b, c) {
  const p = a + b - c;
  const pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

// Decodes an 8-bit greyscale PNG of `width` x `height` into `out` (width * height bytes).
// Throws an Error "png: ..." naming the problem.
export function decodePngGray8(png, width, height, out) {
  if (png.length < 8 || SIGNATURE.some((v, i) => png[i] !== v)) {
    throw new Error('png: not a PNG image');
  }
  let pos = 8;
  let header = null;
  const parts = [];
  let total = 0;
  let ended = false;
  while (!ended) {
    if (png.length - pos < 12) throw new Error('png: cannot decode: truncated');
    const length = u32be(png, pos);
    if (length > 0x7fffffff || length > png.length - pos - 12) {
      throw new Error('png: cannot decode: truncated');
    }
    const type = String.fromCharCode(png[pos + 4], png[pos + 5], png[pos + 6], png[pos + 7]);
    const data = png.subarray(pos + 8, pos + 8 + length);
    const crc = u32be(png, pos + 8 + length);
    if (crc32(png.subarray(pos + 4, pos + 8 + length)) !== crc) {
      throw new Error(`png: cannot decode: ${type}: CRC error`);
    }
    pos += 12 + length;
    if (type === 'IHDR') {
      if (length !== 13) throw new Error('png: cannot decode: invalid IHDR');
      header = {
        width: u32be(data, 0), height: u32be(data, 4), depth: data[8], colour: data[9],
        compression: data[10], filter: data[11], interlace: data[12],
      };
      const h = header;
      if (h.width !== width || h.height !== height || h.depth !== 8 || h.colour !== 0 ||
          h.interlace !== 0 || h.compression !== 0 || h.filter !== 0) {
        throw new Error(`png: cannot decode: the image is ${h.width}x${h.height}, ${h.depth}-bit, ` +
          `colour type ${h.colour}; expected ${width}x${height} 8-bit greyscale`);
      }
    } else if (type === 'IDAT') {
      if (!header) throw new Error('png: cannot decode: IDAT before IHDR');
      parts.push(data);
      total += data.length;
    } else if (type === 'IEND') {
      ended = true;
    } else if (!(type.charCodeAt(0) & 0x20)) {  // an unknown chunk that is not ancillary
      throw new Error(`png: cannot decode: unknown critical chunk ${type}`);
    }
  }
  if (!header || total === 0) throw new Error('png: cannot decode: no image data');
  let packed = parts[0];
  if (parts.length > 1) {
    packed = new Uint8Array(total);
    let at = 0;
    for (const p of parts) {
      packed.set(p, at);
      at += p.length;
    }
  }
  const stride = width + 1;
  let raw;
  try {
    raw = inflateExactly(packed, stride * height, 'png image data');
  } catch (e) {
    throw new Error(`png: cannot decode: ${e.message}`);
  }
  unfilter(raw, width, height, out);
}

function unfilter(raw, width, height, out) {
  for (let y = 0; y < height; y++) {
    const src = y * (width + 1) + 1;
    const dst = y * width;
    const up = dst - width;  // the previous output row (y > 0)
    const filter = raw[src - 1];
    switch (filter) {
      case 0:
        out.set(raw.subarray(src, src + width), dst);
        break;
      case 1: {
        let left = 0;
        for (let i = 0; i < width; i++) {
          left = (raw[src + i] + left) & 255;
          out[dst + i] = left;
        }
        break;
      }
      case 2:
        if (y === 0) out.set(raw.subarray(src, src + width), dst);
        else for (let i = 0; i < width; i++) out[dst + i] = (raw[src + i] + out[up + i]) & 255;
        break;
      case 3: {
        let left = 0;
        for (let i = 0; i < width; i++) {
          const above = y === 0 ? 0 : out[up + i];
          left = (raw[src + i] + ((left + above) >> 1)) & 255;
          out[dst + i] = left;
        }
        break;
      }
      case 4: {
        let left = 0, upleft = 0;
        for (let i = 0; i < width; i++) {
          const above = y === 0 ? 0 : out[up + i];
          left = (raw[src + i] + paeth(left, above, upleft)) & 255;
          upleft = above;
          out[dst + i] = left;
        }
        break;
      }
      default:
        throw new Error(`png: cannot decode: bad filter type ${filter} in row ${y}`);
    }
  }
}
