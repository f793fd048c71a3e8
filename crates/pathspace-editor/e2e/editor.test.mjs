// End-to-end test of the editor as a person uses it: headless Chromium (Debian's `chromium`)
// driven through the page by playwright-core. Runs `pathspace edit` on the caustic box, clicks
// by the bunny's caustic and finds it ranked first (hovering it highlights where it lands),
// then makes the spot's pool of light a retarget, drags its target across the floor on the
// preview, undoes (the whole drag is one step), redoes, saves, and renders the saved document
// with `pathspace render --edits`: the same image as the editor's frame at the same iterations.
// PATHSPACE_BIN: the binary (default target/debug/pathspace, which `cargo test --workspace`
// builds); CHROMIUM: the browser (default /usr/bin/chromium); PATHSPACE_SCREENSHOTS=1 rewrites
// docs/editor*.png.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { PNG } from 'pngjs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../../..');
const bin = process.env.PATHSPACE_BIN ?? path.join(root, 'target/debug/pathspace');
const W = 256, H = 192;

// The caustic box's camera (scenes/caustic-box.xml: lookat, fov 50 along x), projecting a
// world point to preview pixels.
function project(p) {
  const o = [0.6, 1.7, 5.6], t = [-0.1, 0.7, 0], up = [0, 1, 0];
  const sub = (a, b) => a.map((x, i) => x - b[i]);
  const dot = (a, b) => a.reduce((s, x, i) => s + x * b[i], 0);
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => a.map((x) => x / Math.hypot(...a));
  const f = norm(sub(t, o)), r = norm(cross(f, up)), u = cross(r, f);
  const d = sub(p, o), z = dot(d, f);
  const tan = Math.tan((50 / 2) * Math.PI / 180);
  const x = dot(d, r) / z / tan, y = dot(d, u) / z / (tan * H / W);
  return [(x + 1) / 2 * W, (1 - y) / 2 * H];
}

async function startEditor(edits) {
  const server = spawn(bin, ['edit', 'scenes/caustic-box.xml', '--port', '0', '--width', String(W),
    '--height', String(H), '--edits', edits], { cwd: root, stdio: ['ignore', 'pipe', 'inherit'] });
  const url = await new Promise((resolve, reject) => {
    let out = '';
    server.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/http:\/\/[0-9.:]+\//);
      if (m) resolve(m[0]);
    });
    server.on('exit', (code) => reject(new Error(`pathspace edit exited with ${code}`)));
    setTimeout(() => reject(new Error('no URL printed')), 30000);
  });
  return { server, url };
}

// Mean luminance (0..255) of the canvas over a box of preview pixels.
async function canvasMean(page, [x0, y0, x1, y1]) {
  return page.evaluate(([x0, y0, x1, y1]) => {
    const c = document.querySelector('#preview');
    const d = c.getContext('2d').getImageData(x0, y0, x1 - x0, y1 - y0).data;
    let s = 0;
    for (let i = 0; i < d.length; i += 4) s += 0.2126 * d[i] + 0.7152 * d[i + 1] + 0.0722 * d[i + 2];
    return s / (d.length / 4);
  }, [x0, y0, x1, y1]);
}

// Wait until a frame shows the current state's revision and has `n` more iterations.
async function settled(page, n = 6) {
  await page.waitForFunction((n) => {
    const p = window.pathspace;
    return p.state && p.lastFrame.revision >= p.state.revision && p.lastFrame.iterations >= n;
  }, n, { timeout: 60000 });
}

test('select the bunny caustic, retarget it, undo, redo, save, render the saved document', async () => {
  const dir = mkdtempSync(path.join(tmpdir(), 'pathspace-e2e-'));
  const edits = path.join(dir, 'shot.edits.json');
  const { server, url } = await startEditor(edits);
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    args: ['--no-sandbox', '--disable-gpu'],
  });
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(url);
    await settled(page, 8);
    const box = await page.locator('#preview').boundingBox();
    const click = async ([x, y]) => {
      await page.locator('#preview').click({ position: { x: x * box.width / W, y: y * box.height / H } });
    };
    // The radius for the next click ('input' only: a 'change' would re-rank the current
    // selection at the new radius).
    const radius = async (r) => {
      await page.locator('#radius').fill(String(r));
      await page.locator('#radius').dispatchEvent('input');
    };
    const firstEntry = async (previous) => {
      await page.waitForFunction((previous) => {
        const e = document.querySelector('#ranking .rank-entry');
        return e && e.innerText !== previous;
      }, previous, { timeout: 60000 });
      return page.locator('#ranking .rank-entry').first().innerText();
    };
    // The bunny's caustic: most of it lies behind the bunny as the camera sees it, so click
    // the visible floor at its front edge and rank by discrimination (what is special here
    // compared with around it): the bunny caustic comes first.
    await radius(0.12);
    await page.locator('#rank-discrimination').check();
    await click(project([-0.6, 0, 0.45]));
    const caustic = await firstEntry('');
    const where = await page.locator('#selection').innerText();
    assert.match(caustic, /S\^T_glass_bunny/, `first entry: ${caustic} (selection: ${where})`);
    assert.match(caustic, /L_key_spot/, `first entry: ${caustic}`);
    if (process.env.PATHSPACE_SCREENSHOTS) {
      await page.screenshot({ path: path.join(root, 'docs/editor.png') });
    }
    // The spot's pool of light on the floor, by contribution: retarget it and drag it away.
    await page.locator('#rank-contribution').check();
    await radius(0.25);
    const pool = [0, 0, 0.7];
    await click(project(pool));
    await page.waitForFunction(() => /0\.69|0\.70|0\.71/.test(document.querySelector('#selection').innerText), null, { timeout: 30000 });
    const direct = await firstEntry(caustic);
    assert.match(direct, /L_key_spot X_floor@P/, `first entry: ${direct}`);
    // Hovering the entry overlays where the class lands: on the pool.
    await page.locator('#ranking .rank-entry').first().hover();
    await page.waitForFunction(() => {
      const o = document.querySelector('#overlay');
      const d = o.getContext('2d').getImageData(0, 0, o.width, o.height).data;
      let lit = 0;
      for (let i = 3; i < d.length; i += 4) if (d[i] > 200) lit++;
      return lit > 20;
    }, null, { timeout: 30000 });
    await page.locator('#ranking .rank-entry').first().locator('button[data-action=retarget]').click();
    await page.locator('#edits .edit-entry').first().waitFor();
    assert.equal(await page.locator('#edits .edit-entry').count(), 1);
    await settled(page);
    const [cx, cy] = project(pool);
    const patch = [Math.floor(cx) - 6, Math.floor(cy) - 4, Math.floor(cx) + 6, Math.floor(cy) + 4];
    const before = await canvasMean(page, patch);
    await page.locator('#edits .edit-entry').first().click();
    // Drag the target handle (at the pool) across the floor to x ≈ 0.6, in steps as a hand
    // would: each step is an op, the drag one undo step.
    await page.waitForFunction(() => window.pathspace.state?.handles?.length === 1, null, { timeout: 30000 });
    const screen = ([x, y]) => [box.x + x * box.width / W, box.y + y * box.height / H];
    const [sx, sy] = screen(project(pool));
    const [ex, ey] = screen(project([0.6, 0, 0.7]));
    await page.mouse.move(sx, sy);
    await page.mouse.down();
    await page.mouse.move(ex, ey, { steps: 8 });
    await page.mouse.up();
    await page.waitForFunction(() => {
      const t = window.pathspace.state?.document?.edits?.[0]?.transform?.translate;
      return Array.isArray(t) && Math.abs(t[0] - 0.6) < 0.06 && Math.abs(t[1]) < 0.02 && Math.abs(t[2]) < 0.06;
    }, null, { timeout: 30000 });
    await settled(page);
    const moved = await canvasMean(page, patch);
    if (process.env.PATHSPACE_SCREENSHOTS) {
      await page.screenshot({ path: path.join(root, 'docs/editor-retarget.png') });
    }
    const dbg = await page.evaluate(() => JSON.stringify({ doc: window.pathspace.state.document, frame: window.pathspace.lastFrame, rev: window.pathspace.state.revision }));
    assert.ok(moved < before * 0.8, `the light did not move: ${before} → ${moved} ${dbg}`);
    // Undo brings it back in one step (the drag), redo moves it again.
    const movedTo = await page.evaluate(() => window.pathspace.state.document.edits[0].transform.translate);
    await page.locator('#undo').click();
    await page.waitForFunction(() => JSON.stringify(window.pathspace.state.document.edits[0].transform.translate) === '[0,0,0]', null, { timeout: 30000 });
    await settled(page);
    const undone = await canvasMean(page, patch);
    assert.ok(undone > moved * 1.2, `undo did not bring it back: ${moved} → ${undone}`);
    await page.locator('#redo').click();
    await page.waitForFunction((t) => JSON.stringify(window.pathspace.state.document.edits[0].transform.translate) === JSON.stringify(t), movedTo, { timeout: 30000 });
    // Save: the file holds exactly the editor's document, and renders.
    await page.locator('#save').click();
    await page.waitForFunction(() => window.pathspace.state && window.pathspace.state.dirty === false, null, { timeout: 30000 });
    const saved = JSON.parse(readFileSync(edits, 'utf8'));
    const held = await page.evaluate(() => window.pathspace.state.document);
    assert.deepEqual(saved, held);
    // Stop the preview at N iterations: its frame is what `pathspace render` writes for the
    // saved document at the same seed and iterations, byte for byte.
    const N = 4;
    await page.locator('#iterations').fill(String(N));
    await page.locator('#iterations').dispatchEvent('change');
    await page.waitForFunction((n) => {
      const p = window.pathspace;
      return p.state?.settings?.iterations === n && p.lastFrame.revision >= p.state.revision && p.lastFrame.iterations === n;
    }, N, { timeout: 60000 });
    const frame = Buffer.from(await page.evaluate(() => Array.from(window.pathspace.lastPixels)));
    const out = path.join(dir, 'saved.png');
    const r = spawnSync(bin, ['render', 'scenes/caustic-box.xml', '--integrator', 'sppm', '--iterations', String(N),
      '--width', String(W), '--height', String(H), '--edits', edits, '-q', '-o', out], { cwd: root, encoding: 'utf8' });
    assert.equal(r.status, 0, r.stderr);
    const png = PNG.sync.read(readFileSync(out));
    assert.equal(png.width, W);
    let differing = 0;
    for (let i = 0; i < W * H; i++) {
      for (let c = 0; c < 3; c++) if (png.data[4 * i + c] !== frame[4 * i + c]) differing++;
    }
    assert.equal(differing, 0, `${differing} of ${W * H * 3} channel values differ from pathspace render's image`);
    assert.deepEqual(errors, [], 'no errors in the page');
  } finally {
    await browser.close();
    server.kill('SIGINT');
  }
});
