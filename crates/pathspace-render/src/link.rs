//! Light and shadow linking with the meaning Blender 4.5's Cycles gives them, which is what
//! lighting artists know:
//!
//! * **light link** (L, A): L does not illuminate A. Every path whose first segment from L ends
//!   on A carries no light; A still blocks L's light for what lies behind it, and light from L
//!   that reaches A after a bounce still lights it.
//! * **shadow link** (L, A): A casts no shadow from L. The segment next to L ignores A (what
//!   lies behind A is lit through it), while A itself is still lit by L and every other segment
//!   sees A as usual.
//!
//! Both act on the one segment next to the light, so they are not proxies (a proxy's
//! representation is kept for the whole path): they are rules the shared path walk applies
//! where that segment is built — the light walk's first segment, next-event estimation, and
//! emission found by BSDF sampling.

use pathspace_edit::{FrameEdit, FrameEdits};
use pathspace_scene::ObjectId;

/// The link rules of a frame, indexed by light object.
#[derive(Clone, Debug, Default)]
pub struct LinkTable {
    /// Per light object id: the objects it does not illuminate.
    unlit: Vec<Vec<u32>>,
    /// Per light object id: the objects that cast no shadow from it.
    shadowless: Vec<Vec<u32>>,
    any: bool,
}

impl LinkTable {
    /// The link presets of `edits` for a scene of `objects` objects.
    pub fn new(edits: &FrameEdits, objects: usize) -> Self {
        let mut t = Self {
            unlit: vec![vec![]; objects],
            shadowless: vec![vec![]; objects],
            any: false,
        };
        for (_, e) in &edits.edits {
            let (list, light, object) = match *e {
                FrameEdit::LightLink { light, object } => (&mut t.unlit, light, object),
                FrameEdit::ShadowLink { light, object } => (&mut t.shadowless, light, object),
                _ => continue,
            };
            if let Some(l) = list.get_mut(light as usize)
                && !l.contains(&object)
            {
                l.push(object);
                t.any = true;
            }
        }
        t
    }

    /// True when no link applies.
    #[inline]
    pub fn is_empty(&self) -> bool {
        !self.any
    }

    /// Whether light `light` illuminates a surface of `object` directly (`None`: a point in
    /// free space, such as the camera, is always lit).
    #[inline]
    pub fn lights(&self, light: ObjectId, object: Option<ObjectId>) -> bool {
        match (self.any, object) {
            (true, Some(o)) => self
                .unlit
                .get(light.0 as usize)
                .is_none_or(|l| !l.contains(&o.0)),
            _ => true,
        }
    }

    /// The objects that cast no shadow from light `light`.
    #[inline]
    pub fn shadowless(&self, light: ObjectId) -> &[u32] {
        if !self.any {
            return &[];
        }
        self.shadowless
            .get(light.0 as usize)
            .map_or(&[], |l| l.as_slice())
    }

    /// Every object that casts no shadow from some light.
    pub fn all_shadowless(&self) -> impl Iterator<Item = u32> + '_ {
        self.shadowless.iter().flatten().copied()
    }
}
