//! The document's types: regions, edits and their parameters, as values or tracks.

use crate::track::Track;
use pathspace_math::Vec3;
use pathspace_paths::{Names, Pattern};

/// The format version this build reads and writes.
pub const VERSION: u64 = 1;

/// A whole edit document.
#[derive(Clone, Debug, PartialEq)]
pub struct EditDocument {
    /// Named regions, in file order (region id = index).
    pub regions: Vec<NamedRegion>,
    /// The edit stack, applied in order.
    pub edits: Vec<Edit>,
}

/// A region with a name that filters (`@name`) and edits refer to.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedRegion {
    /// Its name.
    pub name: String,
    /// Its shape.
    pub shape: RegionShape,
}

/// Shapes of document regions.
#[derive(Clone, Debug, PartialEq)]
pub enum RegionShape {
    /// A ball.
    Sphere {
        /// Centre.
        center: Track<Vec3>,
        /// Radius.
        radius: Track<f32>,
    },
    /// An oriented box.
    Box {
        /// Centre.
        center: Track<Vec3>,
        /// Half extents.
        half: Track<Vec3>,
        /// Euler rotation in degrees (x, then y, then z).
        rotate: Track<Vec3>,
    },
}

/// Syntax of a filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Syntax {
    /// Extended Heckbert, light → eye.
    Heckbert,
    /// OSL light path expressions, eye → light.
    Lpe,
}

/// A path filter as written, and parsed.
#[derive(Clone, Debug, PartialEq)]
pub struct Filter {
    /// The text.
    pub text: String,
    /// Its syntax.
    pub syntax: Syntax,
    /// The parsed pattern.
    pub pattern: Pattern,
}

/// One edit of the stack.
#[derive(Clone, Debug, PartialEq)]
pub struct Edit {
    /// Name shown to the user.
    pub name: String,
    /// Disabled edits are kept but not applied.
    pub enabled: bool,
    /// Which paths it applies to (for a preset, its fixed filter,
    /// [`EditKind::preset_filter`]; not written).
    pub filter: Filter,
    /// What it does.
    pub kind: EditKind,
}

/// Which sub-path an edit changes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Light sub-paths (photons).
    Light,
    /// Eye sub-paths (reflections seen by the camera).
    Eye,
}

/// Which matching vertices a retarget moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RetargetMode {
    /// Only those inside the source region.
    Region,
    /// Every vertex matching the filter.
    All,
}

/// The point a retarget transform is relative to.
#[derive(Clone, Debug, PartialEq)]
pub enum Anchor {
    /// The source region's centre.
    Region,
    /// An object's origin.
    Object(String),
    /// A point.
    Point(Track<Vec3>),
}

/// An affine transform as tracks: scale, then rotation (Euler degrees x, y, z), then
/// translation, about an anchor.
#[derive(Clone, Debug, PartialEq)]
pub struct TransformTracks {
    /// Translation.
    pub translate: Track<Vec3>,
    /// Rotation in degrees.
    pub rotate: Track<Vec3>,
    /// Scale per axis.
    pub scale: Track<Vec3>,
}

/// A bent retarget segment: a quadratic curve through a control point, traced as pieces.
#[derive(Clone, Debug, PartialEq)]
pub struct Bend {
    /// Control point.
    pub control: Track<Vec3>,
    /// Straight pieces the curve is traced as.
    pub segments: u32,
}

/// What an edit does.
#[derive(Clone, Debug, PartialEq)]
pub enum EditKind {
    /// Move where matching paths land.
    Retarget {
        /// Light or eye sub-paths.
        side: Side,
        /// Which vertices move.
        mode: RetargetMode,
        /// Source region (required for mode `region`).
        region: Option<String>,
        /// What the transform is relative to.
        anchor: Anchor,
        /// The transform.
        transform: TransformTracks,
        /// Optional bend.
        bend: Option<Bend>,
    },
    /// Change the colour of matching paths' contributions.
    Color {
        /// RGB scale.
        scale: Track<Vec3>,
        /// RGB offset.
        offset: Track<Vec3>,
        /// Hue rotation in degrees.
        hue: Track<f32>,
        /// Saturation factor (1 = unchanged).
        saturation: Track<f32>,
    },
    /// A proxy of an object that only matching paths see.
    Proxy {
        /// The object.
        object: String,
        /// Its transform relative to the object.
        transform: TransformTracks,
    },
    /// Preset `light_link`: the light does not illuminate the object (paths whose first
    /// surface from the light is the object carry no light). Filter `L_{light} X_{object}`.
    LightLink {
        /// The light (an emitter object).
        light: ObjectRef,
        /// The object it does not light.
        object: ObjectRef,
    },
    /// Preset `shadow_link`: the object casts no shadow from the light (the segment leaving
    /// the light ignores it). Filter `L_{light}`.
    ShadowLink {
        /// The light (an emitter object).
        light: ObjectRef,
        /// The object that casts no shadow from it.
        object: ObjectRef,
    },
    /// Preset `shadow_proxy`: the object's shadow is cast by a proxy placed by `transform`
    /// (a proxy for `L X_!{object} E`).
    ShadowProxy {
        /// The object.
        object: String,
        /// The proxy's transform relative to the object.
        transform: TransformTracks,
    },
}

impl EditKind {
    /// The fixed filter of a preset (Heckbert notation), `None` for the other edits.
    pub fn preset_filter(&self) -> Option<String> {
        match self {
            EditKind::LightLink { light, object } => {
                Some(format!("L_{{{}}} X_{{{}}}", light.name, object.name))
            }
            EditKind::ShadowLink { light, .. } => Some(format!("L_{{{}}}", light.name)),
            EditKind::ShadowProxy { object, .. } => Some(format!("L X_!{{{object}}} E")),
            EditKind::Retarget { .. } | EditKind::Color { .. } | EditKind::Proxy { .. } => None,
        }
    }
}

/// An object an edit names: as written (a name or a decimal id) and the id it resolves to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObjectRef {
    /// The name as written.
    pub name: String,
    /// The scene's object id.
    pub id: u32,
}

impl EditDocument {
    /// An empty document.
    pub fn new() -> Self {
        Self {
            regions: vec![],
            edits: vec![],
        }
    }

    /// The scene's names (objects and light classes, from `pathspace_scene::scene_names`) with
    /// this document's regions in place of any others, for its filters.
    pub fn names(&self, scene: &Names) -> Names {
        scene
            .clone()
            .with_regions(self.regions.iter().map(|r| r.name.clone()).collect())
    }
}

impl Default for EditDocument {
    fn default() -> Self {
        Self::new()
    }
}
