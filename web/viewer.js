// The viewer page (docs/viewer.md): frames of the skeleton bitstream from a WebSocket, one frame
// per binary message, decoded by SkelDecoder and drawn as points with three.js.
//
// Query parameters: stream=ws://host:port/path (default ws://<this host>/stream), upsample=1..4
// (points per cell side; default 1), point-size=metres (default 0.008).

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

import { SkelDecoder } from './skel-decoder.js';

const params = new URLSearchParams(location.search);
const streamUrl = params.get('stream') ||
  `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/stream`;
const upsample = Number(params.get('upsample') || 1);
const pointSize = Number(params.get('point-size') || 0.008);
const RECONNECT_MS = 2000;

// ---------------------------------------------------------------------------------------------
// Statistics: totals, and per second figures over the last second (window.tiStats).

const stats = {
  framesDecoded: 0, keyFrames: 0, configFrames: 0, dropped: 0, bytesReceived: 0, messages: 0,
  fps: 0, kbps: 0, points: 0, decodeMs: 0, errors: 0, lastError: '', connected: false,
  paused: false, frameNumber: -1, keyRequests: 0,
};
window.tiStats = stats;
const second = { start: performance.now(), frames: 0, bytes: 0, decodeMs: 0, decodes: 0 };

const $ = (id) => document.getElementById(id);
function showStats() {
  $('s-frames').textContent = stats.framesDecoded;
  $('s-fps').textContent = stats.fps.toFixed(1);
  $('s-kbps').textContent = stats.kbps.toFixed(0);
  $('s-points').textContent = stats.points;
  $('s-keys').textContent = stats.keyFrames;
  $('s-dropped').textContent = stats.dropped;
  $('s-decode').textContent = stats.decodeMs.toFixed(1);
  $('s-errors').textContent = stats.errors;
  $('error').textContent = stats.lastError ? `last error: ${stats.lastError}` : '';
  $('status').textContent = (stats.connected ? `receiving from ${streamUrl}` : `connecting to ${streamUrl}…`) +
    (stats.paused ? ' (paused)' : '');
}

setInterval(() => {
  const now = performance.now();
  const s = (now - second.start) / 1000;
  stats.fps = second.frames / s;
  stats.kbps = (second.bytes * 8) / 1000 / s;
  stats.decodeMs = second.decodes ? second.decodeMs / second.decodes : 0;
  Object.assign(second, { start: now, frames: 0, bytes: 0, decodeMs: 0, decodes: 0 });
  showStats();
}, 1000);

// ---------------------------------------------------------------------------------------------
// The scene: y up, metres; the performer stands around the origin on y = 0.

const container = $('view');
const renderer = new THREE.WebGLRenderer({ antialias: false });
renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
renderer.setSize(window.innerWidth, window.innerHeight);
container.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x202428);
const camera = new THREE.PerspectiveCamera(45, window.innerWidth / window.innerHeight, 0.05, 100);
camera.position.set(0, 1.3, 3);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 0.9, 0);
controls.update();

const grid = new THREE.GridHelper(4, 16, 0x667080, 0x3a4048);
scene.add(grid);

let capacity = 0;
const geometry = new THREE.BufferGeometry();
const material = new THREE.PointsMaterial({ size: pointSize, sizeAttenuation: true, vertexColors: true });
const points = new THREE.Points(geometry, material);
points.frustumCulled = false;
scene.add(points);

const boneGeometry = new THREE.BufferGeometry();
const boneMaterial = new THREE.LineBasicMaterial({ color: 0xff5030, depthTest: false });
const bones = new THREE.LineSegments(boneGeometry, boneMaterial);
bones.frustumCulled = false;
bones.renderOrder = 1;
bones.visible = false;
scene.add(bones);

// Room for n points (grown by a quarter more than asked, so that a growing cloud does not
// reallocate every frame).
function ensureCapacity(n) {
  if (n <= capacity) return;
  capacity = Math.ceil(n * 1.25);
  const position = new THREE.BufferAttribute(new Float32Array(3 * capacity), 3);
  const color = new THREE.BufferAttribute(new Uint8Array(3 * capacity), 3, true);
  geometry.setAttribute('position', position.setUsage(THREE.DynamicDrawUsage));
  geometry.setAttribute('color', color.setUsage(THREE.DynamicDrawUsage));
}

function upload(attribute, values) {
  attribute.array.set(values);
  attribute.clearUpdateRanges();
  attribute.addUpdateRange(0, values.length);
  attribute.needsUpdate = true;
}

let dirty = true;
function draw(frame) {
  const n = frame.positions.length / 3;
  ensureCapacity(n);
  upload(geometry.getAttribute('position'), frame.positions);
  upload(geometry.getAttribute('color'), frame.colors);
  geometry.setDrawRange(0, n);
  // The skeleton: a segment from each link's parent's joint to its own.
  const links = frame.skeleton.links, j = frame.joints;
  const segments = new Float32Array(6 * links.length);
  let s = 0;
  links.forEach((l, i) => {
    if (l.parent < 0) return;
    segments.set(j.subarray(3 * l.parent, 3 * l.parent + 3), s);
    segments.set(j.subarray(3 * i, 3 * i + 3), s + 3);
    s += 6;
  });
  boneGeometry.setAttribute('position', new THREE.BufferAttribute(segments.subarray(0, s), 3));
  dirty = true;
}

controls.addEventListener('change', () => {
  dirty = true;
});
window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  dirty = true;
});

function loop() {
  requestAnimationFrame(loop);
  if (!dirty) return;
  dirty = false;
  renderer.render(scene, camera);
}
loop();

// ---------------------------------------------------------------------------------------------
// Pause: the frames are still decoded (a delta frame needs every one since its key frame); only
// the drawing stops.

function setPaused(paused) {
  stats.paused = paused;
  document.body.classList.toggle('paused', paused);
  $('pause').textContent = paused ? 'Resume' : 'Pause';
  showStats();
}
$('pause').addEventListener('click', () => setPaused(!stats.paused));
$('bones').addEventListener('click', () => {
  bones.visible = !bones.visible;
  dirty = true;
});
window.addEventListener('keydown', (e) => {
  if (e.code === 'Space' && !e.repeat) {
    e.preventDefault();
    setPaused(!stats.paused);
  }
});

// ---------------------------------------------------------------------------------------------
// The stream

const decoder = new SkelDecoder({ upsample });

// Decodes one frame; returns false when the decoder needs a key frame (a lost or refused frame).
function onFrame(data) {
  stats.messages++;
  stats.bytesReceived += data.byteLength;
  second.bytes += data.byteLength;
  const t0 = performance.now();
  let frame;
  try {
    frame = decoder.decode(new Uint8Array(data));
  } catch (e) {
    stats.errors++;
    stats.lastError = e.message;
    return false;
  } finally {
    second.decodeMs += performance.now() - t0;
    second.decodes++;
  }
  if (frame.status === 'need-key-frame') {
    stats.dropped++;
    return false;
  }
  if (frame.status === 'config') {
    stats.configFrames++;
    return true;
  }
  stats.framesDecoded++;
  second.frames++;
  if (frame.key) stats.keyFrames++;
  stats.points = frame.positions.length / 3;
  stats.frameNumber = frame.frameNumber;
  if (!stats.paused) draw(frame);
  return true;
}

// What the page tells the server (docs/serving.md): "ack N" after each frame taken (N the
// binary messages of this connection so far), so that the server stops sending to a page that
// falls behind; "key" when the decoder lost the chain, at most once a second, so that a key
// frame (or the join cache again) comes at once.
const KEY_REQUEST_MS = 1000;

function connect() {
  let ws;
  try {
    ws = new WebSocket(streamUrl);
  } catch (e) {
    stats.lastError = `cannot open ${streamUrl}: ${e.message}`;
    setTimeout(connect, RECONNECT_MS);
    return;
  }
  ws.binaryType = 'arraybuffer';
  let received = 0;
  let lastKeyRequest = -Infinity;
  ws.onopen = () => {
    stats.connected = true;
    decoder.reset();  // a new connection: the stream starts again at a key frame
    showStats();
  };
  ws.onmessage = (e) => {
    if (typeof e.data === 'string') {
      // JSON information from the server; nothing here needs it yet (unknown ones are ignored).
      try {
        JSON.parse(e.data);
      } catch {
        // not JSON: ignored as well
      }
      return;
    }
    const ok = onFrame(e.data);
    received++;
    if (ws.readyState !== WebSocket.OPEN) return;
    ws.send(`ack ${received}`);
    const now = performance.now();
    if (!ok && now - lastKeyRequest >= KEY_REQUEST_MS) {
      lastKeyRequest = now;
      stats.keyRequests++;
      ws.send('key');
    }
  };
  ws.onclose = () => {
    stats.connected = false;
    showStats();
    setTimeout(connect, RECONNECT_MS);
  };
  ws.onerror = () => {
    stats.lastError = `WebSocket error on ${streamUrl}`;
  };
}
connect();
showStats();
