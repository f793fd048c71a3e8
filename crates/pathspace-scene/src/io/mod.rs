//! Scene file loaders: Mitsuba 3 XML scenes and OBJ / PLY meshes.

pub mod mitsuba;
pub mod obj;
pub mod ply;

pub use mitsuba::{
    LoadOptions, load_mitsuba, load_mitsuba_str, load_mitsuba_str_with, load_mitsuba_with,
};
