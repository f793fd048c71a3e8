//! The film: per-pixel sums of radiance samples, kept in tiles so that each tile is owned by
//! one thread at a time. With the box filter each sample lands in exactly one pixel, so the
//! image is the plain per-pixel mean (Mitsuba `hdrfilm` + `box`).

use crate::image_io::RgbImage;
use pathspace_math::Rgb;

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
    /// Sum of sample values per pixel (row-major within the tile).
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
}

/// Edge length of a tile in pixels.
pub const TILE_SIZE: u32 = 16;

impl Film {
    /// An empty film.
    pub fn new(width: u32, height: u32) -> Self {
        let mut tiles = vec![];
        for y0 in (0..height).step_by(TILE_SIZE as usize) {
            for x0 in (0..width).step_by(TILE_SIZE as usize) {
                let (w, h) = (TILE_SIZE.min(width - x0), TILE_SIZE.min(height - y0));
                tiles.push(Tile {
                    x0,
                    y0,
                    w,
                    h,
                    sum: vec![Rgb::ZERO; (w * h) as usize],
                    spp: 0,
                });
            }
        }
        Self {
            width,
            height,
            tiles,
        }
    }

    /// Fewest samples any pixel has.
    pub fn min_spp(&self) -> u32 {
        self.tiles.iter().map(|t| t.spp).min().unwrap_or(0)
    }

    /// The per-pixel mean (each tile divided by its own sample count).
    pub fn image(&self) -> RgbImage {
        let mut img = RgbImage::new(self.width as usize, self.height as usize);
        for t in &self.tiles {
            let inv = if t.spp > 0 { 1.0 / t.spp as f32 } else { 0.0 };
            for y in 0..t.h {
                for x in 0..t.w {
                    img.pixels[((t.y0 + y) * self.width + t.x0 + x) as usize] =
                        t.sum[(y * t.w + x) as usize] * inv;
                }
            }
        }
        img
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
