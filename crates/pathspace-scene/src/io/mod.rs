//! Scene file loaders: Mitsuba 3 XML scenes and OBJ / PLY meshes.

pub mod mitsuba;
pub mod obj;
pub mod ply;

pub use mitsuba::{load_mitsuba, load_mitsuba_str};
