// The skeleton and the pose of the skeleton codec's frames (docs/bitstream.md): the skeleton
// section, the key frame's integer pose, the delta frames' arithmetic-coded poses (PoseCoder)
// and the forward kinematics that turn a pose into each link's rest -> posed transform.
//
// A quaternion is an array [x, y, z, w] of numbers (double precision, as the C++ end computes).
// A transform is {r: [9 numbers, row-major rotation], t: [3 numbers]}: T(p) = r p + t.

const ROTATION_SCALE = 16383;
const POSITION_STEP = 1e-4;
const ROTATION_LIMIT = 16384;
const PREDICTION_LIMIT = 2 ** 30;
const ROOT_LIMIT = 1100000000;
const MAX_ROTATION_STEP = 512;
const MAX_CLASS = 31;

export const MAX_LINKS = 127;
export const MAX_NAME_BYTES = 64;
export const MAX_COORDINATE = 1000;

// Little-endian reading with bounds checks: every field that runs past the end throws
// "<what>: truncated (<field>: n bytes needed, m left)".
export class ByteReader {
  constructor(bytes, what, start = 0, end = bytes.length) {
    this.bytes = bytes;
    this.what = what;
    this.pos = start;
    this.end = end;
    this.view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  }

  fail(message) {
    throw new Error(`${this.what}: ${message}`);
  }

  remaining() {
    return this.end - this.pos;
  }

  take(n, field) {
    if (n > this.remaining()) {
      this.fail(`truncated (${field}: ${n} bytes needed, ${this.remaining()} left)`);
    }
    const at = this.pos;
    this.pos += n;
    return at;
  }

  u8(field) {
    return this.bytes[this.take(1, field)];
  }

  i8(field) {
    return this.view.getInt8(this.take(1, field));
  }

  u16(field) {
    return this.view.getUint16(this.take(2, field), true);
  }

  i16(field) {
    return this.view.getInt16(this.take(2, field), true);
  }

  u32(field) {
    return this.view.getUint32(this.take(4, field), true);
  }

  i32(field) {
    return this.view.getInt32(this.take(4, field), true);
  }

  f32(field) {
    return this.view.getFloat32(this.take(4, field), true);
  }

  varint(field) {
    let v = 0;
    for (let shift = 0; shift < 35; shift += 7) {
      const b = this.u8(field);
      if (shift === 28 && (b & 0xf0)) this.fail(`varint too long (${field})`);
      v += (b & 0x7f) * 2 ** shift;
      if (!(b & 0x80)) return v;
    }
    this.fail(`varint too long (${field})`);
  }

  // A view of the next n bytes.
  bytesOf(n, field) {
    const at = this.take(n, field);
    return this.bytes.subarray(at, at + n);
  }

  // A u32 length and that many bytes.
  block(field) {
    return this.bytesOf(this.u32(field), field);
  }
}

// ---------------------------------------------------------------------------------------------
// Skeleton

// As Eigen's norm(): the square root of the sum of squares, in this order.
function norm3(x, y, z) {
  return Math.sqrt(x * x + y * y + z * z);
}

function isNameChar(c) {
  return (c >= 97 && c <= 122) || (c >= 65 && c <= 90) || (c >= 48 && c <= 57) || c === 95 ||
    c === 45 || c === 32;
}

function nameProblem(bytes) {
  if (bytes.length === 0) return 'empty';
  if (bytes.length > MAX_NAME_BYTES) return `${bytes.length} bytes, more than ${MAX_NAME_BYTES}`;
  const first = bytes[0];
  if (!isNameChar(first) || (first >= 48 && first <= 57) || first === 45 || first === 32) {
    return "does not start with a letter or '_'";
  }
  for (const c of bytes) {
    if (!isNameChar(c)) return "has a character other than letters, digits, '_', '-' and ' '";
  }
  return '';
}

function validateSkeleton(links) {
  const names = new Set();
  for (let i = 0; i < links.length; i++) {
    const l = links[i];
    const what = `link ${i} '${l.name}'`;
    const problem = nameProblem(l.nameBytes);
    if (problem) throw new Error(`${what}: the name ${problem}`);
    if (names.has(l.name)) throw new Error(`${what}: the name repeats`);
    names.add(l.name);
    if (i === 0 ? l.parent !== -1 : l.parent < 0 || l.parent >= i) {
      throw new Error(`${what}: parent ${l.parent}` +
        (i === 0 ? ' (the root must have parent -1)' : ' does not precede it'));
    }
    const values = [...l.joint, ...l.tip, l.radius];
    if (!values.every(Number.isFinite)) throw new Error(`${what}: a value is not finite`);
    if (!(l.length > 0)) throw new Error(`${what}: zero length`);
    if (l.radius < 0) throw new Error(`${what}: negative radius`);
  }
}

// The skeleton section: {links: [{name, parent, joint: [3], tip: [3], radius, length}]}.
export function readSkeleton(r) {
  const count = r.u8('link count');
  if (count < 1 || count > MAX_LINKS) r.fail(`link count ${count} is not in 1..${MAX_LINKS}`);
  const links = [];
  for (let i = 0; i < count; i++) {
    const n = r.u8('link name length');
    if (n > MAX_NAME_BYTES) r.fail(`a link name of ${n} bytes, more than ${MAX_NAME_BYTES}`);
    const nameBytes = r.bytesOf(n, 'link name').slice();
    const name = String.fromCharCode(...nameBytes);
    const parent = r.i8('link parent');
    const joint = [r.f32('joint'), r.f32('joint'), r.f32('joint')];
    const tip = [r.f32('tip'), r.f32('tip'), r.f32('tip')];
    const radius = r.f32('radius');
    const length = norm3(tip[0] - joint[0], tip[1] - joint[1], tip[2] - joint[2]);
    links.push({ name, nameBytes, parent, joint, tip, radius, length });
  }
  try {
    validateSkeleton(links);
  } catch (e) {
    r.fail(`invalid skeleton: skeleton: ${e.message}`);
  }
  for (const l of links) {
    const far = [...l.joint, ...l.tip].some((v) => Math.abs(v) > MAX_COORDINATE) ||
      l.radius > MAX_COORDINATE;
    if (far) r.fail(`link '${l.name}' lies more than ${MAX_COORDINATE} m from the origin`);
  }
  for (const l of links) delete l.nameBytes;
  return { links };
}

// ---------------------------------------------------------------------------------------------
// Quaternions and forward kinematics

function qmul(a, b) {
  const [ax, ay, az, aw] = a;
  const [bx, by, bz, bw] = b;
  return [
    aw * bx + ax * bw + ay * bz - az * by,
    aw * by + ay * bw + az * bx - ax * bz,
    aw * bz + az * bw + ax * by - ay * bx,
    aw * bw - ax * bx - ay * by - az * bz,
  ];
}

function qnormalize(q) {
  const n = Math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return n > 0 ? [q[0] / n, q[1] / n, q[2] / n, q[3] / n] : q;
}

function qconj(q) {
  return [-q[0], -q[1], -q[2], q[3]];
}

function qmatrix(q) {
  const [x, y, z, w] = q;
  const tx = 2 * x, ty = 2 * y, tz = 2 * z;
  const twx = tx * w, twy = ty * w, twz = tz * w;
  const txx = tx * x, txy = ty * x, txz = tz * x;
  const tyy = ty * y, tyz = tz * y, tzz = tz * z;
  return [
    1 - (tyy + tzz), txy - twz, txz + twy,
    txy + twz, 1 - (txx + tzz), tyz - twx,
    txz - twy, tyz + twx, 1 - (txx + tyy),
  ];
}

function rotate(m, v) {
  return [
    m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
    m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
    m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
  ];
}

// Global rotations (rest -> posed) from local ones, each normalised.
export function globalRotations(skeleton, local) {
  const global = [];
  skeleton.links.forEach((l, i) => {
    global.push(qnormalize(l.parent < 0 ? local[i] : qmul(global[l.parent], local[i])));
  });
  return global;
}

function localFromGlobal(skeleton, global) {
  return skeleton.links.map((l, i) =>
    qnormalize(l.parent < 0 ? global[i] : qmul(qconj(global[l.parent]), global[i])));
}

// Per link the rest -> posed transform and the posed joint: {transforms, joints}.
export function forwardKinematics(skeleton, pose) {
  const global = globalRotations(skeleton, pose.rotations);
  const joints = [];
  const transforms = [];
  skeleton.links.forEach((l, i) => {
    let joint;
    if (l.parent < 0) {
      joint = pose.root.slice();
    } else {
      const p = skeleton.links[l.parent];
      const d = rotate(transforms[l.parent].r, [
        l.joint[0] - p.joint[0], l.joint[1] - p.joint[1], l.joint[2] - p.joint[2]]);
      const pj = joints[l.parent];
      joint = [pj[0] + d[0], pj[1] + d[1], pj[2] + d[2]];
    }
    const r = qmatrix(global[i]);
    const rj = rotate(r, l.joint);
    joints.push(joint);
    transforms.push({ r, t: [joint[0] - rj[0], joint[1] - rj[1], joint[2] - rj[2]] });
  });
  return { transforms, joints };
}

// ---------------------------------------------------------------------------------------------
// Integer poses

// C's lround: halves away from zero.
export function lround(v) {
  return v < 0 ? -Math.round(-v) : Math.round(v);
}

// A key frame's pose: {root: [3 ints, 0.1 mm], rotations: [[x, y, z, w] ints per link]}.
export function readPose(r, links) {
  const root = [r.i32('root position'), r.i32('root position'), r.i32('root position')];
  const rotations = [];
  for (let l = 0; l < links; l++) {
    rotations.push([r.i16('rotation'), r.i16('rotation'), r.i16('rotation'), r.i16('rotation')]);
  }
  return { root, rotations };
}

// The pose a decoder reconstructs from integers: metres and unit quaternions (a zero one is the
// identity).
export function dequantisePose(q) {
  return {
    root: q.root.map((v) => v * POSITION_STEP),
    rotations: q.rotations.map((r) => {
      const s = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3];
      return s > 0 ? qnormalize([r[0], r[1], r[2], r[3]]) : [0, 0, 0, 1];
    }),
  };
}

function quantisePose(pose) {
  return {
    root: pose.root.map((v) => lround(v / POSITION_STEP)),
    rotations: pose.rotations.map((q) => {
      let u = qnormalize(q);
      if (u[3] < 0) u = u.map((v) => -v);
      return u.map((v) => lround(v * ROTATION_SCALE));
    }),
  };
}

// ---------------------------------------------------------------------------------------------
// The arithmetic decoder (Witten, Neal and Cleary's, 32-bit bounds) and its contexts

const HALF = 0x80000000, QUARTER = 0x40000000, THREE_QUARTERS = 0xc0000000;

class BinaryDecoder {
  constructor(data) {
    this.data = data;
    this.position = 0;
    this.low = 0;
    this.high = 0xffffffff;
    this.value = 0;
    for (let k = 0; k < 32; k++) this.value = 2 * this.value + this.nextBit();
  }

  nextBit() {
    const byte = this.position >>> 3;
    const bit = byte < this.data.length ? (this.data[byte] >> (7 - (this.position & 7))) & 1 : 0;
    this.position++;
    return bit;
  }

  decodeWith(p0) {
    const split = this.low + Math.floor(((this.high - this.low + 1) * p0) / 65536) - 1;
    const bit = this.value > split ? 1 : 0;
    if (bit) this.low = split + 1;
    else this.high = split;
    for (;;) {
      if (this.high < HALF) {
        // nothing to take off
      } else if (this.low >= HALF) {
        this.low -= HALF;
        this.high -= HALF;
        this.value -= HALF;
      } else if (this.low >= QUARTER && this.high < THREE_QUARTERS) {
        this.low -= QUARTER;
        this.high -= QUARTER;
        this.value -= QUARTER;
      } else {
        break;
      }
      this.low = 2 * this.low;
      this.high = 2 * this.high + 1;
      this.value = 2 * this.value + this.nextBit();
    }
    return bit;
  }

  // A bit with an adaptive context {p0}.
  decode(c) {
    const bit = this.decodeWith(c.p0);
    if (bit) c.p0 -= c.p0 >> 4;
    else c.p0 += (65536 - c.p0) >> 4;
    return bit;
  }
}

function bitContext() {
  return { p0: 32768 };
}

function signedContext() {
  const prefix = [], suffix = [];
  for (let k = 0; k <= MAX_CLASS; k++) {
    prefix.push(bitContext());
    suffix.push(bitContext());
  }
  return { zero: bitContext(), sign: bitContext(), prefix, suffix };
}

// A signed integer, or null for a prefix of 31 ones (corrupt data).
function decodeSigned(d, c) {
  if (!d.decode(c.zero)) return 0;
  const negative = d.decode(c.sign);
  let k = 0;
  while (d.decode(c.prefix[k])) {
    if (++k === MAX_CLASS) return null;
  }
  let m = 1;
  for (let b = k - 1; b >= 0; b--) {
    m = 2 * m + (b === k - 1 ? d.decode(c.suffix[k]) : d.decodeWith(32768));
  }
  return negative ? -m : m;
}

function predict(previous, before, predictor, limit) {
  const p = previous + Math.floor(((previous - before) * predictor) / 2);
  return Math.min(Math.max(p, -limit), limit);
}

function bestPredictor(group) {
  let best = 0;
  for (let p = 1; p < 3; p++) if (group.cost[p] < group.cost[best]) best = p;
  return best;
}

function updateCosts(group, previous, before, now, limit) {
  for (let p = 0; p < 3; p++) {
    let e = 0;
    for (let k = 0; k < now.length; k++) e += Math.abs(now[k] - predict(previous[k], before[k], p, limit));
    const c = group.cost[p];
    group.cost[p] = (c - (c >>> 2) + Math.min(e, 65536)) >>> 0;
  }
}

function newGroup() {
  return {
    values: [signedContext(), signedContext(), signedContext()],
    changedIndex: bitContext(),
    index: [bitContext(), bitContext(), bitContext()],
    sign: [bitContext(), bitContext()],
    cost: [0, 0, 0],
    dropped: 3,
  };
}

// The delta frames' poses: reset at each key frame, then one decode() per delta frame.
export class PoseCoder {
  reset(skeleton, keyPose, tolerance) {
    this.skeleton = skeleton;
    this.tolerance = Math.max(1, tolerance);
    const links = skeleton.links;
    const reach = links.map((l) => l.length);
    for (const c of links) {
      if (c.parent >= 0) {
        const p = links[c.parent];
        const d = norm3(c.joint[0] - p.joint[0], c.joint[1] - p.joint[1], c.joint[2] - p.joint[2]);
        reach[c.parent] = Math.max(reach[c.parent], d);
      }
    }
    this.steps = reach.map((r0, l) => {
      const r = r0 + links[l].radius;
      const s = r > 0 ? (ROTATION_SCALE * this.tolerance * POSITION_STEP) / r : 1;
      return Math.min(Math.max(Math.floor(s), 1), MAX_ROTATION_STEP);
    });
    const dq = dequantisePose(keyPose);
    this.previous = quantisePose({ root: dq.root, rotations: globalRotations(skeleton, dq.rotations) });
    this.before = this.previous;
    this.poses = 1;
    this.groups = [];
    for (let k = 0; k <= links.length; k++) this.groups.push(newGroup());
  }

  // The next pose (metres, local unit quaternions) from its section; fail(message) throws.
  decode(section, fail) {
    const d = new BinaryDecoder(section);
    const previous = this.previous, before = this.before;
    const two = this.poses >= 2;
    const now = { root: previous.root.slice(), rotations: previous.rotations.map((q) => q.slice()) };
    const root = this.groups[0];
    {
      const p = two ? bestPredictor(root) : 0;
      for (let k = 0; k < 3; k++) {
        const pred = predict(previous.root[k], before.root[k], p, PREDICTION_LIMIT);
        const v0 = decodeSigned(d, root.values[k]);
        if (v0 === null) fail('a pose difference is out of range (corrupt pose)');
        const v = pred + v0 * this.tolerance;
        if (Math.abs(v) > ROOT_LIMIT) fail('the root position is out of range (corrupt pose)');
        now.root[k] = v;
      }
      if (two) updateCosts(root, previous.root, before.root, now.root, PREDICTION_LIMIT);
    }
    for (let l = 0; l < previous.rotations.length; l++) {
      const group = this.groups[1 + l];
      const step = this.steps[l];
      const p = two ? bestPredictor(group) : 0;
      const pred = [0, 1, 2, 3].map((k) =>
        predict(previous.rotations[l][k], before.rotations[l][k], p, ROTATION_LIMIT));
      let dropped = group.dropped;
      if (d.decode(group.changedIndex)) {
        const high = d.decode(group.index[0]);
        dropped = 2 * high + d.decode(group.index[1 + high]);
      }
      group.dropped = dropped;
      const q = now.rotations[l];
      let squares = 0;
      let slot = 0;
      for (let k = 0; k < 4; k++) {
        if (k === dropped) continue;
        const v0 = decodeSigned(d, group.values[slot++]);
        if (v0 === null) fail('a pose difference is out of range (corrupt pose)');
        const v = pred[k] + v0 * step;
        q[k] = Math.min(Math.max(v, -ROTATION_LIMIT), ROTATION_LIMIT);
        squares += q[k] * q[k];
      }
      const negative = d.decode(group.sign[pred[dropped] < 0 ? 1 : 0]);
      const rest = ROTATION_SCALE * ROTATION_SCALE - squares;
      const magnitude = lround(Math.sqrt(Math.max(0, rest)));
      q[dropped] = negative ? -magnitude : magnitude;
      if (two) updateCosts(group, previous.rotations[l], before.rotations[l], q, ROTATION_LIMIT);
    }
    this.before = previous;
    this.previous = now;
    this.poses++;
    const g = dequantisePose(now);
    return { root: g.root, rotations: localFromGlobal(this.skeleton, g.rotations) };
  }
}
