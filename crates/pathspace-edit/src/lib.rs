//! Edits of pathspace: the layered, versioned edit document (`*.edits.json`) with keyframe
//! tracks, and its compilation per frame time into what the integrators consult. Below
//! rendering: it knows paths only through `pathspace-paths` and space through `pathspace-math`.

pub mod document;
pub mod frame;
pub mod track;

pub use document::{
    Anchor, Bend, Edit, EditDocument, EditError, EditKind, Filter, Location, NamedRegion,
    ObjectRef, RegionShape, RetargetMode, Side, Syntax, TransformTracks, VERSION,
};
pub use frame::{ColorOp, FrameEdit, FrameEdits, affine};
pub use track::{Animatable, Interp, Track};
