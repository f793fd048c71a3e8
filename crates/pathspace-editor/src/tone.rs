//! Display transforms of the preview: exposure in stops, then plain sRGB (clipped) or a filmic
//! curve (Narkowicz 2015's fit of the ACES reference rendering transform) before the sRGB
//! encoding.

use pathspace_math::color::linear_to_srgb;
use pathspace_render::RgbImage;

/// The display transform.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tonemap {
    /// Linear values clipped to [0, 1], sRGB-encoded.
    Srgb,
    /// A filmic shoulder (ACES fit), sRGB-encoded.
    Filmic,
}

impl Tonemap {
    /// The protocol's keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            Tonemap::Srgb => "srgb",
            Tonemap::Filmic => "filmic",
        }
    }

    /// From the protocol's keyword.
    pub fn from_keyword(s: &str) -> Option<Self> {
        [Tonemap::Srgb, Tonemap::Filmic]
            .into_iter()
            .find(|t| t.keyword() == s)
    }
}

/// Narkowicz 2015, "ACES Filmic Tone Mapping Curve".
#[inline]
fn aces(x: f32) -> f32 {
    let (a, b, c, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
    ((x * (a * x + b)) / (x * (c * x + d) + e)).clamp(0.0, 1.0)
}

/// RGBA8 of `img` at `exposure` stops through `tonemap` (non-finite values show black).
pub fn tone_map(img: &RgbImage, exposure: f32, tonemap: Tonemap) -> Vec<u8> {
    let gain = exposure.exp2();
    let mut out = Vec::with_capacity(img.pixels.len() * 4);
    for p in &img.pixels {
        for v in p.to_array() {
            let v = if v.is_finite() {
                (v * gain).max(0.0)
            } else {
                0.0
            };
            let v = match tonemap {
                Tonemap::Srgb => v.min(1.0),
                Tonemap::Filmic => aces(v),
            };
            out.push((linear_to_srgb(v) * 255.0 + 0.5) as u8);
        }
        out.push(255);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_math::Rgb;

    #[test]
    fn exposure_doubles_per_stop_and_non_finite_is_black() {
        let mut img = RgbImage::new(3, 1);
        img.pixels = vec![Rgb::splat(0.25), Rgb::splat(f32::NAN), Rgb::splat(4.0)];
        let a = tone_map(&img, 1.0, Tonemap::Srgb);
        let b = tone_map(&img, 0.0, Tonemap::Srgb);
        assert_eq!(a[0], (linear_to_srgb(0.5) * 255.0 + 0.5) as u8);
        assert_eq!(b[0], (linear_to_srgb(0.25) * 255.0 + 0.5) as u8);
        assert_eq!(&a[4..8], &[0, 0, 0, 255]);
        assert_eq!(a[8], 255);
        let f = tone_map(&img, 0.0, Tonemap::Filmic);
        assert!(
            f[8] < 255 && f[8] > 200,
            "the shoulder compresses highlights"
        );
    }
}
