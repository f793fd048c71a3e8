// The editor page: connects the protocol client to the preview, the 3D view, the side panel
// and the timeline; undo/redo, save and revert; the status line and the error banner.

import { connect } from './protocol.js';
import { createView } from './view.js';
import { createPanels } from './panels.js';
import { createTimeline } from './timeline.js';
import { createView3d } from './view3d.js';

const $ = (id) => document.getElementById(id);
const client = connect();

// What the modules share: the last server state and what this page has chosen.
const ctx = {
  state: null,
  stats: null,
  connected: false,
  savedPath: null,
  lastFrame: { generation: 0, revision: 0, iterations: 0, width: 0, height: 0 },
  ui: {
    selection: null, // { kind, points, object, marks, region }
    side: document.querySelector('input[name=side]:checked').value,
    rank: document.querySelector('input[name=rank]:checked').value,
    top: Number($('top').value) || 10,
    selectedEdit: null,
    time: 0,
    query: 'region', // what `select` ranks: the selected region, or `objects` in order
    objects: [],
  },
  send: (msg) => client.send(msg),
  op: (op) => client.send({ type: 'op', op }),
  select() {
    const { selection, side, rank, top, query, objects } = ctx.ui;
    if (query === 'objects') ctx.send({ type: 'select', objects, side, rank, top });
    else if (selection) ctx.send({ type: 'select', region: selection.region, side, rank, top });
  },
  showError,
  translateTarget: () => panels.translateTarget(),
  onSelectEdit: () => { timeline.refresh(); view.redraw(); view3d.refresh(); },
  highlight: (index) => {
    if (index === null) view.clearHighlight();
    else ctx.send({ type: 'highlight', index });
  },
};

const view = createView(ctx);
const panels = createPanels(ctx);
const timeline = createTimeline(ctx);
const view3d = createView3d(ctx);

window.pathspace = {
  get state() { return ctx.state; },
  get lastFrame() { return ctx.lastFrame; },
  // The last preview's RGBA8 pixels, as sent (what `pathspace render` writes at the same
  // seed and iterations, for the browser test).
  get lastPixels() { return ctx.lastPixels; },
  send: ctx.send,
  ctx,
  // The 3D view's state and the test's handles on it (view3d.js).
  view3d: view3d.hooks,
};

// ---- status and errors ----

function renderStatus() {
  const status = $('status');
  const parts = [ctx.connected ? 'connected' : 'disconnected'];
  const s = ctx.stats;
  if (s) {
    parts.push(`generation ${s.generation}`, `${s.iterations} iterations`);
    if (typeof s.ms_per_iteration === 'number') parts.push(`${s.ms_per_iteration.toFixed(1)} ms/iteration`);
    if (s.cached) parts.push('cached');
  }
  if (ctx.state) {
    parts.push(ctx.state.dirty ? 'unsaved changes' : ctx.savedPath ? `saved to ${ctx.savedPath}` : 'saved');
    status.dataset.dirty = String(Boolean(ctx.state.dirty));
  }
  status.dataset.connected = String(ctx.connected);
  if (s) status.dataset.generation = String(s.generation);
  status.textContent = parts.join(' · ');
}

function showError(message) {
  $('error-message').textContent = message;
  $('error').hidden = false;
}

function dismissError() {
  $('error').hidden = true;
  $('error-message').textContent = '';
}

$('error-dismiss').addEventListener('click', dismissError);

// ---- messages ----

client.on('open', () => { ctx.connected = true; renderStatus(); });
client.on('close', () => { ctx.connected = false; view.onClose(); view3d.onClose(); renderStatus(); });

client.on('state', (state) => {
  ctx.state = state;
  timeline.update(state);
  view.update(state);
  panels.update(state);
  view3d.update(state);
  $('undo').disabled = !state.can_undo;
  $('redo').disabled = !state.can_redo;
  renderStatus();
});

client.on('stats', (stats) => { ctx.stats = stats; renderStatus(); });

client.on('frame', (frame) => {
  view.drawFrame(frame);
  const { generation, revision, iterations, width, height } = frame;
  ctx.lastFrame = { generation, revision, iterations, width, height };
  ctx.lastPixels = frame.pixels;
});

client.on('highlight', (frame) => view.showHighlight(frame));

client.on('picked', (msg) => view.onPicked(msg));
client.on('ranking', (msg) => { panels.showRanking(msg); view3d.onRanking(msg); });
client.on('meshes', (msg) => view3d.onMeshes(msg));
client.on('bundles', (msg) => view3d.onBundles(msg));
client.on('saved', (msg) => { ctx.savedPath = msg.path; renderStatus(); });
client.on('client_error', (msg) => showError(msg.message));
client.on('error', (msg) => {
  if (view.onError(msg) || view3d.onError(msg) || panels.claimError(msg)) return;
  showError(msg.request ? `${msg.request}: ${msg.message}` : msg.message);
});

// ---- commands ----

// Commit a text field being typed in (its `change` sends its op first).
function commitTyping() {
  const a = document.activeElement;
  if (a instanceof HTMLInputElement) a.blur();
}

const commands = {
  undo: () => ctx.send({ type: 'undo' }),
  redo: () => ctx.send({ type: 'redo' }),
  save: () => { commitTyping(); ctx.send({ type: 'save' }); },
  revert: () => ctx.send({ type: 'revert' }),
};
for (const [id, run] of Object.entries(commands)) $(id).addEventListener('click', run);

const typing = (t) => t instanceof HTMLTextAreaElement
  || (t instanceof HTMLInputElement && (t.type === 'text' || t.type === 'number'));

window.addEventListener('keydown', (e) => {
  if (e.key === 'Escape') return dismissError();
  if (!(e.ctrlKey || e.metaKey) || e.altKey) return;
  const key = e.key.toLowerCase();
  if (key === 's') {
    e.preventDefault();
    commands.save();
  } else if ((key === 'z' || key === 'y') && !typing(e.target)) {
    e.preventDefault();
    if (key === 'y' || e.shiftKey) commands.redo();
    else commands.undo();
  }
});

renderStatus();
