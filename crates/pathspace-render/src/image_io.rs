//! Image files: OpenEXR (linear float RGB plus named layers, via `exr`) and PNG (8-bit sRGB,
//! via `image`). Files are written to a temporary name beside the target and renamed, so a
//! reader never sees a half-written file.

use exr::prelude::*;
use pathspace_math::Rgb;
use pathspace_math::color::linear_to_srgb;
use std::path::{Path, PathBuf};

/// A linear RGB image, row-major with row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixels.
    pub pixels: Vec<Rgb>,
}

impl RgbImage {
    /// A black image.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            pixels: vec![Rgb::ZERO; width * height],
        }
    }

    /// Mean over all pixels.
    pub fn mean(&self) -> Rgb {
        let s = self.pixels.iter().fold([0f64; 3], |a, p| {
            [a[0] + p.x as f64, a[1] + p.y as f64, a[2] + p.z as f64]
        });
        let n = self.pixels.len().max(1) as f64;
        Rgb::new((s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32)
    }
}

/// Why an image could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The file name has no supported extension.
    #[error("{0}: unsupported image format (expected .exr or .png)")]
    Format(PathBuf),
    /// Encoding or file system failure.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Cause.
        message: String,
    },
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> ImageError {
    ImageError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// A temporary file beside `path` (same file system, so the rename is atomic).
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

fn write_atomic(
    path: &Path,
    write: impl FnOnce(&Path) -> std::result::Result<(), String>,
) -> std::result::Result<(), ImageError> {
    let tmp = temp_path(path);
    match write(&tmp) {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io_err(path, e)
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(io_err(path, e))
        }
    }
}

/// Write bytes atomically (a temporary file beside `path`, then renamed).
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> std::result::Result<(), ImageError> {
    write_atomic(path, |tmp| {
        std::fs::write(tmp, bytes).map_err(|e| e.to_string())
    })
}

/// Write an EXR with the beauty pass as `R`, `G`, `B` and each extra layer as `NAME.R` etc.
/// (float samples, ZIP compression, no alpha; see [`crate::exr_file`] for the full form).
pub fn write_exr(
    path: &Path,
    beauty: &RgbImage,
    layers: &[(String, RgbImage)],
) -> std::result::Result<(), ImageError> {
    let layers: Vec<_> = (layers.iter())
        .map(|(name, image)| crate::exr_file::ExrLayer {
            name,
            image,
            expression: "",
        })
        .collect();
    let window = crate::film::PixelBounds::full(beauty.width as u32, beauty.height as u32);
    crate::exr_file::ExrFile::from_render(
        beauty,
        None,
        &layers,
        window,
        false,
        Default::default(),
        &[],
    )
    .map_err(|e| io_err(path, e))?
    .write(path)
}

/// Write an 8-bit sRGB PNG (values clamped to [0, 1] after the transfer function).
pub fn write_png(path: &Path, img: &RgbImage) -> std::result::Result<(), ImageError> {
    let bytes: Vec<u8> = img
        .pixels
        .iter()
        .flat_map(|p| {
            p.to_array()
                .map(|v| (linear_to_srgb(v.max(0.0)).clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
        })
        .collect();
    write_atomic(path, |tmp| {
        image::save_buffer_with_format(
            tmp,
            &bytes,
            img.width as u32,
            img.height as u32,
            image::ColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| e.to_string())
    })
}

/// Write by extension: `.exr` (with layers) or `.png` (beauty only).
pub fn write_image(
    path: &Path,
    beauty: &RgbImage,
    layers: &[(String, RgbImage)],
) -> std::result::Result<(), ImageError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("exr") => write_exr(path, beauty, layers),
        Some("png") => write_png(path, beauty),
        _ => Err(ImageError::Format(path.to_path_buf())),
    }
}

/// Read the `R`, `G`, `B` channels (or `PREFIX.R` ... when `layer` is given) of an EXR.
pub fn read_exr(path: &Path, layer: Option<&str>) -> std::result::Result<RgbImage, ImageError> {
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| io_err(path, e))?;
    let size = image.layer_data.size;
    let (w, h) = (size.width(), size.height());
    let mut out = RgbImage::new(w, h);
    for (c, name) in ["R", "G", "B"].iter().enumerate() {
        let full = match layer {
            Some(l) => format!("{l}.{name}"),
            None => name.to_string(),
        };
        let ch = image
            .layer_data
            .channel_data
            .list
            .iter()
            .find(|ch| ch.name.to_string() == full)
            .ok_or_else(|| io_err(path, format!("no channel '{full}'")))?;
        for (i, v) in ch.sample_data.values_as_f32().enumerate() {
            out.pixels[i][c] = v;
        }
    }
    Ok(out)
}

/// Relative MSE: mean over pixels and channels of (a − b)² / (b² + 0.01), with `b` the reference.
pub fn rel_mse(a: &RgbImage, reference: &RgbImage) -> f64 {
    let mut sum = 0.0f64;
    for (p, q) in a.pixels.iter().zip(&reference.pixels) {
        for c in 0..3 {
            let (x, y) = (p[c] as f64, q[c] as f64);
            sum += (x - y).powi(2) / (y * y + 1e-2);
        }
    }
    sum / (3 * a.pixels.len().max(1)) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_round_trips_with_layers_and_leaves_no_temp_file() {
        let dir = std::env::temp_dir().join(format!("pathspace-exr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut img = RgbImage::new(3, 2);
        for (i, p) in img.pixels.iter_mut().enumerate() {
            *p = Rgb::new(i as f32, 0.5 * i as f32, -1.0);
        }
        let layer = RgbImage {
            pixels: img.pixels.iter().map(|p| *p * 2.0).collect(),
            ..img.clone()
        };
        let path = dir.join("t.exr");
        write_exr(&path, &img, &[("caustics".into(), layer.clone())]).unwrap();
        assert_eq!(read_exr(&path, None).unwrap(), img);
        assert_eq!(read_exr(&path, Some("caustics")).unwrap(), layer);
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_longest_layer_name_round_trips_and_a_longer_one_is_refused() {
        let dir = std::env::temp_dir().join(format!("pathspace-exr-name-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let img = RgbImage::new(2, 2);
        let path = dir.join("t.exr");
        let longest = "n".repeat(crate::MAX_LAYER_NAME);
        write_exr(&path, &img, &[(longest.clone(), img.clone())]).unwrap();
        assert_eq!(read_exr(&path, Some(&longest)).unwrap(), img);
        let longer = "n".repeat(crate::MAX_LAYER_NAME + 1);
        let e = write_exr(&path, &img, &[(longer, img.clone())]).unwrap_err();
        assert!(e.to_string().contains("too long"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unsupported_extension_is_an_error() {
        assert!(matches!(
            write_image(Path::new("x.tiff"), &RgbImage::new(1, 1), &[]),
            Err(ImageError::Format(_))
        ));
    }
}
