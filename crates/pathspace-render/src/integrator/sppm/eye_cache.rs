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

/// One iteration's eye pass: visible points, direct emission, the paths' proxy choices (empty
/// where the scene has none).
#[derive(Default)]
pub(super) struct EyePass {
    pub vps: Vec<Option<VisiblePoint>>,
    pub ld: Vec<Rgb>,
    pub layer_ld: Vec<Rgb>,
    pub choices: Vec<Choices>,
}

/// What a pass is copied from: the render's own buffers.
pub(super) struct PassSource<'a> {
    pub vps: &'a [Option<VisiblePoint>],
    pub ld: &'a [Rgb],
    pub layer_ld: &'a [Rgb],
    pub choices: Option<&'a [Choices]>,
}

impl EyePass {
    /// Memory held (capacity: recycled buffers may be larger than their contents).
    fn bytes(&self) -> usize {
        self.vps.capacity() * size_of::<Option<VisiblePoint>>()
            + (self.ld.capacity() + self.layer_ld.capacity()) * size_of::<Rgb>()
            + self.choices.capacity() * size_of::<Choices>()
    }

    fn bytes_for(src: &PassSource) -> usize {
        size_of_val(src.vps)
            + size_of_val(src.ld)
            + size_of_val(src.layer_ld)
            + src.choices.map_or(0, size_of_val)
    }

    fn copy_from(&mut self, src: &PassSource) {
        fn set<T: Copy>(v: &mut Vec<T>, from: &[T]) {
            v.clear();
            v.extend_from_slice(from);
        }
        set(&mut self.vps, src.vps);
        set(&mut self.ld, src.ld);
        set(&mut self.layer_ld, src.layer_ld);
        set(&mut self.choices, src.choices.unwrap_or_default());
    }
}

struct Slot {
    key: EyeKey,
    /// Passes of iterations 0, 1, … in order.
    passes: Vec<EyePass>,
}

/// Passes kept per render: a change during a drag comes every frame or two, so only the first
/// iterations are ever replayed, and keeping a pass costs a copy of it (tens of megabytes at
/// the editor's resolution, as long as tracing it where the memory is new).
const MAX_PASSES: usize = 4;

/// Eye passes of earlier renders, within a memory budget (0: nothing is kept).
#[derive(Default)]
pub struct EyeCache {
    budget: usize,
    /// Most recently used first.
    slots: Vec<Slot>,
    /// Storage of dropped passes, reused for new ones (written memory, so that keeping a pass
    /// costs a copy and no page faults).
    free: Vec<EyePass>,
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
                while self.slots.len() > SLOTS {
                    self.evict();
                }
            }
        }
    }

    /// Drop the least recently used slot, keeping its storage for reuse.
    fn evict(&mut self) {
        if let Some(slot) = self.slots.pop() {
            self.free.extend(slot.passes);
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

    /// Keep a copy of iteration `it`'s pass of the current render when it is the next one
    /// missing, among the first few, and fits the budget (free storage and older slots give
    /// way).
    pub(super) fn offer(&mut self, it: u32, src: PassSource) {
        let n = it as usize;
        if !self.active || n >= MAX_PASSES || self.slots[0].passes.len() != n {
            return;
        }
        let need = EyePass::bytes_for(&src);
        // Storage that already holds enough, else new storage.
        let mut pass = match self.free.iter().position(|p| p.bytes() >= need) {
            Some(i) => self.free.swap_remove(i),
            None => EyePass::default(),
        };
        let used = |c: &Self| -> usize {
            (c.slots.iter().flat_map(|s| &s.passes))
                .chain(&c.free)
                .map(EyePass::bytes)
                .sum()
        };
        let extra = need.saturating_sub(pass.bytes());
        while used(self) + pass.bytes() + extra > self.budget {
            if self.free.pop().is_none() {
                if self.slots.len() == 1 {
                    return;
                }
                self.evict();
            }
        }
        pass.copy_from(&src);
        self.slots[0].passes.push(pass);
    }
}
