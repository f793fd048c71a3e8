//! Rendering for pathspace: BSDFs, lights, the camera, film, integrators and image output.

pub mod bsdf;
