// End-to-end test of the editor's 3D view in headless Chromium (WebGL on SwiftShader): the
// scene's meshes load (one per shape), the bundles of a selection appear and hide per class
// (when the server sends `bundles`), and the gizmos are dragged with the real mouse on their
// axis handles — the retarget's target moves the spot's pool of light (document and preview;
// the drag is one undo step), and a shadow proxy's gizmo moves the Cornell box's shadow. The
// test finds where a gizmo axis is on the screen through `window.pathspace.view3d.handle`;
// the drag itself is mouse events, the path a person's drag takes.
// PATHSPACE_BIN, CHROMIUM, PATHSPACE_SCREENSHOTS=1 (rewrites docs/editor-3d*.png): as in
// editor.test.mjs.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../../..');
const bin = process.env.PATHSPACE_BIN ?? path.join(root, 'target/debug/pathspace');
const shots = Boolean(process.env.PATHSPACE_SCREENSHOTS);

// A lookat camera's projection of a world point to preview pixels (fov along `axis`).
function projector({ origin, target, up, fov, axis }, W, H) {
  return (p) => {
    const sub = (a, b) => a.map((x, i) => x - b[i]);
    const dot = (a, b) => a.reduce((s, x, i) => s + x * b[i], 0);
    const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    const norm = (a) => a.map((x) => x / Math.hypot(...a));
    const f = norm(sub(target, origin)), r = norm(cross(f, up)), u = cross(r, f);
    const d = sub(p, origin), z = dot(d, f);
    const t = Math.tan((fov / 2) * Math.PI / 180);
    const [tx, ty] = axis === 'x' ? [t, t * H / W] : [t * W / H, t];
    return [(dot(d, r) / z / tx + 1) / 2 * W, (1 - dot(d, u) / z / ty) / 2 * H];
  };
}

async function startEditor(scene, W, H, edits) {
  const server = spawn(bin, ['edit', scene, '--port', '0', '--width', String(W), '--height', String(H),
    '--edits', edits], { cwd: root, stdio: ['ignore', 'pipe', 'inherit'] });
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

async function withEditor(scene, W, H, run) {
  const dir = mkdtempSync(path.join(tmpdir(), 'pathspace-e2e3d-'));
  const { server, url } = await startEditor(scene, W, H, path.join(dir, 'shot.edits.json'));
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  try {
    const page = await browser.newPage({ viewport: { width: 1440, height: 820 } });
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(url);
    await run(page);
    assert.deepEqual(errors, [], 'no errors in the page');
  } finally {
    await browser.close();
    server.kill('SIGINT');
  }
}

// Mean luminance (0..255) of the preview over a box of preview pixels.
async function canvasMean(page, [x0, y0, x1, y1]) {
  return page.evaluate(([x0, y0, x1, y1]) => {
    const d = document.querySelector('#preview').getContext('2d').getImageData(x0, y0, x1 - x0, y1 - y0).data;
    let s = 0;
    for (let i = 0; i < d.length; i += 4) s += 0.2126 * d[i] + 0.7152 * d[i + 1] + 0.0722 * d[i + 2];
    return s / (d.length / 4);
  }, [x0, y0, x1, y1]);
}

async function settled(page, n = 6) {
  await page.waitForFunction((n) => {
    const p = window.pathspace;
    return p.state && p.lastFrame.revision >= p.state.revision && p.lastFrame.iterations >= n;
  }, n, { timeout: 60000 });
}

// Open the split view and wait for the meshes; check one arrives per shape.
async function open3d(page) {
  await page.locator('.view-tabs button[data-layout=split]').click();
  await page.waitForFunction(() => window.pathspace.view3d.ready, null, { timeout: 30000 });
  const { meshes, objects } = await page.evaluate(() => ({
    meshes: window.pathspace.view3d.meshes,
    objects: window.pathspace.state.scene.objects,
  }));
  return { meshes, shapes: objects.filter((o) => o.kind === 'shape').length };
}

// Drag the gizmo's `axis` handle with the mouse by `units` world units along the axis.
async function dragAxis(page, axis, units) {
  const h = await page.evaluate((axis) => window.pathspace.view3d.handle(axis), axis);
  await page.mouse.move(h.on.x, h.on.y);
  await page.waitForFunction((axis) => window.pathspace.view3d.gizmo?.axis === axis, axis, { timeout: 5000 }).catch(async (e) => {
    const g = await page.evaluate(() => JSON.stringify(window.pathspace.view3d.gizmo));
    await page.screenshot({ path: path.join(tmpdir(), 'pathspace-e2e3d-axis.png') });
    throw new Error(`no gizmo axis ${axis} under the mouse at ${JSON.stringify(h)}: ${g}`, { cause: e });
  });
  await page.mouse.down();
  const to = { x: h.on.x + (h.unit.x - h.center.x) * units, y: h.on.y + (h.unit.y - h.center.y) * units };
  await page.mouse.move(to.x, to.y, { steps: 12 });
  await page.mouse.up();
}

test('3D view: meshes, bundles of a selection, the retarget gizmo moves the pool of light', async (t) => {
  const W = 192, H = 144;
  const project = projector({ origin: [0.6, 1.7, 5.6], target: [-0.1, 0.7, 0], up: [0, 1, 0], fov: 50, axis: 'x' }, W, H);
  await withEditor('scenes/caustic-box.xml', W, H, async (page) => {
    await settled(page, 4);
    const { meshes, shapes } = await open3d(page);
    assert.equal(meshes.shapes, shapes, 'one mesh per shape');
    assert.ok(meshes.triangles > 10000, `the bunny is there: ${meshes.triangles} triangles`);
    // The spot's pool of light on the floor: select it on the preview.
    const box = await page.locator('#preview').boundingBox();
    const pool = [0, 0, 0.7];
    const [px, py] = project(pool);
    await page.locator('#radius').fill('0.25');
    await page.locator('#radius').dispatchEvent('input');
    await page.locator('#preview').click({ position: { x: px * box.width / W, y: py * box.height / H } });
    await page.waitForFunction(() => /L_key_spot X_floor@P/.test(document.querySelector('#ranking .rank-entry')?.innerText ?? ''), null, { timeout: 60000 });
    // Bundles of the selection, per class; hiding a class hides its lines.
    await page.waitForFunction(() => {
      const b = window.pathspace.view3d.bundles;
      return b.supported === false || b.curves > 0;
    }, null, { timeout: 30000 });
    const bundles = await page.evaluate(() => window.pathspace.view3d.bundles);
    if (bundles.supported === false) {
      t.diagnostic('bundles: the server answers no `bundles` message yet; their checks are skipped');
      assert.match(await page.locator('#bundle-legend').innerText(), /does not send them yet/);
    } else {
      assert.ok(bundles.drawn.length > 0, JSON.stringify(bundles));
      if (shots) await page.screenshot({ path: path.join(root, 'docs/editor-3d-bundles.png') });
      // Hiding a class hides its lines, also across the refreshes while records accumulate.
      const k = bundles.drawn[0];
      const first = page.locator(`#bundle-classes input[data-class="${k}"]`);
      await first.uncheck();
      assert.ok(!(await page.evaluate(() => window.pathspace.view3d.bundles.drawn)).includes(k), `class ${k} hidden`);
      await page.waitForTimeout(1500);
      assert.ok(!(await page.evaluate(() => window.pathspace.view3d.bundles.drawn)).includes(k), `class ${k} stays hidden`);
      await page.locator(`#bundle-classes input[data-class="${k}"]`).check();
      await page.waitForFunction((k) => window.pathspace.view3d.bundles.drawn.includes(k), k, { timeout: 10000 });
    }
    // Retarget the pool, select the edit: the gizmo sits on its target.
    await page.locator('#ranking .rank-entry').first().locator('button[data-action=retarget]').click();
    await page.locator('#edits .edit-entry').first().waitFor();
    await page.locator('#edits .edit-entry').first().click();
    await page.waitForFunction(() => window.pathspace.view3d.gizmo?.what === 'transform', null, { timeout: 30000 });
    await settled(page);
    const patch = [Math.floor(px) - 5, Math.floor(py) - 3, Math.floor(px) + 5, Math.floor(py) + 3];
    const before = await canvasMean(page, patch);
    await dragAxis(page, 'X', 0.6);
    await page.waitForFunction(() => {
      const tr = window.pathspace.state.document.edits[0].transform.translate;
      return Math.abs(tr[0] - 0.6) < 0.2 && Math.abs(tr[1]) < 1e-3 && Math.abs(tr[2]) < 1e-3;
    }, null, { timeout: 30000 }).catch(async (e) => {
      const doc = await page.evaluate(() => JSON.stringify(window.pathspace.state.document.edits[0]));
      if (shots) await page.screenshot({ path: path.join(root, 'docs/editor-3d.png') });
      throw new Error(`the drag did not translate the target by (0.6, 0, 0): ${doc}`, { cause: e });
    });
    await settled(page);
    const moved = await canvasMean(page, patch);
    const dragged = await page.evaluate(() => window.pathspace.state.document.edits[0].transform.translate);
    assert.ok(moved < before * 0.8, `the pool did not move: ${before} → ${moved} (translate ${dragged})`);
    if (shots) await page.screenshot({ path: path.join(root, 'docs/editor-3d.png') });
    // The drag is one undo step.
    await page.locator('#undo').click();
    await page.waitForFunction(() => JSON.stringify(window.pathspace.state.document.edits[0].transform.translate) === '[0,0,0]', null, { timeout: 30000 });
    // The source region's gizmo: a drag along X moves region P (a set_region, one undo step).
    const p0 = await page.evaluate(() => window.pathspace.state.document.regions.P.center);
    await page.locator('#gizmo-target').selectOption('region');
    await page.waitForFunction(() => window.pathspace.view3d.gizmo?.what === 'region', null, { timeout: 10000 });
    await dragAxis(page, 'X', 0.3);
    await page.waitForFunction((x0) => {
      const c = window.pathspace.state.document.regions.P.center;
      return Math.abs(c[0] - x0 - 0.3) < 0.12;
    }, p0[0], { timeout: 30000 });
    const p1 = await page.evaluate(() => window.pathspace.state.document.regions.P.center);
    assert.ok(Math.abs(p1[1] - p0[1]) < 1e-3 && Math.abs(p1[2] - p0[2]) < 1e-3, `${p0} → ${p1}`);
    await page.locator('#undo').click();
    await page.waitForFunction((p0) => JSON.stringify(window.pathspace.state.document.regions.P.center) === JSON.stringify(p0), p0, { timeout: 30000 });
    // Snap to the render camera: the view looks along the render camera.
    await page.locator('#snap-camera').click();
    const c = await page.evaluate(() => window.pathspace.view3d.screen(window.pathspace.state.scene.camera.target));
    const r = await page.locator('#view3d canvas').boundingBox();
    assert.ok(Math.abs(c.x - (r.x + r.width / 2)) < 2 && Math.abs(c.y - (r.y + r.height / 2)) < 2, `the render camera's target is at the view's centre: ${JSON.stringify(c)}`);
  });
});

test('3D view: the shadow proxy gizmo moves the Cornell box shadow', async () => {
  const W = 160, H = 120;
  const project = projector({ origin: [0, 0, 3.85], target: [0, 0, 0], up: [0, 1, 0], fov: 39.3, axis: 'y' }, W, H);
  await withEditor('scenes/cornell-box.xml', W, H, async (page) => {
    await settled(page, 2);
    await page.evaluate(() => window.pathspace.send({ type: 'op', op: { kind: 'insert_edit', index: 0, edit: { name: 'move the short box shadow', type: 'shadow_proxy', object: 'short_box', transform: { translate: [0, 0, 0] } } } }));
    await page.locator('#edits .edit-entry').first().waitFor();
    await page.locator('#edits .edit-entry').first().click();
    const { meshes, shapes } = await open3d(page);
    assert.equal(meshes.shapes, shapes);
    await page.waitForFunction(() => window.pathspace.view3d.ghosts.length === 1 && window.pathspace.view3d.gizmo?.what === 'transform', null, { timeout: 30000 });
    await settled(page);
    // Open floor left of the short box, which the moved shadow will cover.
    const [fx, fy] = project([-0.15, -1, 0.3]);
    const patch = [Math.floor(fx) - 4, Math.floor(fy) - 3, Math.floor(fx) + 4, Math.floor(fy) + 3];
    const before = await canvasMean(page, patch);
    await dragAxis(page, 'X', -0.5);
    await page.waitForFunction(() => {
      const tr = window.pathspace.state.document.edits[0].transform.translate;
      return tr[0] < -0.3 && Math.abs(tr[1]) < 1e-3 && Math.abs(tr[2]) < 1e-3;
    }, null, { timeout: 30000 });
    // The drag's last operation may still be on its way: the ghost follows the pointer at
    // once, the document once the server has applied the operation and sent the new state
    // (the preview can have settled on the one before, so waiting for it is not enough).
    const ghostAtProxy = () => {
      const tr = window.pathspace.state.document.edits[0].transform.translate;
      const m = window.pathspace.view3d.ghosts[0].matrix;
      return Math.abs(m[12] - tr[0]) < 1e-3 && Math.abs(m[13]) < 1e-3;
    };
    await page.waitForFunction(ghostAtProxy, null, { timeout: 30000 }).catch(async (e) => {
      const tr = await page.evaluate(() => window.pathspace.state.document.edits[0].transform.translate);
      const ghost = await page.evaluate(() => window.pathspace.view3d.ghosts[0].matrix);
      throw new Error(`the ghost is not at the proxy: ${ghost} vs ${tr}`, { cause: e });
    });
    const tr = await page.evaluate(() => window.pathspace.state.document.edits[0].transform.translate);
    await settled(page);
    const after = await canvasMean(page, patch);
    assert.ok(after < before * 0.85, `the shadow did not move there: ${before} → ${after} (translate ${tr})`);
    if (shots) await page.screenshot({ path: path.join(root, 'docs/editor-3d-proxy.png') });
    // The gizmo's placement is the server's map: rotate (about x, then y, then z) and scale
    // about the object's origin, set through the form's operations.
    await page.evaluate(() => {
      window.pathspace.send({ type: 'op', op: { kind: 'set', path: 'edits[0].transform.rotate', value: [10, 20, 30] } });
      window.pathspace.send({ type: 'op', op: { kind: 'set', path: 'edits[0].transform.scale', value: [1, 1.5, 0.8] } });
    });
    await page.waitForFunction(() => JSON.stringify(window.pathspace.state.document.edits[0].transform.scale) === '[1,1.5,0.8]', null, { timeout: 30000 });
    const { gizmo, server } = await page.evaluate(() => ({ gizmo: window.pathspace.view3d.pivotMatrix, server: window.pathspace.state.handles[0].matrix }));
    assert.ok(gizmo.every((x, i) => Math.abs(x - server[i]) < 1e-4), `gizmo ${gizmo} vs server ${server}`);
  });
});
