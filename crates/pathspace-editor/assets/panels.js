// The side panel: render settings, the ranking of the selection's path classes (with buttons
// that turn an entry into an edit), the edit stack, and a form for the selected edit.

import { evaluate, isTrack } from './timeline.js';

const PRESETS = new Set(['light_link', 'shadow_link', 'shadow_proxy']);
const TYPE_LABEL = { retarget: 'retarget', color: 'colour', proxy: 'proxy', light_link: 'light link', shadow_link: 'shadow link', shadow_proxy: 'shadow proxy' };
const MOVABLE = new Set(['retarget', 'proxy', 'shadow_proxy']);

// A small DOM builder: el('button', { class: 'up', onclick }, 'text').
function el(tag, props = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (v === undefined || v === null) continue;
    if (k.startsWith('on')) node.addEventListener(k.slice(2), v);
    else if (k === 'class') node.className = v;
    else if (k === 'style') node.style.cssText = v;
    else if (k in node && k !== 'list') node[k] = v;
    else if (v !== false) node.setAttribute(k, v === true ? '' : v);
  }
  node.append(...children.filter((c) => c !== null && c !== undefined));
  return node;
}

const at = (obj, path) => path.split('.').reduce((o, k) => (o == null ? undefined : o[k]), obj);
const rgb = (v, fallback) => (Array.isArray(v) ? v : [v ?? fallback, v ?? fallback, v ?? fallback]);
const fmt = (x) => (typeof x === 'number' ? String(Math.round(x * 1e4) / 1e4) : '');

// Object and light names in a ranking expression (canonical Heckbert notation: `L_key`,
// `S^T_glass+`, `X_floor@P`, `D_{a name}`; negated sets are skipped).
export function namesIn(expression, objects = []) {
  const byId = (n) => objects.find((o) => String(o.id) === n)?.name ?? n;
  const found = { light: null, objects: [] };
  const re = /(\[[A-Z]+\]|[LSDGXE])(?:\^[RT])?_(!?)(\{[^}]*\}|[A-Za-z0-9_]+)/g;
  for (const [, kind, negated, raw] of expression.matchAll(re)) {
    if (negated) continue;
    const name = byId(raw.startsWith('{') ? raw.slice(1, -1) : raw);
    if (kind === 'L') found.light = found.light ?? name;
    else if (!found.objects.includes(name)) found.objects.push(name);
  }
  return found;
}

export function createPanels(ctx) {
  const $ = (id) => document.getElementById(id);
  const rankingList = $('ranking');
  const editsList = $('edits');
  const form = $('edit-form');
  const filterErrors = new Map(); // edit index → { text, message }: a filter the server refused
  let pendingFilter = null; // { index, text } of a filter `set` awaiting its answer
  let dragFrom = null;
  const doc = () => ctx.state?.document ?? { version: 1 };
  const editsOf = () => doc().edits ?? [];

  // ---- settings ----

  const settingInputs = { integrator: $('integrator'), exposure: $('exposure'), tonemap: $('tonemap'), scale: $('scale'), iterations: $('iterations') };
  for (const [key, input] of Object.entries(settingInputs)) {
    const numeric = key === 'exposure' || key === 'scale' || key === 'iterations';
    input.addEventListener(key === 'exposure' ? 'input' : 'change', () => {
      if (key === 'exposure') $('exposure-value').textContent = `${Number(input.value).toFixed(1)} EV`;
      ctx.send({ type: 'settings', [key]: numeric ? Number(input.value) : input.value });
    });
  }

  function updateSettings(settings = {}) {
    for (const [key, input] of Object.entries(settingInputs)) {
      if (settings[key] === undefined || (key === 'exposure' && document.activeElement === input)) continue;
      input.value = String(settings[key]);
    }
    $('exposure-value').textContent = `${Number(settingInputs.exposure.value).toFixed(1)} EV`;
  }

  // ---- ranking ----

  for (const input of document.querySelectorAll('input[name=rank], input[name=side]')) {
    input.addEventListener('change', () => {
      ctx.ui[input.name] = input.value;
      if (ctx.ui.selection) ctx.select();
    });
  }
  $('top').addEventListener('change', () => {
    ctx.ui.top = Math.max(1, Math.min(100, Number($('top').value) || 10));
    if (ctx.ui.selection) ctx.select();
  });

  function showRanking(msg) {
    const entries = msg.entries ?? [];
    $('ranking-info').textContent = entries.length
      ? `${entries.length} classes${msg.photons ? ` · ${msg.photons} records` : ''} · ${ctx.ui.side} side, by ${ctx.ui.rank}`
      : 'no path classes in the selection';
    ctx.highlight(null);
    rankingList.replaceChildren(...entries.map(rankEntry));
  }

  // Objects in the order light (or the eye) meets them: a ranking without a region.
  $('objects-order').addEventListener('change', (ev) => {
    const objects = ev.target.value.split(',').map((x) => x.trim()).filter(Boolean);
    ctx.ui.query = objects.length ? 'objects' : 'region';
    ctx.ui.objects = objects;
    ctx.select();
  });

  function rankEntry(entry, i) {
    const share = (100 * (entry.share ?? 0)).toFixed(1);
    const action = (name, label) => el('button', { type: 'button', 'data-action': name, onclick: () => fromEntry(name, entry) }, label);
    const discrimination = ctx.ui.rank === 'discrimination' && typeof entry.discrimination === 'number'
      ? el('span', { class: 'discrimination', title: 'flux inside / flux in the enlarged region' }, `disc. ${entry.discrimination.toFixed(2)}`)
      : null;
    return el('li', {
      class: 'rank-entry', 'data-index': i, 'data-expression': entry.expression,
      title: 'hover: where this class lands',
      onmouseenter: () => ctx.highlight(i),
      onmouseleave: () => ctx.highlight(null),
    },
      el('div', { class: 'rank-head' },
        el('span', { class: 'share' }, `${share} %`),
        el('span', { class: `reliability ${entry.reliable ? 'reliable' : 'unreliable'}`, title: entry.reliable ? 'enough records to trust' : 'too few records to trust' },
          entry.reliable ? '✓ reliable' : '⚠ few records'),
        el('span', { class: 'photons' }, `${entry.photons} photons`),
        discrimination),
      el('div', { class: 'share-bar', style: `--share: ${Math.min(100, Number(share))}%` }),
      el('div', { class: 'description' }, entry.description ?? ''),
      el('code', { class: 'expression' }, entry.expression),
      el('div', { class: 'rank-actions' },
        action('retarget', 'retarget'), action('colour', 'colour'), action('proxy', 'proxy'),
        action('light_link', 'light link'), action('shadow_link', 'shadow link')));
  }

  // A region name for the selection: `P` (the name ranking expressions use) unless the
  // document's `P` is a different region, which would move other edits; then P2, P3, …
  function regionName(region) {
    const regions = doc().regions ?? {};
    const same = (name) => JSON.stringify(regions[name]) === JSON.stringify(region);
    if (!regions.P || same('P')) return 'P';
    for (let n = 2; ; n++) if (!regions[`P${n}`] || same(`P${n}`)) return `P${n}`;
  }

  function fromEntry(action, entry) {
    const sel = ctx.ui.selection;
    const names = namesIn(entry.expression, ctx.state?.scene?.objects);
    const object = names.objects[0] ?? sel?.object ?? null;
    const short = (s) => (s.length > 48 ? `${s.slice(0, 47)}…` : s);
    let filter = entry.expression;
    let region = null;
    if (action === 'retarget' || (!action.endsWith('_link') && /@P\b/.test(filter))) {
      if (!sel) return ctx.showError('select a region in the preview first (click, or shift-drag)');
      region = regionName(sel.region);
      filter = filter.replace(/@P\b/g, `@${region}`);
    }
    let edit;
    switch (action) {
      case 'retarget':
        edit = { name: short(`move ${entry.description}`), type: 'retarget', filter, side: ctx.ui.side, mode: 'region', region, transform: { translate: [0, 0, 0] } };
        break;
      case 'colour':
        edit = { name: short(`colour ${entry.description}`), type: 'color', filter, scale: [1, 1, 1], offset: [0, 0, 0], hue: 0, saturation: 1 };
        break;
      case 'proxy':
        if (!object) return ctx.showError(`'${entry.expression}' names no object to proxy`);
        edit = { name: short(`proxy of ${object}`), type: 'proxy', filter, object, transform: { translate: [0, 0, 0] } };
        break;
      case 'light_link':
      case 'shadow_link':
        if (!names.light) return ctx.showError(`'${entry.expression}' names no light (a link needs L_name)`);
        if (!object) return ctx.showError(`'${entry.expression}' names no object to link`);
        edit = action === 'light_link'
          ? { name: `${names.light} does not light ${object}`, type: 'light_link', light: names.light, object }
          : { name: `${object} casts no shadow from ${names.light}`, type: 'shadow_link', light: names.light, object };
        break;
      default:
        return;
    }
    if (region && JSON.stringify(doc().regions?.[region]) !== JSON.stringify(sel.region)) {
      ctx.op({ kind: 'set_region', name: region, region: sel.region });
    }
    const index = editsOf().length;
    filterErrors.clear();
    ctx.ui.selectedEdit = index;
    ctx.op({ kind: 'insert_edit', index, edit });
  }

  // ---- the edit stack ----

  function presetFilter(e) {
    if (e.type === 'light_link') return `L_${e.light} X_${e.object}`;
    if (e.type === 'shadow_link') return `L_${e.light}`;
    if (e.type === 'shadow_proxy') return `L X_!${e.object} E`;
    return e.filter ?? '';
  }

  function structural(op) {
    filterErrors.clear();
    ctx.op(op);
  }

  function move(from, to) {
    if (from === to || to < 0 || to >= editsOf().length) return;
    if (ctx.ui.selectedEdit === from) ctx.ui.selectedEdit = to;
    structural({ kind: 'move_edit', from, to });
  }

  function editEntry(e, i, all) {
    const failed = filterErrors.get(i);
    const preset = PRESETS.has(e.type);
    const setField = (key, value) => ctx.op({ kind: 'set', path: `edits[${i}].${key}`, value });
    const filter = el('input', {
      class: `filter${failed ? ' invalid' : ''}`, type: 'text', spellcheck: false,
      value: failed ? failed.text : presetFilter(e),
      readOnly: preset, title: preset ? 'fixed by the preset' : `syntax: ${e.syntax ?? 'heckbert'}`,
      'aria-label': 'filter',
      onchange: (ev) => {
        filterErrors.delete(i);
        pendingFilter = { index: i, text: ev.target.value };
        setField('filter', ev.target.value);
      },
    });
    const li = el('li', {
      class: `edit-entry${i === ctx.ui.selectedEdit ? ' selected' : ''}${e.enabled === false ? ' disabled' : ''}`,
      'data-index': i, 'data-type': e.type,
      onfocusin: () => selectEdit(i),
      onclick: (ev) => { if (!ev.target.closest('button')) selectEdit(i); },
      ondragover: (ev) => { if (dragFrom !== null) { ev.preventDefault(); li.classList.add('drop-target'); } },
      ondragleave: () => li.classList.remove('drop-target'),
      ondrop: (ev) => { ev.preventDefault(); li.classList.remove('drop-target'); if (dragFrom !== null) move(dragFrom, i); dragFrom = null; },
    },
    el('div', { class: 'edit-row' },
      el('span', {
        class: 'handle', draggable: 'true', title: 'drag to reorder',
        ondragstart: (ev) => { dragFrom = i; ev.dataTransfer.effectAllowed = 'move'; ev.dataTransfer.setData('text/plain', String(i)); ev.dataTransfer.setDragImage(li, 12, 12); },
        ondragend: () => (dragFrom = null),
      }, '⠿'),
      el('input', { class: 'enabled', type: 'checkbox', checked: e.enabled !== false, title: 'enabled', 'aria-label': 'enabled', onchange: (ev) => setField('enabled', ev.target.checked) }),
      el('input', { class: 'name', type: 'text', value: e.name ?? '', placeholder: `edit edits[${i}]`, 'aria-label': 'name', onchange: (ev) => setField('name', ev.target.value) }),
      el('span', { class: 'type' }, TYPE_LABEL[e.type] ?? e.type),
      el('button', { type: 'button', class: 'up', title: 'move up', disabled: i === 0, onclick: () => move(i, i - 1) }, '↑'),
      el('button', { type: 'button', class: 'down', title: 'move down', disabled: i === all.length - 1, onclick: () => move(i, i + 1) }, '↓'),
      el('button', { type: 'button', class: 'delete', title: 'delete', onclick: () => { if (ctx.ui.selectedEdit === i) ctx.ui.selectedEdit = null; structural({ kind: 'remove_edit', index: i }); } }, '✕')),
    filter,
    failed ? el('div', { class: 'filter-error', role: 'alert' }, failed.message) : null);
    return li;
  }

  function selectEdit(i) {
    if (ctx.ui.selectedEdit === i) return;
    ctx.ui.selectedEdit = i;
    for (const li of editsList.children) li.classList.toggle('selected', Number(li.dataset.index) === i);
    renderForm();
    ctx.onSelectEdit?.();
  }

  // Re-rendering keeps the focused text field, its caret and what is typed in it.
  function keepFocus(container, key, render) {
    const a = document.activeElement;
    const kept = container.contains(a) && a.tagName === 'INPUT' ? { key: key(a), value: a.value, type: a.type, start: a.selectionStart, end: a.selectionEnd } : null;
    render();
    if (!kept || !kept.key) return;
    const b = container.querySelector(kept.key);
    if (!b) return;
    b.focus();
    if (kept.type === 'text' || kept.type === 'number') b.value = kept.value;
    if (kept.type === 'text') b.setSelectionRange(kept.start, kept.end);
  }

  function renderEdits() {
    const edits = editsOf();
    if (ctx.ui.selectedEdit !== null && ctx.ui.selectedEdit >= edits.length) ctx.ui.selectedEdit = null;
    const key = (a) => {
      const li = a.closest('.edit-entry');
      return li ? `.edit-entry[data-index="${li.dataset.index}"] input.${a.classList[0]}` : null;
    };
    keepFocus(editsList, key, () => {
      editsList.replaceChildren(...edits.map(editEntry));
      if (edits.length === 0) editsList.append(el('li', { class: 'empty' }, 'no edits: select a region and use a ranked path class'));
    });
    renderForm();
  }

  // ---- the selected edit's parameters ----

  // Set a parameter: a new key at the current time where it is a track, else a new value.
  function setParam(i, tail, value) {
    const path = `edits[${i}].${tail}`;
    if (isTrack(at(editsOf()[i], tail))) ctx.op({ kind: 'set_key', path, t: ctx.ui.time, value });
    else ctx.op({ kind: 'set', path, value });
  }

  function numbers(i, tail, labels, values, prefix) {
    const keyed = isTrack(at(editsOf()[i], tail));
    const inputs = labels.map((l, k) => el('input', {
      type: 'number', step: 'any', id: `${prefix}-${l}`, 'data-field': tail, value: fmt(values[k]), 'aria-label': `${tail} ${l}`,
    }));
    const commit = () => {
      const v = inputs.map((n) => Number(n.value));
      if (v.some((x) => !Number.isFinite(x)) || inputs.some((n) => n.value === '')) return;
      setParam(i, tail, v.length === 1 ? v[0] : v);
    };
    inputs.forEach((n) => n.addEventListener('change', commit));
    const key = el('button', {
      type: 'button', class: `key${keyed ? ' on' : ''}`, 'data-field': tail,
      title: `set a key of ${tail} at t = ${ctx.ui.time.toFixed(2)} s`,
      onclick: () => {
        const v = inputs.map((n) => Number(n.value));
        if (v.some((x) => !Number.isFinite(x))) return ctx.showError(`${tail}: not a number`);
        ctx.op({ kind: 'set_key', path: `edits[${i}].${tail}`, t: ctx.ui.time, value: v.length === 1 ? v[0] : v });
      },
    }, '◆');
    return el('label', { class: 'param' }, el('span', {}, tail.split('.').pop(), keyed ? el('em', { class: 'keyed', title: 'a keyframe track: changes set a key at the current time' }, ' keyed') : null), ...inputs, key);
  }

  function choice(i, field, options, current) {
    const select = el('select', { id: `param-${field}`, onchange: (ev) => ctx.op({ kind: 'set', path: `edits[${i}].${field}`, value: ev.target.value }) },
      ...options.map((o) => el('option', { value: o, selected: o === current }, o)));
    return el('label', { class: 'param' }, el('span', {}, field), select);
  }

  // The anchor: the source region's centre, an object's origin, or a point.
  function anchorSelect(i, e) {
    const a = e.anchor ?? 'region';
    const objects = ctx.state?.scene?.objects ?? [];
    const current = a === 'region' ? 'region' : a.object !== undefined ? `object:${a.object}` : 'point';
    const set = (value) => ctx.op({ kind: 'set', path: `edits[${i}].anchor`, value });
    const select = el('select', {
      id: 'param-anchor',
      onchange: (ev) => {
        const v = ev.target.value;
        if (v === 'region') set('region');
        else if (v === 'point') {
          const h = ctx.state?.handles?.find((x) => x.edit === i);
          set(h ? h.anchor.world.map((x) => Math.round(x * 1e4) / 1e4) : [0, 0, 0]);
        } else set({ object: v.slice(7) });
      },
    },
    el('option', { value: 'region', selected: current === 'region', disabled: !e.region }, 'region centre'),
    el('option', { value: 'point', selected: current === 'point' }, 'point'),
    ...objects.map((o) => el('option', { value: `object:${o.name}`, selected: current === `object:${o.name}` }, `origin of ${o.name}`)));
    const rows = [el('label', { class: 'param' }, el('span', {}, 'anchor'), select)];
    if (current === 'point') rows.push(numbers(i, 'anchor', ['x', 'y', 'z'], rgb(evaluate(a, ctx.ui.time), 0), 'anchor'));
    return rows;
  }

  function bendRows(i, e) {
    const t = ctx.ui.time;
    const toggle = el('input', {
      type: 'checkbox', id: 'param-bend', checked: Boolean(e.bend), 'aria-label': 'bend',
      onchange: (ev) => {
        if (!ev.target.checked) return ctx.op({ kind: 'set', path: `edits[${i}]`, value: withoutKey(e, 'bend') });
        // The control point starts half-way, lifted: a visible arc to drag from.
        const h = ctx.state?.handles?.find((x) => x.edit === i);
        const [a, b] = h ? [h.anchor.world, h.target.world] : [[0, 0, 0], [0, 0, 0]];
        const lift = Math.max(0.25, 0.5 * Math.hypot(...b.map((x, k) => x - a[k])));
        const control = a.map((x, k) => Math.round(((x + b[k]) / 2 + (k === 1 ? lift : 0)) * 1e4) / 1e4);
        ctx.op({ kind: 'set', path: `edits[${i}].bend`, value: { control, segments: 8 } });
      },
    });
    const rows = [el('label', { class: 'param' }, el('span', {}, 'bend'), toggle)];
    if (e.bend) {
      rows.push(numbers(i, 'bend.control', ['x', 'y', 'z'], rgb(evaluate(e.bend.control, t), 0), 'control'));
      const seg = el('input', { type: 'number', id: 'param-segments', min: 1, max: 256, step: 1, value: e.bend.segments ?? 8, 'aria-label': 'bend segments' });
      seg.addEventListener('change', () => ctx.op({ kind: 'set', path: `edits[${i}].bend.segments`, value: Math.round(Number(seg.value)) }));
      rows.push(el('label', { class: 'param' }, el('span', {}, 'segments'), seg));
    }
    return rows;
  }

  const withoutKey = (obj, key) => Object.fromEntries(Object.entries(obj).filter(([k]) => k !== key));

  function objectSelect(i, field, current) {
    const objects = ctx.state?.scene?.objects ?? [];
    const names = objects.map((o) => o.name);
    if (current !== undefined && !names.includes(String(current))) names.unshift(String(current));
    const select = el('select', { id: `param-${field}`, onchange: (ev) => setParam(i, field, ev.target.value) },
      ...names.map((n) => el('option', { value: n, selected: n === String(current) }, `${n}${objects.find((o) => o.name === n)?.kind === 'light' ? ' (light)' : ''}`)));
    return el('label', { class: 'param' }, el('span', {}, field), select);
  }

  function renderForm() {
    const i = ctx.ui.selectedEdit;
    const e = i === null ? null : editsOf()[i];
    const t = ctx.ui.time;
    if (!e) {
      form.replaceChildren(el('p', { class: 'hint' }, 'select an edit to change its parameters'));
      return;
    }
    const rows = [el('h3', {}, `edits[${i}] · ${TYPE_LABEL[e.type] ?? e.type}`)];
    if (e.type === 'retarget') {
      rows.push(el('p', { class: 'hint' }, `${e.side ?? 'light'} side${e.region ? ` · region ${e.region}` : ''} · drag the target on the preview`));
      rows.push(choice(i, 'mode', ['region', 'all'], e.mode ?? 'region'));
      rows.push(...anchorSelect(i, e));
    }
    if (e.type === 'light_link' || e.type === 'shadow_link') rows.push(objectSelect(i, 'light', e.light));
    if (e.type === 'light_link' || e.type === 'shadow_link' || e.type === 'proxy' || e.type === 'shadow_proxy') rows.push(objectSelect(i, 'object', e.object));
    if (MOVABLE.has(e.type)) {
      rows.push(numbers(i, 'transform.translate', ['x', 'y', 'z'], rgb(evaluate(at(e, 'transform.translate'), t), 0), 'translate'));
      rows.push(numbers(i, 'transform.rotate', ['x', 'y', 'z'], rgb(evaluate(at(e, 'transform.rotate'), t), 0), 'rotate'));
      rows.push(numbers(i, 'transform.scale', ['x', 'y', 'z'], rgb(evaluate(at(e, 'transform.scale'), t), 1), 'scale'));
    }
    if (e.type === 'retarget') rows.push(...bendRows(i, e));
    if (e.type === 'color') {
      rows.push(numbers(i, 'scale', ['r', 'g', 'b'], rgb(evaluate(e.scale, t), 1), 'scale'));
      rows.push(numbers(i, 'offset', ['r', 'g', 'b'], rgb(evaluate(e.offset, t), 0), 'offset'));
      rows.push(numbers(i, 'hue', ['deg'], [evaluate(e.hue, t) ?? 0], 'hue'));
      rows.push(numbers(i, 'saturation', ['factor'], [evaluate(e.saturation, t) ?? 1], 'saturation'));
    }
    keepFocus(form, (a) => (a.id ? `#${a.id}` : null), () => form.replaceChildren(...rows));
  }

  // The selected edit's translate, for "set key": its path and the form's value.
  function translateTarget() {
    const i = ctx.ui.selectedEdit;
    const e = i === null ? null : editsOf()[i];
    if (!e || !MOVABLE.has(e.type)) return { error: 'select a retarget or proxy edit to key its translate' };
    const fromForm = ['x', 'y', 'z'].map((l) => Number(document.getElementById(`translate-${l}`)?.value));
    const value = fromForm.every(Number.isFinite) ? fromForm : rgb(evaluate(at(e, 'transform.translate'), ctx.ui.time), 0);
    return { path: `edits[${i}].transform.translate`, value };
  }

  // ---- server answers ----

  // A refused filter is shown under its field (true); anything else is for the banner.
  function claimError(msg) {
    if (msg.request !== 'op' || !pendingFilter) return false;
    const pending = pendingFilter;
    pendingFilter = null;
    const m = /edits\[(\d+)\]\.filter/.exec(msg.message ?? '');
    if (m && Number(m[1]) !== pending.index) return false;
    filterErrors.set(pending.index, { text: pending.text, message: msg.message });
    renderEdits();
    return true;
  }

  function update(state) {
    if (pendingFilter && editsOf()[pendingFilter.index]?.filter === pendingFilter.text) pendingFilter = null;
    updateSettings(state.settings);
    renderEdits();
  }

  return { update, showRanking, claimError, translateTarget };
}
