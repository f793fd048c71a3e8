// The timeline: a time slider over 0..T, play/pause at an fps, and "set key" for the selected
// edit's translate. Also how keyframe tracks evaluate (docs/edits.md "Keyframe tracks"), for
// showing a track's value at the current time.

export function isTrack(v) {
  return v !== null && typeof v === 'object' && !Array.isArray(v) && Array.isArray(v.keys);
}

const mix = (a, b, f) => (Array.isArray(a) ? a.map((x, k) => f(x, b[k])) : f(a, b));

// The value of `v` (a plain value or a track) at time t: linear, or a cubic with Catmull-Rom
// tangents at interior keys and zero tangents at the ends ("smooth").
export function evaluate(v, t) {
  if (!isTrack(v)) return v;
  const keys = v.keys;
  if (keys.length === 0) return undefined;
  if (t <= keys[0].t) return keys[0].v;
  const n = keys.length - 1;
  if (t >= keys[n].t) return keys[n].v;
  let i = 0;
  while (keys[i + 1].t <= t) i++;
  const [k0, k1] = [keys[i], keys[i + 1]];
  const dt = k1.t - k0.t;
  const u = (t - k0.t) / dt;
  if (v.interp !== 'smooth') return mix(k0.v, k1.v, (a, b) => a + (b - a) * u);
  const tangent = (j) => {
    if (j === 0 || j === n) return mix(keys[j].v, keys[j].v, () => 0);
    const span = keys[j + 1].t - keys[j - 1].t;
    return mix(keys[j + 1].v, keys[j - 1].v, (a, b) => (a - b) / span);
  };
  const [m0, m1] = [tangent(i), tangent(i + 1)];
  const u2 = u * u, u3 = u2 * u;
  const h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
  const p = mix(k0.v, k1.v, (a, b) => h00 * a + h01 * b);
  const m = mix(m0, m1, (a, b) => dt * (h10 * a + h11 * b));
  return mix(p, m, (a, b) => a + b);
}

// The latest key time anywhere in a document (0 when it has no tracks).
export function lastKeyTime(value) {
  if (isTrack(value)) return value.keys.reduce((t, k) => Math.max(t, k.t), 0);
  if (value === null || typeof value !== 'object') return 0;
  return Object.values(value).reduce((t, v) => Math.max(t, lastKeyTime(v)), 0);
}

// Every key time in a document, sorted, without repeats.
export function keyTimes(value, out = new Set()) {
  if (isTrack(value)) value.keys.forEach((k) => out.add(k.t));
  else if (value !== null && typeof value === 'object') Object.values(value).forEach((v) => keyTimes(v, out));
  return out;
}

export function createTimeline(ctx) {
  const slider = document.getElementById('time');
  const label = document.getElementById('time-label');
  const play = document.getElementById('play');
  const fpsInput = document.getElementById('fps');
  const duration = document.getElementById('duration');
  const setKey = document.getElementById('set-key');
  let durationTouched = false;
  let dragging = false;
  let playing = null; // { start: performance.now() at t = 0 }
  let sentFrame = null;
  let queued = null;

  const fps = () => Math.max(1, Number(fpsInput.value) || 24);
  const frameOf = (t) => Math.round(t * fps());

  function show(t) {
    slider.value = String(t);
    label.textContent = `${t.toFixed(2)} s · frame ${frameOf(t)}`;
  }

  // Send the time (at most once per animation frame, the latest value).
  function sendTime(t) {
    ctx.ui.time = t;
    show(t);
    if (queued === null) {
      requestAnimationFrame(() => {
        // While scrubbing or playing, frames come at reduced resolution until it settles.
        ctx.send({ type: 'time', t: queued, interactive: dragging || playing !== null });
        queued = null;
      });
    }
    queued = t;
  }

  function setRange(T) {
    slider.max = String(T);
    slider.step = String(1 / fps());
  }

  slider.addEventListener('pointerdown', () => (dragging = true));
  slider.addEventListener('pointerup', () => (dragging = false));
  slider.addEventListener('input', () => sendTime(Number(slider.value)));
  slider.addEventListener('change', () => (dragging = false));
  fpsInput.addEventListener('change', () => setRange(Number(slider.max)));
  duration.addEventListener('change', () => {
    durationTouched = true;
    setRange(Math.max(0.01, Number(duration.value) || 1));
  });

  function tick(now) {
    if (!playing) return;
    const T = Number(slider.max);
    const t = ((now - playing.start) / 1000) % Math.max(T, 1e-3);
    const frame = frameOf(t);
    if (frame !== sentFrame) {
      sentFrame = frame;
      sendTime(Math.min(frame / fps(), T));
    }
    requestAnimationFrame(tick);
  }

  play.addEventListener('click', () => {
    if (playing) {
      playing = null;
      play.textContent = 'Play';
      play.setAttribute('aria-pressed', 'false');
      return;
    }
    playing = { start: performance.now() - ctx.ui.time * 1000 };
    sentFrame = null;
    play.textContent = 'Pause';
    play.setAttribute('aria-pressed', 'true');
    requestAnimationFrame(tick);
  });

  setKey.addEventListener('click', () => {
    const target = ctx.translateTarget();
    if (target.error) {
      ctx.showError(target.error);
      return;
    }
    ctx.op({ kind: 'set_key', path: target.path, t: ctx.ui.time, value: target.value });
  });

  // Key times show as ticks on the slider; their converged previews are cached by the server,
  // so scrubbing onto one shows it at once.
  const ticks = document.getElementById('key-times');
  function markKeys(doc) {
    const times = [...keyTimes(doc)].sort((a, b) => a - b);
    ticks.replaceChildren(...times.map((t) => Object.assign(document.createElement('option'), { value: String(t) })));
  }

  function update(state) {
    markKeys(state.document);
    if (!durationTouched) {
      const T = Math.max(lastKeyTime(state.document), 4);
      duration.value = String(T);
      setRange(T);
    }
    if (!dragging && !playing && queued === null && typeof state.time === 'number') {
      ctx.ui.time = state.time;
      show(state.time);
    }
    refresh();
  }

  // "set key" is there for an edit with a translate.
  function refresh() {
    setKey.disabled = !ctx.translateTarget().path;
  }

  show(0);
  return { update, refresh, get playing() { return playing !== null; } };
}
