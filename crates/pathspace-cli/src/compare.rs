//! `pathspace compare`: error metrics of an image against a reference.

use anyhow::{Result, bail};
use pathspace_math::luminance;
use pathspace_render::read_exr;
use std::path::PathBuf;

/// Arguments of `pathspace compare`.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// The image to judge (EXR).
    pub image: PathBuf,
    /// The reference (EXR).
    pub reference: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Print relMSE and mean luminances.
pub fn run(a: CompareArgs) -> Result<()> {
    let img = read_exr(&a.image, None)?;
    let reference = read_exr(&a.reference, None)?;
    if (img.width, img.height) != (reference.width, reference.height) {
        bail!(
            "image is {}x{} but the reference is {}x{}",
            img.width,
            img.height,
            reference.width,
            reference.height
        );
    }
    let rel = pathspace_render::image_io::rel_mse(&img, &reference);
    let (li, lr) = (luminance(img.mean()), luminance(reference.mean()));
    if a.json {
        println!(
            "{{\"rel_mse\": {rel:.6e}, \"mean_luminance\": {li:.6}, \"reference_mean_luminance\": {lr:.6}, \"luminance_ratio\": {:.6}}}",
            li / lr
        );
    } else {
        println!(
            "relMSE {rel:.4e}  mean luminance {li:.5} vs {lr:.5} (ratio {:.4})",
            li / lr
        );
    }
    Ok(())
}
