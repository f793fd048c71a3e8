// The 3D view (three.js r170, vendored under vendor/three/, loaded when the view is first
// shown): the scene's shapes as the server sends them once (`meshes`, binary format 3),
// lit and coloured per object; orbit, pan and zoom (OrbitControls) independent of the render
// camera, whose frustum is drawn and which a button snaps the view to; the selection and the
// document's regions; each retarget's anchor → target (and bend); each proxy as a translucent
// ghost of its object at its place; the bundled paths of the last ranking (`bundles`,
// refreshed about once a second while records accumulate, shown or hidden per class); and a
// TransformControls gizmo that edits the document — the selected edit's transform (translate,
// rotate, scale about its anchor), a retarget's bend control point, or the source region —
// through the same `op`s as the 2D editor, one `merge` key (one undo step) per drag.

import { evaluate, isTrack } from './timeline.js';

const VENDOR = './vendor/three/';
const BUNDLE_REFRESH_MS = 1000;
const DEG = Math.PI / 180;
const round = (x) => Math.round(x * 1e4) / 1e4;
const vec3 = (v, fallback) => (Array.isArray(v) ? v : typeof v === 'number' ? [v, v, v] : fallback);

export function createView3d(ctx) {
  const $ = (id) => document.getElementById(id);
  const views = $('views');
  const host = $('view3d');
  const info = $('view3d-info');
  const legend = $('bundle-legend');
  const classList = $('bundle-classes');
  const targetSelect = $('gizmo-target');
  const countInput = $('bundle-count');
  const contractionInput = $('bundle-contraction');
  let THREE = null;
  let v = null; // { renderer, scene, camera, orbit, gizmo, groups, pivot }
  let loading = null;
  let visible = false;
  let meshes = null; // the decoded `meshes` answer
  let meshPose = 0; // the state's `scene.pose` the meshes were asked for at
  let meshRequested = false;
  let geometries = new Map(); // object id → its BufferGeometries
  let bounds = null;
  let placed = false;
  let mode = 'translate';
  let target = null; // what the gizmo is attached to (see gizmoTarget)
  let drag = null; // the drag in progress: { key, target, mode, pending, scheduled }
  let drags = 0;
  let renderQueued = false;
  const bundles = { ranking: null, curves: [], hidden: new Set(), supported: null, inFlight: false, lastKey: null, message: '' };

  // ---- layout: the image, the 3D view, or both ----

  for (const b of document.querySelectorAll('.view-tabs button')) {
    b.addEventListener('click', () => setLayout(b.dataset.layout));
  }

  function setLayout(layout) {
    views.dataset.layout = layout;
    for (const b of document.querySelectorAll('.view-tabs button')) b.setAttribute('aria-pressed', String(b.dataset.layout === layout));
    visible = layout !== 'image';
    if (visible) {
      init().then(() => { resize(); requestRender(); });
      if (bundles.ranking && bundles.curves.length === 0) requestBundles();
    }
  }

  // ---- three.js ----

  function init() {
    if (loading) return loading;
    loading = (async () => {
      try {
        THREE = await import(`${VENDOR}three.module.min.js`);
        const { OrbitControls } = await import(`${VENDOR}OrbitControls.js`);
        const { TransformControls } = await import(`${VENDOR}TransformControls.js`);
        const canvas = document.createElement('canvas');
        canvas.dataset.testid = 'view3d-canvas';
        host.append(canvas);
        let renderer;
        try {
          renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
        } catch (e) {
          canvas.remove();
          info.textContent = `no 3D view: WebGL is not available here (${e.message})`;
          return false;
        }
        renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
        const scene = new THREE.Scene();
        scene.background = new THREE.Color(0x0d0f12);
        const camera = new THREE.PerspectiveCamera(50, 1, 0.01, 1000);
        scene.add(camera);
        scene.add(new THREE.HemisphereLight(0xdde4ff, 0x40382c, 1.5));
        const headlight = new THREE.DirectionalLight(0xffffff, 1.8);
        headlight.position.set(0.4, 0.7, 1); // relative to the view: lit from wherever one looks
        camera.add(headlight);
        // The gizmo listens first, so that a press on it is its own and not the orbit's.
        const gizmo = new TransformControls(camera, canvas);
        gizmo.setSize(0.9);
        gizmo.addEventListener('change', requestRender);
        gizmo.addEventListener('mouseDown', beginDrag);
        gizmo.addEventListener('objectChange', dragged);
        gizmo.addEventListener('mouseUp', endDrag);
        const orbit = new OrbitControls(camera, canvas);
        orbit.addEventListener('change', requestRender);
        gizmo.addEventListener('dragging-changed', (e) => { orbit.enabled = !e.value; });
        scene.add(gizmo.getHelper());
        const groups = {};
        for (const name of ['meshes', 'frustum', 'regions', 'handles', 'ghosts', 'bundles']) {
          groups[name] = new THREE.Group();
          groups[name].name = name;
          scene.add(groups[name]);
        }
        const pivot = new THREE.Object3D();
        pivot.rotation.order = 'ZYX'; // the document's rotate: about x, then y, then z
        scene.add(pivot);
        canvas.addEventListener('pointermove', requestRender);
        v = { renderer, scene, camera, orbit, gizmo, groups, pivot, canvas };
        new ResizeObserver(resize).observe(host);
        resize();
        requestMeshes();
        if (ctx.state) update(ctx.state);
        return true;
      } catch (e) {
        info.textContent = `no 3D view: ${e.message}`;
        return false;
      }
    })();
    return loading;
  }

  function resize() {
    if (!v) return;
    const w = Math.max(1, host.clientWidth), h = Math.max(1, host.clientHeight);
    v.renderer.setSize(w, h, false);
    v.camera.aspect = w / h;
    v.camera.updateProjectionMatrix();
    requestRender();
  }

  function requestRender() {
    if (!v || renderQueued) return;
    renderQueued = true;
    requestAnimationFrame(() => {
      renderQueued = false;
      if (visible && host.clientWidth > 0) v.renderer.render(v.scene, v.camera);
    });
  }

  // Remove a group's children; `own`: dispose their geometries and materials too.
  function clear(group, own = true) {
    for (const c of [...group.children]) {
      group.remove(c);
      c.traverse((o) => {
        if (own && o.geometry) o.geometry.dispose();
        if (o.material) o.material.dispose();
      });
    }
  }

  const V = (a) => new THREE.Vector3(...a);

  // ---- scene meshes ----

  function requestMeshes() {
    if (meshRequested || !v) return;
    meshRequested = ctx.send({ type: 'meshes' });
  }

  function onMeshes(msg) {
    meshes = msg;
    if (v) buildMeshes();
  }

  const objectColor = (id) => new THREE.Color().setHSL((id * 0.618034 + 0.08) % 1, 0.42, 0.62);

  function buildMeshes() {
    clear(v.groups.meshes);
    geometries = new Map();
    let triangles = 0;
    for (const s of meshes.shapes) {
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(s.positions, 3));
      if (s.normals) g.setAttribute('normal', new THREE.BufferAttribute(s.normals, 3));
      g.setIndex(new THREE.BufferAttribute(s.indices, 1));
      if (!s.normals) g.computeVertexNormals();
      g.computeBoundingSphere();
      triangles += s.indices.length / 3;
      // Open planar shapes (rectangles, disks: walls) show their front only, so that a room
      // seen from outside shows its inside; closed shapes both sides.
      const planar = s.kind === 2 || s.indices.length <= 6;
      const side = planar ? THREE.FrontSide : THREE.DoubleSide;
      const material = s.emissive
        ? new THREE.MeshBasicMaterial({ color: 0xfff1cc, side })
        : new THREE.MeshStandardMaterial({ color: objectColor(s.object), roughness: 0.85, metalness: 0, side });
      const mesh = new THREE.Mesh(g, material);
      mesh.userData.object = s.object;
      v.groups.meshes.add(mesh);
      if (!geometries.has(s.object)) geometries.set(s.object, []);
      geometries.get(s.object).push(g);
    }
    bounds = new THREE.Box3().setFromObject(v.groups.meshes);
    meshes.triangles = triangles;
    info.textContent = `${meshes.shapes.length} shapes · ${triangles} triangles · ${(meshes.bytes / 1024).toFixed(0)} KiB`;
    if (!placed && ctx.state?.scene?.camera) {
      home();
      placed = true;
    }
    drawState();
  }

  // ---- the render camera ----

  function cameraBasis(c) {
    const P = V(c.position), F = V(c.forward).normalize();
    const R = new THREE.Vector3().crossVectors(F, V(c.up)).normalize();
    const U = new THREE.Vector3().crossVectors(R, F);
    return { P, F, R, U };
  }

  // How far ahead of the render camera the scene's centre lies.
  function sceneDepth(P, F) {
    if (!bounds || bounds.isEmpty()) return 3;
    return Math.max(0.5, bounds.getCenter(new THREE.Vector3()).sub(P).dot(F));
  }

  function drawFrustum() {
    clear(v.groups.frustum);
    const c = ctx.state?.scene?.camera;
    if (!c) return;
    const { P, F, R, U } = cameraBasis(c);
    const d = 0.6 * sceneDepth(P, F);
    const hh = d * Math.tan((c.fov_y * DEG) / 2), hw = hh * c.aspect;
    const corner = (sx, sy) => P.clone().addScaledVector(F, d).addScaledVector(R, sx * hw).addScaledVector(U, sy * hh);
    const k = [corner(-1, -1), corner(1, -1), corner(1, 1), corner(-1, 1)];
    const top = P.clone().addScaledVector(F, d).addScaledVector(U, hh * 1.3);
    const pts = [];
    for (const q of k) pts.push(P, q);
    for (let i = 0; i < 4; i++) pts.push(k[i], k[(i + 1) % 4]);
    pts.push(k[2], top, top, k[3]);
    const lines = new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color: 0xffd54a }));
    lines.name = 'render camera';
    v.groups.frustum.add(lines);
  }

  // The first view: behind and above the render camera, looking at the scene.
  function home() {
    const c = ctx.state.scene.camera;
    const { P, F, U } = cameraBasis(c);
    const centre = bounds && !bounds.isEmpty() ? bounds.getCenter(new THREE.Vector3()) : P.clone().addScaledVector(F, 3);
    const size = bounds && !bounds.isEmpty() ? bounds.getSize(new THREE.Vector3()).length() : 4;
    v.camera.position.copy(centre).addScaledVector(P.clone().sub(centre), 1.25).addScaledVector(U, 0.15 * size);
    v.camera.near = Math.max(1e-3, size * 1e-3);
    v.camera.far = size * 100;
    v.camera.fov = 50;
    v.camera.updateProjectionMatrix();
    v.orbit.target.copy(centre);
    v.orbit.update();
  }

  // Look through the render camera (its field of view, fitting its frame in the view).
  function snap() {
    const c = ctx.state?.scene?.camera;
    if (!v || !c) return;
    const { P, F } = cameraBasis(c);
    v.camera.position.copy(P);
    v.camera.up.copy(V(c.up)).normalize();
    const tan = Math.tan((c.fov_y * DEG) / 2) * Math.max(1, c.aspect / v.camera.aspect);
    v.camera.fov = (2 * Math.atan(tan)) / DEG;
    v.camera.updateProjectionMatrix();
    v.orbit.target.copy(P).addScaledVector(F, sceneDepth(P, F));
    v.camera.lookAt(v.orbit.target);
    v.orbit.update();
    requestRender();
  }
  $('snap-camera').addEventListener('click', () => init().then(snap));

  // ---- regions, handles and ghosts ----

  // A document region at the current time, in plain values.
  function concrete(r) {
    const t = ctx.ui.time;
    const out = { type: r.type, center: evaluate(r.center, t) };
    if (r.type === 'sphere') out.radius = evaluate(r.radius, t);
    else {
      out.half = vec3(evaluate(r.half, t), [0.1, 0.1, 0.1]);
      out.rotate = vec3(evaluate(r.rotate, t), [0, 0, 0]);
    }
    return out;
  }

  function placeRegion(obj, r) {
    obj.position.fromArray(r.center);
    if (r.type === 'sphere') {
      obj.rotation.set(0, 0, 0, 'ZYX');
      obj.scale.setScalar(Math.max(1e-4, Math.abs(r.radius)));
    } else {
      const rot = vec3(r.rotate, [0, 0, 0]);
      obj.rotation.set(rot[0] * DEG, rot[1] * DEG, rot[2] * DEG, 'ZYX');
      obj.scale.fromArray(vec3(r.half, [0.1, 0.1, 0.1]).map((x) => Math.max(1e-4, Math.abs(x))));
    }
  }

  function regionObject(type, color, opacity) {
    const geo = type === 'sphere' ? new THREE.SphereGeometry(1, 32, 16) : new THREE.BoxGeometry(2, 2, 2);
    const group = new THREE.Group();
    group.add(new THREE.Mesh(geo, new THREE.MeshBasicMaterial({ color, transparent: true, opacity, depthWrite: false })));
    const edges = type === 'sphere' ? new THREE.EdgesGeometry(new THREE.SphereGeometry(1, 16, 8), 1) : new THREE.EdgesGeometry(geo);
    group.add(new THREE.LineSegments(edges, new THREE.LineBasicMaterial({ color, transparent: true, opacity: 0.8 })));
    return group;
  }

  function drawRegions() {
    clear(v.groups.regions);
    const sel = ctx.ui.selection?.region;
    const dragging = drag && (drag.target.what === 'region' || drag.target.what === 'selection');
    if (sel && !(dragging && drag.target.what === 'selection')) {
      const o = regionObject(sel.type, 0x4ad9ff, 0.16);
      o.name = 'selection';
      placeRegion(o, sel);
      v.groups.regions.add(o);
    }
    const selected = ctx.state?.document?.edits?.[ctx.ui.selectedEdit]?.region;
    for (const [name, r] of Object.entries(ctx.state?.document?.regions ?? {})) {
      if (dragging && drag.target.name === name) continue;
      const c = concrete(r);
      const o = regionObject(c.type, name === selected ? 0xff9f43 : 0x9aa1ad, name === selected ? 0.14 : 0.06);
      o.name = `region ${name}`;
      placeRegion(o, c);
      v.groups.regions.add(o);
    }
  }

  function dot(p, color, r) {
    const m = new THREE.Mesh(new THREE.SphereGeometry(r, 16, 8), new THREE.MeshBasicMaterial({ color, depthTest: false, transparent: true }));
    m.position.fromArray(p);
    m.renderOrder = 2;
    return m;
  }

  function markSize() {
    return bounds && !bounds.isEmpty() ? 0.008 * bounds.getSize(new THREE.Vector3()).length() : 0.03;
  }

  function drawHandles() {
    clear(v.groups.handles);
    const r = markSize();
    for (const h of ctx.state?.handles ?? []) {
      if (h.kind !== 'retarget') continue;
      const chosen = h.edit === ctx.ui.selectedEdit;
      let a = h.anchor.world, t = h.target.world, c = h.control?.world;
      if (drag && drag.target.edit === h.edit) {
        if (drag.target.what === 'transform') t = v.pivot.position.toArray();
        if (drag.target.what === 'bend') c = v.pivot.position.toArray();
      }
      const pts = c
        ? new THREE.QuadraticBezierCurve3(V(a), V(c), V(t)).getPoints(24)
        : [V(a), V(t)];
      const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts),
        new THREE.LineDashedMaterial({ color: chosen ? 0xffffff : 0x9aa1ad, dashSize: 2 * r, gapSize: 1.5 * r, depthTest: false, transparent: true }));
      line.computeLineDistances();
      line.renderOrder = 1;
      v.groups.handles.add(line, dot(a, 0x9aa1ad, r), dot(t, chosen ? 0xff9f43 : 0xb07030, 1.3 * r));
      if (c) v.groups.handles.add(dot(c, 0xb48cff, r));
    }
  }

  const ghostMaterial = () => new THREE.MeshStandardMaterial({ color: 0x8fd3ff, transparent: true, opacity: 0.35, depthWrite: false, side: THREE.DoubleSide, emissive: 0x1a3a55 });

  function drawGhosts() {
    clear(v.groups.ghosts, false); // the geometries are the scene's
    for (const h of ctx.state?.handles ?? []) {
      if (h.kind !== 'proxy' || !geometries.has(h.object)) continue;
      const g = new THREE.Group();
      g.name = `ghost ${h.edit}`;
      g.userData.edit = h.edit;
      g.userData.anchor = h.anchor.world;
      g.matrixAutoUpdate = false;
      g.matrix.fromArray(h.matrix);
      for (const geo of geometries.get(h.object)) g.add(new THREE.Mesh(geo, ghostMaterial()));
      v.groups.ghosts.add(g);
    }
    liveGhost();
  }

  // While a proxy's transform is dragged, its ghost follows the gizmo:
  // x ↦ pivot · (x − anchor), with the pivot at anchor + translate, rotated and scaled.
  function liveGhost() {
    if (!drag || drag.target.what !== 'transform') return;
    const g = v.groups.ghosts.children.find((x) => x.userData.edit === drag.target.edit);
    if (!g) return;
    v.pivot.updateMatrix();
    const a = drag.target.anchor;
    g.matrix.multiplyMatrices(v.pivot.matrix, new THREE.Matrix4().makeTranslation(-a[0], -a[1], -a[2]));
    g.matrixWorldNeedsUpdate = true;
  }

  // ---- the gizmo ----

  // What the gizmo can move now: the selected edit's transform (a retarget, proxy or shadow
  // proxy), its bend's control point, or its source region (else the selection's region).
  function gizmoTarget() {
    const doc = ctx.state?.document ?? {};
    const i = ctx.ui.selectedEdit;
    const e = i === null ? null : doc.edits?.[i];
    const h = e ? ctx.state?.handles?.find((x) => x.edit === i) : null;
    const time = ctx.ui.time;
    const options = {
      edit: Boolean(h),
      bend: Boolean(h?.control),
      region: Boolean((e?.region && doc.regions?.[e.region]) || ctx.ui.selection?.region),
    };
    for (const o of targetSelect.options) o.disabled = !options[o.value];
    // The chosen kind where there is one, else the first there is.
    const want = options[wanted] ? wanted : ['edit', 'region', 'bend'].find((k) => options[k]);
    if (!want) return null;
    targetSelect.value = want;
    if (want === 'region') {
      if (e?.region && doc.regions?.[e.region]) {
        const raw = doc.regions[e.region];
        return { what: 'region', name: e.region, raw, region: concrete(raw) };
      }
      return { what: 'selection', region: ctx.ui.selection.region };
    }
    if (want === 'bend') return { what: 'bend', edit: i, point: h.control.world };
    const t = e.transform ?? {};
    return {
      what: 'transform', edit: i, kind: h.kind, anchor: h.anchor.world,
      translate: vec3(evaluate(t.translate, time), [0, 0, 0]),
      rotate: vec3(evaluate(t.rotate, time), [0, 0, 0]),
      scale: vec3(evaluate(t.scale, time), [1, 1, 1]),
    };
  }

  const MODES = { transform: ['translate', 'rotate', 'scale'], bend: ['translate'], region: ['translate', 'rotate', 'scale'], selection: ['translate', 'scale'] };

  function syncGizmo() {
    if (!v || drag) return;
    target = gizmoTarget();
    clear(v.pivot);
    if (!target) {
      v.gizmo.detach();
      return;
    }
    const p = v.pivot;
    if (target.what === 'transform') {
      p.position.fromArray(target.anchor.map((x, k) => x + target.translate[k]));
      p.rotation.set(...target.rotate.map((x) => x * DEG), 'ZYX');
      p.scale.fromArray(target.scale);
    } else if (target.what === 'bend') {
      p.position.fromArray(target.point);
      p.rotation.set(0, 0, 0, 'ZYX');
      p.scale.set(1, 1, 1);
    } else {
      placeRegion(p, target.region);
      // The region moves with the gizmo while dragged (drawn from the document otherwise).
      const shown = regionObject(target.region.type, target.what === 'selection' ? 0x4ad9ff : 0xff9f43, 0.1);
      shown.visible = false;
      p.add(shown);
    }
    let allowed = MODES[target.what];
    if (target.region?.type === 'sphere') allowed = ['translate', 'scale'];
    const m = allowed.includes(mode) ? mode : 'translate';
    v.gizmo.setMode(m);
    v.gizmo.setSpace(m === 'translate' ? 'world' : 'local');
    for (const b of document.querySelectorAll('.modes button')) b.disabled = !allowed.includes(b.dataset.mode);
    v.gizmo.attach(p);
  }

  for (const b of document.querySelectorAll('.modes button')) {
    b.addEventListener('click', () => setMode(b.dataset.mode));
  }
  let wanted = targetSelect.value;
  targetSelect.addEventListener('change', () => {
    wanted = targetSelect.value;
    syncGizmo();
    requestRender();
  });

  function setMode(m) {
    mode = m;
    for (const b of document.querySelectorAll('.modes button')) b.setAttribute('aria-pressed', String(b.dataset.mode === m));
    syncGizmo();
    requestRender();
  }

  window.addEventListener('keydown', (e) => {
    if (!visible || e.ctrlKey || e.metaKey || e.altKey) return;
    const t = e.target;
    if (t instanceof HTMLInputElement || t instanceof HTMLSelectElement || t instanceof HTMLTextAreaElement) return;
    const m = { w: 'translate', e: 'rotate', r: 'scale' }[e.key.toLowerCase()];
    if (m) setMode(m);
  });

  function beginDrag() {
    if (!target) return;
    drag = { key: `gizmo ${++drags}`, target, mode: v.gizmo.mode, pending: false, scheduled: false };
    if (v.pivot.children[0]) v.pivot.children[0].visible = true;
    drawRegions();
  }

  function dragged() {
    const d = drag;
    if (!d) return;
    if (d.target.what === 'region' || d.target.what === 'selection') keepSphere(d);
    liveGhost();
    drawHandles();
    d.pending = true;
    if (!d.scheduled) {
      d.scheduled = true;
      requestAnimationFrame(() => flush(d));
    }
  }

  // A sphere stays a sphere: the axis scaled most sets the radius.
  function keepSphere(d) {
    if (d.target.region.type !== 'sphere') return;
    const s = v.pivot.scale;
    const r0 = d.target.region.radius;
    const k = [s.x, s.y, s.z].reduce((a, b) => (Math.abs(b - r0) > Math.abs(a - r0) ? b : a), r0);
    s.setScalar(Math.max(1e-3, Math.abs(k)));
  }

  // One `op` per changed value, sent at most once an animation frame (the latest), with the
  // drag's merge key: the whole drag is one undo step.
  function flush(d) {
    d.scheduled = false;
    if (!d.pending) return;
    d.pending = false;
    for (const op of opsFor(d)) ctx.send({ type: 'op', op, merge: d.key });
  }

  function endDrag() {
    const d = drag;
    if (!d) return;
    flush(d);
    drag = null;
    if (d.target.what === 'selection') ctx.select();
    syncGizmo();
    drawState();
  }

  const setOp = (path, current, value) => (isTrack(current)
    ? { kind: 'set_key', path, t: ctx.ui.time, value }
    : { kind: 'set', path, value });

  function eulerDegrees(p) {
    const r = new THREE.Euler().setFromQuaternion(p.quaternion, 'ZYX');
    return [r.x, r.y, r.z].map((x) => round(x / DEG));
  }

  function regionFromPivot(type) {
    const p = v.pivot;
    const center = p.position.toArray().map(round);
    if (type === 'sphere') return { type, center, radius: round(Math.abs(p.scale.x)) };
    return { type, center, half: p.scale.toArray().map((x) => round(Math.abs(x))), rotate: eulerDegrees(p) };
  }

  function opsFor(d) {
    const t = d.target, p = v.pivot;
    const doc = ctx.state?.document ?? {};
    if (t.what === 'transform') {
      const e = doc.edits?.[t.edit];
      if (!e) return [];
      let tail, value;
      if (d.mode === 'translate') {
        tail = 'translate';
        value = p.position.toArray().map((x, k) => round(x - t.anchor[k]));
      } else if (d.mode === 'rotate') {
        tail = 'rotate';
        value = eulerDegrees(p);
      } else {
        tail = 'scale';
        value = p.scale.toArray().map(round);
      }
      return [setOp(`edits[${t.edit}].transform.${tail}`, e.transform?.[tail], value)];
    }
    if (t.what === 'bend') {
      const e = doc.edits?.[t.edit];
      if (!e?.bend) return [];
      return [setOp(`edits[${t.edit}].bend.control`, e.bend.control, p.position.toArray().map(round))];
    }
    const region = regionFromPivot(t.region.type);
    if (t.what === 'selection') {
      ctx.ui.selection.region = region;
      return [];
    }
    const raw = doc.regions?.[t.name] ?? t.raw;
    const keyed = Object.keys(region).filter((k) => k !== 'type' && isTrack(raw[k]));
    if (keyed.length === 0) return [{ kind: 'set_region', name: t.name, region: { ...raw, ...region } }];
    // Animated fields get a key at this time; the others are set.
    return Object.keys(region).filter((k) => k !== 'type')
      .map((k) => setOp(`regions.${t.name}.${k}`, raw[k], region[k]));
  }

  // ---- bundles ----

  function onRanking(msg) {
    bundles.ranking = msg;
    bundles.curves = [];
    bundles.hidden = new Set();
    bundles.lastKey = null;
    bundles.message = '';
    if (bundles.supported === false) bundles.supported = null; // ask again
    if (visible) requestBundles();
    if (v) {
      drawBundles();
      drawRegions();
      syncGizmo();
      requestRender();
    }
    renderLegend();
  }

  function requestBundles() {
    if (!bundles.ranking || bundles.inFlight || bundles.supported === false) return;
    const count = Math.max(1, Math.min(20000, Math.round(Number(countInput.value) || 600)));
    const contraction = Math.max(0, Math.min(1, Number(contractionInput.value) || 0));
    bundles.lastKey = ctx.stats ? `${ctx.stats.generation}:${ctx.stats.iterations}` : null;
    bundles.inFlight = ctx.send({ type: 'bundles', count, contraction });
  }

  // While records accumulate (the iterations move on), refresh about once a second.
  setInterval(() => {
    if (!visible || !bundles.ranking || bundles.supported === false) return;
    const key = ctx.stats ? `${ctx.stats.generation}:${ctx.stats.iterations}` : null;
    if (key !== null && key === bundles.lastKey) return;
    requestBundles();
  }, BUNDLE_REFRESH_MS);

  countInput.addEventListener('change', () => { bundles.lastKey = null; requestBundles(); });
  contractionInput.addEventListener('change', () => { bundles.lastKey = null; requestBundles(); });

  function onBundles(msg) {
    bundles.inFlight = false;
    bundles.supported = true;
    bundles.curves = Array.isArray(msg.curves) ? msg.curves : [];
    bundles.message = '';
    if (v) drawBundles();
    renderLegend();
  }

  function drawBundles() {
    clear(v.groups.bundles);
    const byClass = new Map();
    for (const c of bundles.curves) {
      const k = c.class ?? 0;
      if (!byClass.has(k)) byClass.set(k, []);
      byClass.get(k).push(c);
    }
    const color = new THREE.Color();
    for (const [k, curves] of byClass) {
      const pos = [], col = [];
      for (const c of curves) {
        const [r, g, b] = c.color ?? [1, 1, 1];
        color.setRGB(r, g, b, THREE.SRGBColorSpace);
        const p = c.points ?? [];
        for (let j = 1; j < p.length; j++) {
          pos.push(...p[j - 1], ...p[j]);
          col.push(color.r, color.g, color.b, color.r, color.g, color.b);
        }
      }
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
      g.setAttribute('color', new THREE.Float32BufferAttribute(col, 3));
      const lines = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors: true, transparent: true, opacity: 0.8 }));
      lines.name = `class ${k}`;
      lines.userData.class = k;
      lines.visible = !bundles.hidden.has(k);
      v.groups.bundles.add(lines);
    }
    requestRender();
  }

  function renderLegend() {
    const entries = bundles.ranking?.entries ?? [];
    legend.hidden = !bundles.ranking || (bundles.curves.length === 0 && !bundles.message);
    const counts = new Map();
    const colors = new Map();
    for (const c of bundles.curves) {
      counts.set(c.class, (counts.get(c.class) ?? 0) + 1);
      if (!colors.has(c.class) && c.color) colors.set(c.class, c.color);
    }
    // Classes with curves only (none while the server sends none).
    const items = entries.map((e, k) => [e, k]).filter(([, k]) => counts.has(k)).map(([e, k]) => {
      const li = document.createElement('li');
      const label = document.createElement('label');
      const box = document.createElement('input');
      box.type = 'checkbox';
      box.checked = !bundles.hidden.has(k);
      box.dataset.class = String(k);
      box.addEventListener('change', () => {
        if (box.checked) bundles.hidden.delete(k);
        else bundles.hidden.add(k);
        for (const l of v?.groups.bundles.children ?? []) if (l.userData.class === k) l.visible = box.checked;
        requestRender();
      });
      const swatch = document.createElement('span');
      swatch.className = 'swatch';
      const [r, g, b] = colors.get(k) ?? [0.5, 0.5, 0.5];
      swatch.style.background = `rgb(${255 * r}, ${255 * g}, ${255 * b})`;
      const code = document.createElement('code');
      code.textContent = e.expression;
      const n = document.createElement('span');
      n.className = 'hint';
      n.textContent = String(counts.get(k));
      label.append(box, swatch, code, n);
      li.append(label);
      return li;
    });
    if (bundles.message) {
      const li = document.createElement('li');
      li.className = 'hint';
      li.textContent = bundles.message;
      items.unshift(li);
    }
    classList.replaceChildren(...items);
  }

  // An error answering `bundles` (or `meshes`) is shown here, not in the banner.
  function onError(msg) {
    if (msg.request === 'meshes') {
      info.textContent = `no meshes: ${msg.message}`;
      return true;
    }
    if (msg.request !== 'bundles') return false;
    bundles.inFlight = false;
    if (/unknown message type/.test(msg.message ?? '')) {
      bundles.supported = false;
      bundles.message = 'bundles: this server does not send them yet';
    } else {
      bundles.message = `bundles: ${msg.message}`;
    }
    renderLegend();
    return true;
  }

  // ---- state ----

  function drawState() {
    if (!v) return;
    drawFrustum();
    drawRegions();
    drawHandles();
    drawGhosts();
    syncGizmo();
    requestRender();
  }

  function update(state) {
    if (!v) return;
    // An animated scene posed at another time: its meshes moved.
    const pose = state.scene?.pose ?? 0;
    if (pose !== meshPose) {
      meshPose = pose;
      meshRequested = false;
    }
    if (!meshRequested) requestMeshes();
    if (!placed && meshes && state.scene?.camera) {
      home();
      placed = true;
    }
    drawState();
  }

  function onClose() {
    meshRequested = false;
    bundles.inFlight = false;
  }

  // For the browser test: what the view holds, and where the gizmo's handle for an axis is
  // on the screen (the test drags it with the mouse).
  const hooks = {
    get ready() { return Boolean(v && meshes && geometries.size > 0); },
    get meshes() { return meshes ? { shapes: meshes.shapes.length, triangles: meshes.triangles, bytes: meshes.bytes } : null; },
    get bundles() {
      return {
        supported: bundles.supported,
        curves: bundles.curves.length,
        drawn: v ? v.groups.bundles.children.filter((l) => l.visible).map((l) => l.userData.class) : [],
        classes: [...new Set(bundles.curves.map((c) => c.class))],
      };
    },
    get gizmo() { return v && v.gizmo.object ? { what: target?.what, mode: v.gizmo.mode, axis: v.gizmo.axis, dragging: v.gizmo.dragging } : null; },
    // The selected edit's map as the gizmo holds it (pivot · translate(−anchor)), column-major:
    // what the server's `handles[].matrix` is for the same values.
    get pivotMatrix() {
      if (!v || target?.what !== 'transform') return null;
      v.pivot.updateMatrix();
      const a = target.anchor;
      return new THREE.Matrix4().multiplyMatrices(v.pivot.matrix, new THREE.Matrix4().makeTranslation(-a[0], -a[1], -a[2])).toArray();
    },
    get ghosts() { return v ? v.groups.ghosts.children.map((g) => ({ edit: g.userData.edit, matrix: g.matrix.toArray() })) : []; },
    // Client coordinates of a world point in the 3D view.
    screen(p) {
      const q = V(p).project(v.camera);
      const r = v.canvas.getBoundingClientRect();
      return { x: r.left + (q.x + 1) / 2 * r.width, y: r.top + (1 - q.y) / 2 * r.height };
    },
    // The gizmo's handle along `axis` ('X', 'Y', 'Z') in its current mode: a point on it, and
    // where one world unit along the axis takes the pivot.
    handle(axis) {
      const p = v.pivot.position.clone();
      const dir = { X: [1, 0, 0], Y: [0, 1, 0], Z: [0, 0, 1] }[axis];
      const eye = v.camera.position.distanceTo(p);
      const factor = eye * Math.min(1.9 * Math.tan((Math.PI * v.camera.fov) / 360) / v.camera.zoom, 7) * v.gizmo.size / 4;
      const along = v.gizmo.mode === 'translate' ? 0.4 : 0.7;
      return {
        center: hooks.screen(p.toArray()),
        on: hooks.screen(p.clone().addScaledVector(V(dir), along * factor).toArray()),
        unit: hooks.screen(p.clone().add(V(dir)).toArray()),
      };
    },
    setLayout,
    snap,
  };

  return {
    update,
    onMeshes,
    onRanking,
    onBundles,
    onError,
    onClose,
    refresh: () => { if (v) { drawState(); } },
    hooks,
  };
}
