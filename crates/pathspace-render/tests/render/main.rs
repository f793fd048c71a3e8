//! Integration tests of rendering, in one binary (each test binary is a full LTO link).

mod agree;
mod analytic;
mod bdpt;
mod caustics;
mod consistency;
mod edits;
mod environment_map;
mod gallery;
mod gltf;
mod layers;
mod linking;
mod proxies;
mod records;
mod reference;
mod robust;
mod session;
mod walk;
