//! Eye passes kept for a restarted render whose camera paths are the same. SPPM's visible
//! points depend on the scene, the camera, the seed, the depth limits, the layers' classes and
//! the eye side of the edit stack only; dragging a light-side retarget or a colour edit changes
//! none of them, so the render that restarts after each change replays the earlier renders'
//! eye passes instead of tracing them again (the first frames after a change come sooner).

use super::VisiblePoint;
use crate::camera::PerspectiveCamera;
use crate::integrator::PathSettings;
use crate::layers::Layers;
use crate::proxy::Choices;
use crate::scene::RenderScene;
use pathspace_edit::{ColorOp, FrameEdit, FrameEdits, Side};
use pathspace_math::region::Region;
use pathspace_math::{Mat4, Rgb, Vec3};
use pathspace_paths::Pattern;
use std::sync::Arc;

/// Renders (keys) whose passes are kept at once: a drag's reduced-resolution preview and the
/// full-resolution one it returns to.
const SLOTS: usize = 2;

/// What a render's eye passes depend on.
#[derive(Clone)]
pub(super) struct EyeKey {
    /// Held, so that the pointer cannot be reused by another scene while the key lives.
    scene: Arc<RenderScene>,
    camera: PerspectiveCamera,
    seed: u64,
    path: PathSettings,
    direct_nee: bool,
    layers: Option<Arc<Layers>>,
    edits: Option<EyeEdits>,
}

/// The edit stack with what the eye pass does not read left out: where light-side retargets
/// move light (next-event estimation asks only whether one applies) and colour operations
/// (applied to the classified images afterwards).
#[derive(Clone, PartialEq)]
struct EyeEdits {
    regions: Vec<Region>,
    edits: Vec<(String, FrameEdit)>,
    patterns: Vec<Pattern>,
}

impl EyeEdits {
    fn of(f: &FrameEdits) -> Self {
        let neutral = ColorOp {
            scale: Vec3::ONE,
            offset: Vec3::ZERO,
            hue: 0.0,
            saturation: 1.0,
        };
        let edits = f
            .edits
            .iter()
            .map(|(name, e)| {
                let e = match e {
                    FrameEdit::Retarget {
                        side: Side::Light,
                        mode,
                        region,
                        ..
                    } => FrameEdit::Retarget {
                        side: Side::Light,
                        mode: *mode,
                        region: *region,
                        anchor: Vec3::ZERO,
                        transform: Mat4::IDENTITY,
                        bend: None,
                    },
                    FrameEdit::Color(_) => FrameEdit::Color(neutral),
                    other => other.clone(),
                };
                (name.clone(), e)
            })
            .collect();
        Self {
            regions: f.regions.clone(),
            edits,
            patterns: f.patterns.clone(),
        }
    }
}

impl EyeKey {
    /// The key of a render with these inputs.
    pub(super) fn new(
        scene: &Arc<RenderScene>,
        camera: &PerspectiveCamera,
        seed: u64,
        (path, direct_nee): (PathSettings, bool),
        layers: &Option<Arc<Layers>>,
        edits: Option<&FrameEdits>,
    ) -> Self {
        Self {
            scene: scene.clone(),
            camera: camera.clone(),
            seed,
            path,
            direct_nee,
            layers: layers.clone(),
            edits: edits.map(EyeEdits::of),
        }
    }

    fn same(&self, o: &Self) -> bool {
        let layers = match (&self.layers, &o.layers) {
            (None, None) => true,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b) || a.same_classes(b),
            _ => false,
        };
        Arc::ptr_eq(&self.scene, &o.scene)
            && self.camera == o.camera
            && (self.seed, self.path, self.direct_nee) == (o.seed, o.path, o.direct_nee)
            && layers
            && self.edits == o.edits
    }
}

/// One iteration's eye pass: visible points, direct emission, the paths' proxy choices.
#[derive(Clone)]
pub(super) struct EyePass {
    pub vps: Vec<Option<VisiblePoint>>,
    pub ld: Vec<Rgb>,
    pub layer_ld: Vec<Rgb>,
    /// Only where the scene has proxies.
    pub choices: Option<Vec<Choices>>,
}

impl EyePass {
    fn bytes(&self) -> usize {
        self.vps.len() * size_of::<Option<VisiblePoint>>()
            + (self.ld.len() + self.layer_ld.len()) * size_of::<Rgb>()
            + self
                .choices
                .as_ref()
                .map_or(0, |c| c.len() * size_of::<Choices>())
    }
}

struct Slot {
    key: EyeKey,
    /// Passes of iterations 0, 1, … in order.
    passes: Vec<EyePass>,
}

/// Eye passes of earlier renders, within a memory budget (0: nothing is kept).
#[derive(Default)]
pub struct EyeCache {
    budget: usize,
    /// Most recently used first.
    slots: Vec<Slot>,
    /// Whether `slots[0]` is the current render's.
    active: bool,
}

impl EyeCache {
    /// A cache keeping at most `bytes` of eye passes.
    pub fn with_budget(bytes: usize) -> Self {
        Self {
            budget: bytes,
            ..Self::default()
        }
    }

    /// Make `key`'s slot the current one (a new, empty one where no slot has that key).
    pub(super) fn activate(&mut self, key: EyeKey) {
        self.active = self.budget > 0;
        if !self.active {
            return;
        }
        match self.slots.iter().position(|s| s.key.same(&key)) {
            Some(i) => {
                let slot = self.slots.remove(i);
                self.slots.insert(0, slot);
            }
            None => {
                self.slots.insert(
                    0,
                    Slot {
                        key,
                        passes: vec![],
                    },
                );
                self.slots.truncate(SLOTS);
            }
        }
    }

    /// Forget the current render (its inputs changed without a new key).
    pub(super) fn deactivate(&mut self) {
        self.active = false;
    }

    /// The current render's pass of iteration `it`, if kept.
    pub(super) fn get(&self, it: u32) -> Option<&EyePass> {
        self.active
            .then(|| self.slots[0].passes.get(it as usize))
            .flatten()
    }

    /// Keep iteration `it`'s pass of the current render when it is the next one missing and
    /// fits the budget (older slots give way).
    pub(super) fn offer(&mut self, it: u32, pass: impl FnOnce() -> EyePass) {
        if !self.active || self.slots[0].passes.len() != it as usize {
            return;
        }
        let pass = pass();
        let need = pass.bytes();
        let used =
            |s: &[Slot]| -> usize { s.iter().flat_map(|s| &s.passes).map(EyePass::bytes).sum() };
        while self.slots.len() > 1 && used(&self.slots) + need > self.budget {
            self.slots.pop();
        }
        if used(&self.slots) + need <= self.budget {
            self.slots[0].passes.push(pass);
        }
    }
}
