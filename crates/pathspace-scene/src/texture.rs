//! Textures: constants and bitmaps (PNG/JPEG, sRGB-decoded to linear).

use pathspace_math::color::srgb_to_linear;
use pathspace_math::{Rgb, Vec2};
use std::sync::Arc;

/// A linear-RGB bitmap with bilinear lookup and repeat wrapping.
#[derive(Clone, Debug)]
pub struct Bitmap {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Row-major texels, row 0 at the top.
    pub texels: Vec<Rgb>,
}

impl Bitmap {
    /// Decode an 8-bit image file; sRGB values are linearised when `srgb` is set.
    pub fn load(path: &std::path::Path, srgb: bool) -> Result<Self, String> {
        Ok(Self::from_image(
            image::open(path).map_err(|e| e.to_string())?,
            srgb,
        ))
    }

    /// A decoded image; sRGB values are linearised when `srgb` is set.
    pub fn from_image(img: image::DynamicImage, srgb: bool) -> Self {
        let img = img.to_rgb8();
        let (w, h) = img.dimensions();
        let lut: Vec<f32> = (0..256)
            .map(|i| {
                if srgb {
                    srgb_to_linear(i as f32 / 255.0)
                } else {
                    i as f32 / 255.0
                }
            })
            .collect();
        let texels = img
            .pixels()
            .map(|p| Rgb::new(lut[p[0] as usize], lut[p[1] as usize], lut[p[2] as usize]))
            .collect();
        Self {
            width: w as usize,
            height: h as usize,
            texels,
        }
    }

    /// Bilinearly filtered lookup; `uv` (0,0) is the bottom-left, as in Mitsuba.
    pub fn eval(&self, uv: Vec2) -> Rgb {
        let x = uv.x * self.width as f32 - 0.5;
        let y = (1.0 - uv.y) * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |xi: i64, yi: i64| {
            let xi = xi.rem_euclid(self.width as i64) as usize;
            let yi = yi.rem_euclid(self.height as i64) as usize;
            self.texels[yi * self.width + xi]
        };
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = texel(x0, y0) * (1.0 - fx) + texel(x0 + 1, y0) * fx;
        let bottom = texel(x0, y0 + 1) * (1.0 - fx) + texel(x0 + 1, y0 + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// Mean texel value.
    pub fn mean(&self) -> Rgb {
        self.texels.iter().copied().sum::<Rgb>() / self.texels.len().max(1) as f32
    }
}

/// A spatially varying RGB parameter.
#[derive(Clone, Debug)]
pub enum Texture {
    /// The same value everywhere.
    Constant(Rgb),
    /// A bitmap looked up by surface uv.
    Bitmap(Arc<Bitmap>),
}

impl Texture {
    /// Value at texture coordinates `uv`.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap(b) => b.eval(uv),
        }
    }

    /// Average value (for light power and lobe selection heuristics).
    pub fn mean(&self) -> Rgb {
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap(b) => b.mean(),
        }
    }
}

impl From<Rgb> for Texture {
    fn from(c: Rgb) -> Self {
        Texture::Constant(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bitmap_lookup_interpolates_and_wraps() {
        let b = Bitmap {
            width: 2,
            height: 1,
            texels: vec![Rgb::ZERO, Rgb::ONE],
        };
        // Texel centres at u = 0.25 and 0.75.
        assert!((b.eval(Vec2::new(0.25, 0.5)) - Rgb::ZERO).length() < 1e-6);
        assert!((b.eval(Vec2::new(0.75, 0.5)) - Rgb::ONE).length() < 1e-6);
        assert!((b.eval(Vec2::new(0.5, 0.5)) - Rgb::splat(0.5)).length() < 1e-6);
        assert!((b.eval(Vec2::new(1.25, 0.5)) - Rgb::ZERO).length() < 1e-6);
    }
}
