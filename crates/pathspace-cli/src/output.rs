//! Writing a rendered frame: a compositing-ready EXR (beauty `RGBA`, layers `NAME.R/G/B/A`,
//! attributes; see docs/pipeline.md) or an 8-bit sRGB PNG of the beauty pass.

use anyhow::{Context, Result, bail};
use pathspace_render::{ExrCompression, ExrFile, ExrLayer, PixelBounds, RgbImage};
use std::path::Path;

/// `--exr-compression`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// ZIP over 16 scanlines (lossless; the default).
    Zip,
    /// PIZ wavelet (lossless).
    Piz,
    /// DWAA (lossy, small).
    Dwaa,
    /// Uncompressed.
    None,
}

impl From<Compression> for ExrCompression {
    fn from(c: Compression) -> Self {
        match c {
            Compression::Zip => ExrCompression::Zip,
            Compression::Piz => ExrCompression::Piz,
            Compression::Dwaa => ExrCompression::Dwaa,
            Compression::None => ExrCompression::None,
        }
    }
}

/// How EXR files are written.
#[derive(Clone, Copy, Debug)]
pub struct ExrOptions {
    /// Pixel data compression.
    pub compression: ExrCompression,
    /// 16-bit samples.
    pub half: bool,
    /// The pixels written (a `--pixel-bounds` tile), or the whole frame.
    pub window: Option<PixelBounds>,
}

/// Whether `path` names an EXR file.
pub fn is_exr(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
}

/// Write one frame: `named` are the layers, `expressions` the `--layer` arguments they came
/// from, `attributes` the render's string attributes.
pub fn write_frame(
    path: &Path,
    (beauty, alpha): (&RgbImage, &[f32]),
    named: &[(String, RgbImage)],
    expressions: &[(String, String)],
    options: ExrOptions,
    attributes: &[(String, String)],
) -> Result<()> {
    if !is_exr(path) {
        if options.window.is_some() {
            bail!("{}: --pixel-bounds tiles are EXR files", path.display());
        }
        return pathspace_render::write_image(path, beauty, &[])
            .with_context(|| "cannot write the image".to_string());
    }
    let layers: Vec<ExrLayer> = (named.iter())
        .map(|(name, image)| ExrLayer {
            name,
            image,
            expression: (expressions.iter())
                .find(|(n, _)| n == name)
                .map_or("", |(_, e)| e.as_str()),
        })
        .collect();
    let window = options
        .window
        .unwrap_or(PixelBounds::full(beauty.width as u32, beauty.height as u32));
    let file = ExrFile::from_render(
        beauty,
        Some(alpha),
        &layers,
        window,
        options.half,
        options.compression,
        attributes,
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    file.write(path)
        .with_context(|| "cannot write the image".to_string())
}

/// The channels of a frame as tev shows them: name and planar samples, in the EXR's names.
pub fn planes(
    beauty: &RgbImage,
    alpha: Option<&[f32]>,
    named: &[(String, RgbImage)],
) -> Vec<(String, Vec<f32>)> {
    let mut out = vec![];
    let mut push = |prefix: String, img: &RgbImage| {
        for (c, ch) in ["R", "G", "B"].iter().enumerate() {
            out.push((
                format!("{prefix}{ch}"),
                img.pixels.iter().map(|p| p[c]).collect(),
            ));
        }
        if let Some(a) = alpha {
            out.push((format!("{prefix}A"), a.to_vec()));
        }
    };
    push(String::new(), beauty);
    for (name, img) in named {
        push(format!("{name}."), img);
    }
    out
}
