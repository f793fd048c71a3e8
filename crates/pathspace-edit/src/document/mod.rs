//! The edit document (`*.edits.json`, format version 1): named regions and an ordered stack of
//! edits, each with a name, an enabled flag, a path filter (either syntax) and its parameters;
//! every transform, region and colour parameter is a value or a keyframe track. Loading checks
//! everything against the scene's names and lights and reports the JSON path of the offending
//! value; saving is atomic. `docs/edits.md` is the reference.
//!
//! `model` holds the types, `keyword` every enum's keywords (one table each, for reading and
//! writing), `read` the loader and its checks, `write` the JSON writer, `preset` the linking
//! presets and `moved` the check of which vertex a retarget moves.

mod error;
mod keyword;
mod model;
mod moved;
mod preset;
mod read;
mod write;

pub use error::{EditError, Location};
pub use model::{
    Anchor, Bend, Edit, EditDocument, EditKind, Filter, NamedRegion, ObjectRef, RegionShape,
    RetargetMode, Side, Syntax, TransformTracks, VERSION,
};
