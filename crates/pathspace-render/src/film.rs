//! The film: per-pixel sums of radiance samples, kept in tiles so that each tile is owned by
//! one thread at a time. With the box filter each sample lands in exactly one pixel, so the
//! image is the plain per-pixel mean (Mitsuba `hdrfilm` + `box`).

use crate::image_io::RgbImage;
use pathspace_math::{PI, Rgb, Vec2};
use pathspace_scene::ReconstructionFilter;

/// Where in (or around) its pixel a sample lands. Filters are applied by importance sampling
/// (Ernst et al. 2006, as pbrt-v4): the offset is drawn from the filter itself, so every sample
/// has weight one and still belongs to exactly one pixel — no splatting across tiles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PixelFilter {
    /// Uniform over the pixel.
    Box,
    /// Gaussian of standard deviation `stddev` pixels around the pixel centre, truncated at
    /// 4 σ (Mitsuba's radius).
    Gaussian {
        /// Standard deviation in pixels.
        stddev: f32,
    },
}

impl From<ReconstructionFilter> for PixelFilter {
    fn from(f: ReconstructionFilter) -> Self {
        match f {
            ReconstructionFilter::Box => PixelFilter::Box,
            ReconstructionFilter::Gaussian { stddev } => PixelFilter::Gaussian { stddev },
        }
    }
}

impl PixelFilter {
    /// Sample position relative to the pixel's top-left corner.
    #[inline]
    pub fn offset(&self, u: Vec2) -> Vec2 {
        match self {
            PixelFilter::Box => u,
            PixelFilter::Gaussian { stddev } => {
                // Radial inverse CDF of a 2D Gaussian truncated at radius 4σ.
                let tail = (-8.0f32).exp();
                let r = stddev * (-2.0 * (1.0 - u.x * (1.0 - tail)).ln()).sqrt();
                let phi = 2.0 * PI * u.y;
                Vec2::new(0.5 + r * phi.cos(), 0.5 + r * phi.sin())
            }
        }
    }
}

/// A rectangle of pixels `[x0, x1) × [y0, y1)` (pbrt-v4's `--pixelbounds`, half-open): the part
/// of the frame a `--pixel-bounds` tile renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelBounds {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl PixelBounds {
    /// The whole `width` × `height` frame.
    pub fn full(width: u32, height: u32) -> Self {
        Self {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// Columns covered.
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Rows covered.
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// True when no pixel is covered.
    pub fn is_empty(&self) -> bool {
        self.width() == 0 || self.height() == 0
    }

    /// Whether pixel (x, y) is inside.
    #[inline]
    pub fn contains(&self, x: u32, y: u32) -> bool {
        (self.x0..self.x1).contains(&x) && (self.y0..self.y1).contains(&y)
    }
}

impl std::fmt::Display for PixelBounds {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{},{},{}", self.x0, self.y0, self.x1, self.y1)
    }
}

/// A rectangle of pixels with its own sample sums.
#[derive(Clone, Debug)]
pub struct Tile {
    /// Left pixel column.
    pub x0: u32,
    /// Top pixel row.
    pub y0: u32,
    /// Width.
    pub w: u32,
    /// Height.
    pub h: u32,
    /// Sums per pixel (row-major within the tile): the beauty pass, then each layer.
    pub sum: Vec<Rgb>,
    /// Samples taken per pixel so far.
    pub spp: u32,
}

/// Accumulated samples of a whole image, split into tiles.
#[derive(Clone, Debug)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The tiles, in row-major tile order.
    pub tiles: Vec<Tile>,
    /// Splat sums per pixel (beauty, then each layer), for estimators whose samples also land
    /// on other pixels (BDPT's light-tracing strategies); empty otherwise. A splat of value v,
    /// times the pixel count over the number of samples taken, estimates a box-filtered pixel.
    pub splats: Vec<Rgb>,
    /// Values per pixel: 1 (beauty) + number of layers.
    pub channels: usize,
    /// Only these pixels take samples (the others stay black but count theirs as taken);
    /// `None` = every pixel. Each pixel sample has its own random stream, so the pixels
    /// inside are bit for bit those of a full render.
    pub bounds: Option<PixelBounds>,
}

/// Edge length of a tile in pixels.
pub const TILE_SIZE: u32 = 16;

impl Film {
    /// An empty film for the beauty pass only.
    pub fn new(width: u32, height: u32) -> Self {
        Self::with_layers(width, height, 0)
    }

    /// An empty film with `layers` extra per-class layers.
    pub fn with_layers(width: u32, height: u32, layers: usize) -> Self {
        let channels = 1 + layers;
        let mut tiles = vec![];
        for y0 in (0..height).step_by(TILE_SIZE as usize) {
            for x0 in (0..width).step_by(TILE_SIZE as usize) {
                let (w, h) = (TILE_SIZE.min(width - x0), TILE_SIZE.min(height - y0));
                tiles.push(Tile {
                    x0,
                    y0,
                    w,
                    h,
                    sum: vec![Rgb::ZERO; (w * h) as usize * channels],
                    spp: 0,
                });
            }
        }
        Self {
            width,
            height,
            tiles,
            channels,
            splats: vec![],
            bounds: None,
        }
    }

    /// This film with splat sums (see [`Film::splats`]).
    pub fn with_splats(mut self) -> Self {
        self.splats = vec![Rgb::ZERO; (self.width * self.height) as usize * self.channels];
        self
    }

    /// Samples taken by pixel (x, y).
    pub fn spp_at(&self, x: u32, y: u32) -> u32 {
        let cols = self.width.div_ceil(TILE_SIZE);
        self.tiles[((y / TILE_SIZE) * cols + x / TILE_SIZE) as usize].spp
    }

    /// Pixel samples taken over the whole image.
    pub fn samples(&self) -> u64 {
        self.tiles
            .iter()
            .map(|t| (t.w * t.h) as u64 * t.spp as u64)
            .sum()
    }

    /// Fewest samples any pixel has.
    pub fn min_spp(&self) -> u32 {
        self.tiles.iter().map(|t| t.spp).min().unwrap_or(0)
    }

    /// The per-pixel mean (each tile divided by its own sample count).
    pub fn image(&self) -> RgbImage {
        self.channel(0)
    }

    /// Per-class layer `k` (0-based), as a per-pixel mean like the beauty pass.
    pub fn layer(&self, k: usize) -> RgbImage {
        self.channel(1 + k)
    }

    fn channel(&self, c: usize) -> RgbImage {
        let mut img = RgbImage::new(self.width as usize, self.height as usize);
        for t in &self.tiles {
            let inv = if t.spp > 0 { 1.0 / t.spp as f32 } else { 0.0 };
            for y in 0..t.h {
                for x in 0..t.w {
                    let i = (y * t.w + x) as usize * self.channels + c;
                    img.pixels[((t.y0 + y) * self.width + t.x0 + x) as usize] = t.sum[i] * inv;
                }
            }
        }
        let samples = self.samples();
        if !self.splats.is_empty() && samples > 0 {
            let scale = img.pixels.len() as f32 / samples as f32;
            for (p, out) in img.pixels.iter_mut().enumerate() {
                *out += self.splats[p * self.channels + c] * scale;
            }
        }
        img
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_math::Pcg32;

    #[test]
    fn gaussian_filter_offsets_have_the_filter_variance() {
        let f = PixelFilter::Gaussian { stddev: 0.5 };
        let mut rng = Pcg32::new(3, 4);
        let n = 200_000;
        let (mut sx, mut sxx, mut max_r) = (0.0f64, 0.0f64, 0.0f32);
        for _ in 0..n {
            let o = f.offset(rng.next_2d()) - Vec2::splat(0.5);
            sx += o.x as f64;
            sxx += (o.x * o.x) as f64;
            max_r = max_r.max(o.length());
        }
        let (mean, var) = (sx / n as f64, sxx / n as f64);
        assert!(mean.abs() < 5e-3, "mean {mean}");
        // Truncation at 4σ removes a 3e-4 tail; the variance is σ² = 0.25 to within 1%.
        assert!((var - 0.25).abs() < 0.0025, "variance {var}");
        assert!(max_r <= 2.0 + 1e-4, "radius {max_r}");
        let b = PixelFilter::Box.offset(Vec2::new(0.25, 0.75));
        assert_eq!(b, Vec2::new(0.25, 0.75));
    }

    #[test]
    fn tiles_cover_every_pixel_once() {
        let f = Film::new(37, 20);
        let mut seen = vec![0; 37 * 20];
        for t in &f.tiles {
            for y in 0..t.h {
                for x in 0..t.w {
                    seen[((t.y0 + y) * 37 + t.x0 + x) as usize] += 1;
                }
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
    }
}
