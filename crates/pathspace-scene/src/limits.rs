//! What the scene loader accepts: ranges that keep every computation of the renderer finite
//! (README, "Input limits"). Values outside them are errors naming the file, line and column.

/// Largest coordinate, translation, radius and transform matrix entry (and inverse entry) in
/// world units: squares and products of two such values stay far from `f32::MAX`.
pub const MAX_COORDINATE: f32 = 1e9;

/// Largest radiance, intensity or irradiance channel of a light.
pub const MAX_EMISSION: f32 = 1e9;

/// Index of refraction range of dielectrics and plastics (each of `int_ior` and `ext_ior`).
pub const IOR_RANGE: (f32, f32) = (1.0, 10.0);

/// Largest `eta` and `k` channel of a conductor.
pub const MAX_CONDUCTOR_IOR: f32 = 100.0;

/// Microfacet roughness range (`alpha`, `alpha_u`, `alpha_v`); Mitsuba clamps below 1e-4.
pub const ALPHA_RANGE: (f32, f32) = (1e-4, 4.0);

/// Largest standard deviation of the Gaussian pixel filter, in pixels.
pub const MAX_FILTER_STDDEV: f32 = 64.0;

/// Deepest element nesting of a scene file (the loader recurses through nested BSDFs).
pub const MAX_NESTING: usize = 64;
