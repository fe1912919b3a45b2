// A small server for trying the viewer page by hand or from a headless browser: serves web/ as
// its root (node_modules included) and, on the WebSocket /stream, the frames of a GDP recording
// (gdppay's output of application/x-ti-skel), one frame per binary message, at a frame rate,
// from the start again at the end.
//
//   node tests/web/serve_recording.mjs RECORDING.gdp [--port 8080] [--fps 15] [--once]
//
// Then open http://localhost:8080/ . --once: the recording once, then the socket is closed.
// Each connection gets a JSON text message {"type": "info", ...} first (the page ignores it).

import { createHash } from 'node:crypto';
import { readFileSync, statSync } from 'node:fs';
import { createServer } from 'node:http';
import { dirname, extname, join, normalize, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../../web');
const types = {
  '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript',
  '.json': 'application/json', '.css': 'text/css',
};

function usage() {
  console.error('usage: node tests/web/serve_recording.mjs RECORDING.gdp [--port 8080] [--fps 15] [--once]');
  process.exit(2);
}

const args = process.argv.slice(2);
const option = (name, fallback) => {
  const i = args.indexOf(name);
  if (i < 0) return fallback;
  const v = args[i + 1];
  args.splice(i, 2);
  return v;
};
const port = Number(option('--port', 8080));
const fps = Number(option('--fps', 15));
const onceAt = args.indexOf('--once');
const once = onceAt >= 0;
if (once) args.splice(onceAt, 1);
if (args.length !== 1) usage();

function readGdp(bytes) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const frames = [];
  for (let pos = 0; pos + 62 <= bytes.length;) {
    const type = view.getUint16(pos + 4, false), length = view.getUint32(pos + 6, false);
    if (type === 1) frames.push(bytes.subarray(pos + 62, pos + 62 + length));
    pos += 62 + length;
  }
  return frames;
}
const frames = readGdp(new Uint8Array(readFileSync(args[0])));
if (frames.length === 0) {
  console.error(`${args[0]}: no buffers`);
  process.exit(1);
}

// An unmasked server-to-client WebSocket frame (RFC 6455): opcode 1 text, 2 binary, 8 close.
function wsFrame(opcode, payload) {
  const n = payload.length;
  const head = n < 126 ? Buffer.from([0x80 | opcode, n]) : n < 65536
    ? Buffer.from([0x80 | opcode, 126, n >> 8, n & 255])
    : Buffer.concat([Buffer.from([0x80 | opcode, 127]), (() => {
      const b = Buffer.alloc(8);
      b.writeBigUInt64BE(BigInt(n));
      return b;
    })()]);
  return Buffer.concat([head, Buffer.from(payload.buffer, payload.byteOffset, payload.byteLength)]);
}

const server = createServer((req, res) => {
  const path = normalize(decodeURIComponent(new URL(req.url, 'http://x').pathname));
  const file = join(root, path === '/' ? 'index.html' : path);
  if (!file.startsWith(root)) {
    res.writeHead(403).end();
    return;
  }
  try {
    if (!statSync(file).isFile()) throw new Error('not a file');
    res.writeHead(200, { 'content-type': types[extname(file)] || 'application/octet-stream' });
    res.end(readFileSync(file));
  } catch {
    res.writeHead(404).end('not found');
  }
});

server.on('upgrade', (req, socket) => {
  const key = req.headers['sec-websocket-key'];
  if (new URL(req.url, 'http://x').pathname !== '/stream' || !key) {
    socket.end('HTTP/1.1 404 Not Found\r\n\r\n');
    return;
  }
  const accept = createHash('sha1').update(`${key}258EAFA5-E914-47DA-95CA-C5AB0DC85B11`).digest('base64');
  socket.write('HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n' +
    `Sec-WebSocket-Accept: ${accept}\r\n\r\n`);
  socket.write(wsFrame(1, Buffer.from(JSON.stringify({ type: 'info', frames: frames.length, fps }))));
  let next = 0;
  const timer = setInterval(() => {
    if (next === frames.length) {
      if (once) {
        clearInterval(timer);
        socket.end(wsFrame(8, new Uint8Array([0x03, 0xe8])));
        return;
      }
      next = 0;
    }
    socket.write(wsFrame(2, frames[next++]));
  }, 1000 / fps);
  const stop = () => clearInterval(timer);
  socket.on('close', stop);
  socket.on('error', stop);
  socket.on('data', (d) => {
    // A close frame from the page (opcode 8): answer and end; anything else is ignored.
    if (d.length > 0 && (d[0] & 15) === 8) {
      stop();
      socket.end(wsFrame(8, new Uint8Array(0)));
    }
  });
});

server.listen(port, () => {
  const mode = once ? 'once' : 'looping';
  console.log(`serve_recording: http://localhost:${port}/ (${frames.length} frames at ${fps} frames/s, ${mode})`);
});
