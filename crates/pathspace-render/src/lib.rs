//! Rendering for pathspace: BSDFs, lights, the camera, film, integrators, the tile scheduler
//! and image output.

pub mod alpha;
pub mod bsdf;
pub mod camera;
pub mod compile;
pub mod coverage;
pub mod edit_state;
pub mod exr_file;
pub mod film;
pub mod image_io;
pub mod integrator;
pub mod interaction;
pub mod layers;
pub mod light;
pub mod link;
pub mod proxy;
pub mod render;
pub mod retarget;
pub mod scene;
pub mod session;

pub use camera::PerspectiveCamera;
pub use compile::{check_edits, compile_edits, compile_layers, load_edits};
pub use exr_file::{ExrCompression, ExrFile, ExrLayer, layer_name_error};
pub use film::{Film, PixelBounds, PixelFilter};
pub use image_io::{RgbImage, read_exr, write_image};
pub use integrator::bdpt::{Bdpt, Strategies};
pub use integrator::light::LightTracer;
pub use integrator::path::PathTracer;
pub use integrator::sppm::{
    EyeCache, PathRecords, Record, RecordBlock, Sppm, SppmSettings, SppmTimings,
};
pub use integrator::{PathSettings, PixelIntegrator};
pub use layers::{Layers, MAX_LAYER_NAME, MAX_LAYERS};
pub use render::{
    LightJob, RenderJob, RenderStats, SplatStats, light_images, render_film, render_light_paths,
    splat_light_paths,
};
pub use scene::RenderScene;
pub use session::{
    Estimator, MAX_RENDER_BYTES, Session, SessionSettings, SessionStats, render_bytes,
    sppm_radius_range,
};
