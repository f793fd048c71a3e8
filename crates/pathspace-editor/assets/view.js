// The preview: RGBA8 frames drawn into #preview at their own resolution and fitted to the
// stage with their aspect kept; a click picks a point (a sphere selection), a shift-drag picks
// points along a stroke (a box selection around them). Marks are drawn on #overlay: the
// selection, a hovered class's highlight, and the selected retarget's handles — its anchor,
// its target (dragged along the surface under the cursor) and a bend's control point.

import { isTrack } from './timeline.js';

const MAX_STROKE_PICKS = 16;
const CLICK_SLOP = 4; // screen pixels a click may move
const GRAB = 10; // screen pixels from a handle that grab it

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
  let highlight = null; // { canvas } of the hovered class
  let drags = 0; // numbers each handle drag: its ops share a merge key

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
    ctx.ui.query = 'region';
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
    const grabbed = !e.shiftKey && handleAt(p);
    if (grabbed) {
      gesture = { handle: grabbed, start: p, points: [p], key: `drag ${++drags}`, at: p, busy: null, next: null };
      canvas.setPointerCapture(e.pointerId);
      e.preventDefault();
      drawMarks();
      return;
    }
    gesture = { stroke: e.shiftKey, start: p, points: [p] };
    canvas.setPointerCapture(e.pointerId);
    e.preventDefault();
  });

  canvas.addEventListener('pointermove', (e) => {
    if (gesture?.handle) {
      gesture.at = pixelAt(e);
      dragTo(gesture, gesture.at);
      drawMarks();
      return;
    }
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
    if (g0.handle) {
      g0.at = end;
      dragTo(g0, end);
      await g0.busy;
      drawMarks();
      return;
    }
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

  // ---- handles ----

  // The selected edit's handles (retargets only: proxies get 3D gizmos), in image [0, 1]².
  function handlesOf() {
    const i = ctx.ui.selectedEdit;
    const e = i === null ? null : ctx.state?.document?.edits?.[i];
    if (!e || e.type !== 'retarget') return null;
    return ctx.state?.handles?.find((h) => h.edit === i) ?? null;
  }

  function handleAt(p) {
    const h = handlesOf();
    if (!h) return null;
    const r = canvas.getBoundingClientRect();
    const near = (pt) => pt?.image && Math.hypot(pt.image[0] * r.width - (p.sx - r.left), pt.image[1] * r.height - (p.sy - r.top)) <= GRAB;
    if (near(h.target)) return { kind: 'target', edit: h.edit, anchor: h.anchor.world };
    if (near(h.control)) return { kind: 'control', edit: h.edit };
    return null;
  }

  // Move the grabbed handle to the surface under `p`: one pick in flight, the latest
  // position next; each answer becomes an op in the drag's undo step.
  function dragTo(g0, p) {
    if (g0.busy) {
      g0.next = p;
      return;
    }
    g0.busy = (async () => {
      let q = p;
      while (q) {
        g0.next = null;
        const hit = await pick(q);
        if (hit?.point) apply(g0, hit.point);
        q = g0.next;
      }
      g0.busy = null;
    })();
  }

  function apply(g0, point) {
    const i = g0.handle.edit;
    const e = ctx.state?.document?.edits?.[i];
    if (!e) return;
    const round = (v) => v.map((x) => Math.round(x * 1e4) / 1e4);
    let tail, value;
    if (g0.handle.kind === 'target') {
      tail = 'transform.translate';
      value = round(point.map((x, k) => x - g0.handle.anchor[k]));
    } else {
      tail = 'bend.control';
      value = round(point);
    }
    const path = `edits[${i}].${tail}`;
    const current = tail.split('.').reduce((o, k) => o?.[k], e);
    const op = isTrack(current)
      ? { kind: 'set_key', path, t: ctx.ui.time, value }
      : { kind: 'set', path, value };
    ctx.send({ type: 'op', op, merge: g0.key });
  }

  // ---- highlight ----

  function showHighlight(frame) {
    const c = highlight?.canvas ?? document.createElement('canvas');
    c.width = frame.width;
    c.height = frame.height;
    const g2 = c.getContext('2d');
    const img = g2.createImageData(frame.width, frame.height);
    img.data.set(frame.pixels);
    g2.putImageData(img, 0, 0);
    highlight = { canvas: c };
    drawMarks();
  }

  function clearHighlight() {
    highlight = null;
    drawMarks();
  }

  // ---- marks ----

  function drawHandles(px) {
    const h = handlesOf();
    if (!h) return;
    const w = overlay.width, hgt = overlay.height;
    const at = (pt) => (pt?.image ? [pt.image[0] * w, pt.image[1] * hgt] : null);
    const a = at(h.anchor);
    let t = at(h.target);
    const c = at(h.control);
    if (gesture?.handle?.kind === 'target') t = [gesture.at.u * w, gesture.at.v * hgt];
    og.setLineDash([4 * px, 3 * px]);
    og.strokeStyle = '#ffffffa0';
    if (a && t) {
      og.beginPath();
      og.moveTo(...a);
      if (c) og.quadraticCurveTo(...c, ...t);
      else og.lineTo(...t);
      og.stroke();
    }
    og.setLineDash([]);
    const dot = (p, r, fill, label) => {
      if (!p) return;
      og.beginPath();
      og.arc(p[0], p[1], r * px, 0, 2 * Math.PI);
      og.fillStyle = fill;
      og.fill();
      og.strokeStyle = '#000';
      og.lineWidth = 1.5 * px;
      og.stroke();
      og.fillStyle = '#fff';
      og.font = `${11 * px}px system-ui`;
      og.fillText(label, p[0] + 8 * px, p[1] - 8 * px);
    };
    dot(a, 4, '#9aa1ad', 'anchor');
    dot(c, 5, '#b48cff', 'bend');
    dot(t, 6, gesture?.handle ? '#ffd54a' : '#ff9f43', 'target');
  }

  function drawMarks() {
    const w = overlay.width, h = overlay.height;
    // marks are drawn in frame pixels; keep them a constant size on screen
    const px = w / Math.max(1, overlay.getBoundingClientRect().width || w);
    og.clearRect(0, 0, w, h);
    if (highlight) og.drawImage(highlight.canvas, 0, 0, w, h);
    drawHandles(px);
    og.lineWidth = 2 * px;
    const marks = gesture?.stroke ? gesture.points : ctx.ui.selection?.marks ?? [];
    og.strokeStyle = gesture?.stroke ? '#ffd54a' : '#4ad9ff';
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
  canvas.addEventListener('pointermove', (e) => {
    if (gesture) return;
    canvas.style.cursor = handleAt(pixelAt(e)) ? 'grab' : 'crosshair';
  });

  return { drawFrame, update: (state) => { update(state); drawMarks(); }, onPicked, onError, onClose, showHighlight, clearHighlight, redraw: drawMarks };
}
