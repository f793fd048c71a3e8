// The WebSocket client of `pathspace edit` (docs/editor-protocol.md): JSON text messages
// dispatched by `type`, binary frames decoded from their 32-byte little-endian header.

export const HEADER_BYTES = 32;
export const FORMAT_RGBA8 = 1;
export const FORMAT_OVERLAY = 2;
export const FORMAT_MESHES = 3;

// Decode a scene-mesh frame (format 3, the answer to `meshes`): after the header, u32 shape
// count, then per shape u32 object id, kind (0 mesh, 1 sphere, 2 disk), flags (1: normals,
// 2: emissive), vertex count V, triangle count T; V × 3 f32 positions, V × 3 f32 normals when
// flagged, T × 3 u32 indices (docs/editor-protocol.md "Scene meshes"). The arrays are views
// into `buffer`.
export function decodeMeshes(buffer) {
  const view = new DataView(buffer);
  const revision = Number(view.getBigUint64(8, true));
  let at = HEADER_BYTES;
  const u32 = () => {
    const v = view.getUint32(at, true);
    at += 4;
    return v;
  };
  const take = (Type, n) => {
    if (at + 4 * n > buffer.byteLength) throw new Error('a mesh frame ends early');
    const a = new Type(buffer, at, n);
    at += 4 * n;
    return a;
  };
  const count = u32();
  const shapes = [];
  for (let i = 0; i < count; i++) {
    const [object, kind, flags, vertices, triangles] = [u32(), u32(), u32(), u32(), u32()];
    const positions = take(Float32Array, 3 * vertices);
    const normals = flags & 1 ? take(Float32Array, 3 * vertices) : null;
    const indices = take(Uint32Array, 3 * triangles);
    shapes.push({ object, kind, emissive: Boolean(flags & 2), positions, normals, indices });
  }
  if (at !== buffer.byteLength) throw new Error(`a mesh frame has ${buffer.byteLength - at} bytes too many`);
  return { revision, shapes, bytes: buffer.byteLength };
}

// Decode a binary frame: generation u64, revision u64, iterations u32, width u32, height u32,
// format u32 (1: an opaque preview, 2: a highlight overlay with alpha), then width × height × 4
// bytes of sRGB RGBA8.
export function decodeFrame(buffer) {
  if (buffer.byteLength < HEADER_BYTES) {
    throw new Error(`a frame of ${buffer.byteLength} bytes is shorter than its header`);
  }
  const header = new DataView(buffer, 0, HEADER_BYTES);
  const frame = {
    generation: Number(header.getBigUint64(0, true)),
    revision: Number(header.getBigUint64(8, true)),
    iterations: header.getUint32(16, true),
    width: header.getUint32(20, true),
    height: header.getUint32(24, true),
    format: header.getUint32(28, true),
  };
  if (frame.format !== FORMAT_RGBA8 && frame.format !== FORMAT_OVERLAY) {
    throw new Error(`frame format ${frame.format} is neither a preview (1), an overlay (2) nor meshes (3)`);
  }
  const bytes = frame.width * frame.height * 4;
  if (buffer.byteLength - HEADER_BYTES !== bytes) {
    throw new Error(`a ${frame.width}×${frame.height} frame has ${buffer.byteLength - HEADER_BYTES} bytes, not ${bytes}`);
  }
  frame.pixels = new Uint8ClampedArray(buffer, HEADER_BYTES, bytes);
  return frame;
}

// Connect to the editor's socket, reconnecting with back-off. Handlers are registered with
// `on(type, fn)`: server message types (`state`, `stats`, `picked`, `ranking`, `saved`,
// `error`), `frame` for decoded previews, `highlight` for decoded overlays, `meshes` for decoded
// scene meshes, and `open`, `close` and `client_error` (a problem
// found here, e.g. an undecodable frame or a message sent while disconnected).
export function connect(url = `ws://${location.host}/ws`) {
  const handlers = new Map();
  let socket = null;
  let delay = 250;

  const emit = (type, payload) => {
    for (const fn of handlers.get(type) ?? []) fn(payload);
  };

  function receive(event) {
    if (typeof event.data !== 'string') {
      try {
        if (event.data.byteLength >= HEADER_BYTES && new DataView(event.data).getUint32(28, true) === FORMAT_MESHES) {
          emit('meshes', decodeMeshes(event.data));
          return;
        }
        const frame = decodeFrame(event.data);
        emit(frame.format === FORMAT_OVERLAY ? 'highlight' : 'frame', frame);
      } catch (e) {
        emit('client_error', { message: e.message });
      }
      return;
    }
    let msg;
    try {
      msg = JSON.parse(event.data);
    } catch (e) {
      emit('client_error', { message: `the server sent invalid JSON: ${e.message}` });
      return;
    }
    if (!msg || typeof msg.type !== 'string') {
      emit('client_error', { message: 'the server sent a message without a type' });
      return;
    }
    emit(msg.type, msg);
  }

  function open() {
    socket = new WebSocket(url);
    socket.binaryType = 'arraybuffer';
    socket.addEventListener('open', () => {
      delay = 250;
      emit('open');
      send({ type: 'hello' });
    });
    socket.addEventListener('message', receive);
    socket.addEventListener('close', () => {
      emit('close');
      setTimeout(open, delay);
      delay = Math.min(delay * 2, 8000);
    });
  }

  // Send one message (an object with a `type`); false, with a `client_error`, when closed.
  function send(msg) {
    if (!socket || socket.readyState !== WebSocket.OPEN) {
      emit('client_error', { message: `not connected: '${msg.type}' was not sent` });
      return false;
    }
    socket.send(JSON.stringify(msg));
    return true;
  }

  function on(type, fn) {
    if (!handlers.has(type)) handlers.set(type, []);
    handlers.get(type).push(fn);
  }

  open();
  return {
    send,
    on,
    get connected() {
      return socket !== null && socket.readyState === WebSocket.OPEN;
    },
  };
}
