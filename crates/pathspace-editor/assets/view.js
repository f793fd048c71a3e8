// The preview: RGBA8 frames drawn into #preview at their own resolution and fitted to the
// stage with their aspect kept; a click picks a point (a sphere selection), a shift-drag picks
// points along a stroke (a box selection around them). Marks are drawn on #overlay.

const MAX_STROKE_PICKS = 16;
const CLICK_SLOP = 4; // screen pixels a click may move

export function createView(ctx) {
  const stage = document.getElementById('stage');
  const frameBox = stage.querySelector('.frame');
  const canvas = document.getElementById('preview');
  const overlay = document.getElementById('overlay');
  const radius = document.getElementById('radius');
  const radiusValue = document.getElementById('radius-value');
  const info = document.getElementById('selection');
  const g = canvas.getContext('2d');
  const og = overlay.getContext('2d');
  let image = null;
  let pending = []; // resolvers of `pick`s in flight, answered in order
  let gesture = null;

  // ---- frames and layout ----

  function setSize(w, h) {
    if (canvas.width === w && canvas.height === h) return;
    canvas.width = overlay.width = w;
    canvas.height = overlay.height = h;
    image = null;
    fit();
  }

  function fit() {
    const w = canvas.width, h = canvas.height;
    const s = Math.min((stage.clientWidth - 16) / w, (stage.clientHeight - 16) / h); // less the padding
    if (!(s > 0) || !Number.isFinite(s)) return;
    frameBox.style.width = `${Math.floor(w * s)}px`;
    frameBox.style.height = `${Math.floor(h * s)}px`;
    drawMarks();
  }
  new ResizeObserver(fit).observe(stage);

  function drawFrame(frame) {
    setSize(frame.width, frame.height);
    if (!image) image = g.createImageData(frame.width, frame.height);
    image.data.set(frame.pixels);
    g.putImageData(image, 0, 0);
  }

  // Before the first frame: the scene's size over the preview scale.
  function update(state) {
    if (image || !state.scene) return;
    const s = state.settings?.scale ?? 1;
    setSize(Math.max(1, Math.round(state.scene.width / s)), Math.max(1, Math.round(state.scene.height / s)));
  }

  // ---- picking ----

  function pixelAt(event) {
    const r = canvas.getBoundingClientRect();
    const u = Math.min(Math.max((event.clientX - r.left) / r.width, 0), 0.999999);
    const v = Math.min(Math.max((event.clientY - r.top) / r.height, 0), 0.999999);
    return { u, v, sx: event.clientX, sy: event.clientY };
  }

  function pick({ u, v }) {
    const w = canvas.width, h = canvas.height;
    const sent = ctx.send({ type: 'pick', x: Math.floor(u * w), y: Math.floor(v * h), w, h });
    if (!sent) return Promise.resolve(null);
    return new Promise((resolve) => pending.push(resolve));
  }

  function onPicked(msg) {
    const resolve = pending.shift();
    if (resolve) resolve(msg);
  }

  // An error answering a pick ends that pick; true when it was one.
  function onError(msg) {
    if (msg.request !== 'pick' || pending.length === 0) return false;
    pending.shift()(null);
    return true;
  }

  function onClose() {
    for (const resolve of pending) resolve(null);
    pending = [];
  }

  // ---- selections ----

  function regionOf(sel) {
    const r = Number(radius.value);
    if (sel.kind === 'sphere') return { type: 'sphere', center: sel.points[0], radius: r };
    const lo = [0, 1, 2].map((k) => Math.min(...sel.points.map((p) => p[k])));
    const hi = [0, 1, 2].map((k) => Math.max(...sel.points.map((p) => p[k])));
    return {
      type: 'box',
      center: lo.map((l, k) => (l + hi[k]) / 2),
      half: lo.map((l, k) => (hi[k] - l) / 2 + r),
      rotate: [0, 0, 0],
    };
  }

  function choose(kind, hits, marks) {
    const found = hits.filter((m) => m && m.point);
    if (found.length === 0) {
      info.textContent = 'nothing there: pick a surface of the scene';
      return;
    }
    const sel = { kind, points: found.map((m) => m.point), object: found[0].object, marks };
    sel.region = regionOf(sel);
    ctx.ui.selection = sel;
    describe();
    drawMarks();
    ctx.select();
  }

  function describe() {
    const sel = ctx.ui.selection;
    if (!sel) {
      info.textContent = 'no selection: click the preview (shift-drag for a stroke)';
      return;
    }
    const f = (a) => a.map((x) => x.toFixed(2)).join(', ');
    const r = sel.region;
    info.textContent = r.type === 'sphere'
      ? `sphere at (${f(r.center)}), radius ${r.radius} on ${sel.object ?? '?'}`
      : `box at (${f(r.center)}), half (${f(r.half)}) from ${sel.points.length} points`;
  }

  radius.addEventListener('input', () => {
    radiusValue.textContent = Number(radius.value).toFixed(2);
    const sel = ctx.ui.selection;
    if (!sel) return;
    sel.region = regionOf(sel);
    describe();
  });
  radius.addEventListener('change', () => {
    if (ctx.ui.selection) ctx.select();
  });

  // ---- gestures ----

  canvas.addEventListener('pointerdown', (e) => {
    if (e.button !== 0) return;
    const p = pixelAt(e);
    gesture = { stroke: e.shiftKey, start: p, points: [p] };
    canvas.setPointerCapture(e.pointerId);
    e.preventDefault();
  });

  canvas.addEventListener('pointermove', (e) => {
    if (!gesture || !gesture.stroke) return;
    const p = pixelAt(e);
    const last = gesture.points[gesture.points.length - 1];
    if (Math.hypot(p.sx - last.sx, p.sy - last.sy) >= 2) {
      gesture.points.push(p);
      drawMarks();
    }
  });

  canvas.addEventListener('pointerup', async (e) => {
    const g0 = gesture;
    gesture = null;
    if (!g0) return;
    const end = pixelAt(e);
    const moved = Math.hypot(end.sx - g0.start.sx, end.sy - g0.start.sy);
    if (!g0.stroke || g0.points.length < 2) {
      if (moved < CLICK_SLOP) choose('sphere', [await pick(end)], [end]);
      drawMarks();
      return;
    }
    const step = Math.max(1, Math.ceil(g0.points.length / MAX_STROKE_PICKS));
    const samples = g0.points.filter((_, i) => i % step === 0);
    const hits = await Promise.all(samples.map(pick));
    choose('box', hits, g0.points);
  });

  canvas.addEventListener('pointercancel', () => {
    gesture = null;
    drawMarks();
  });

  // ---- marks ----

  function drawMarks() {
    const w = overlay.width, h = overlay.height;
    // marks are drawn in frame pixels; keep them a constant size on screen
    const px = w / Math.max(1, overlay.getBoundingClientRect().width || w);
    og.clearRect(0, 0, w, h);
    og.lineWidth = 2 * px;
    const marks = gesture?.stroke ? gesture.points : ctx.ui.selection?.marks ?? [];
    og.strokeStyle = gesture ? '#ffd54a' : '#4ad9ff';
    if (marks.length === 1) {
      og.beginPath();
      og.arc(marks[0].u * w, marks[0].v * h, 8 * px, 0, 2 * Math.PI);
      og.stroke();
    } else if (marks.length > 1) {
      og.beginPath();
      marks.forEach((m, i) => (i ? og.lineTo(m.u * w, m.v * h) : og.moveTo(m.u * w, m.v * h)));
      og.stroke();
    }
  }

  describe();
  radiusValue.textContent = Number(radius.value).toFixed(2);
  return { drawFrame, update, onPicked, onError, onClose };
}
