//! Integration tests of rendering, in one binary (each test binary is a full LTO link).

mod analytic;
mod caustics;
mod consistency;
mod edits;
mod layers;
mod proxies;
mod records;
mod reference;
mod session;
