//! Render settings read from the scene file (film, sampler, integrator); the CLI overrides them.

/// Pixel reconstruction filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ReconstructionFilter {
    /// Each sample counts for the pixel it lands in.
    Box,
    /// Gaussian with standard deviation in pixels (rendered as box; see the project docs).
    Gaussian {
        /// Standard deviation in pixels.
        stddev: f32,
    },
}

/// Film resolution and filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmSettings {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Reconstruction filter.
    pub filter: ReconstructionFilter,
}

impl Default for FilmSettings {
    fn default() -> Self {
        Self {
            width: 768,
            height: 576,
            filter: ReconstructionFilter::Box,
        }
    }
}

/// Integrator parameters, with Mitsuba's meaning.
#[derive(Clone, Debug, PartialEq)]
pub struct IntegratorSettings {
    /// The file's integrator type (`path`, ...).
    pub kind: String,
    /// Longest path in segments; 1 = emitters seen directly; -1 = unlimited.
    pub max_depth: i32,
    /// Depth from which Russian roulette starts.
    pub rr_depth: u32,
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        Self {
            kind: "path".into(),
            max_depth: -1,
            rr_depth: 5,
        }
    }
}

/// Everything the file says about how to render it.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Film.
    pub film: FilmSettings,
    /// Samples per pixel (sampler `sample_count`).
    pub spp: u32,
    /// Integrator.
    pub integrator: IntegratorSettings,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            film: FilmSettings::default(),
            spp: 4,
            integrator: IntegratorSettings::default(),
        }
    }
}
