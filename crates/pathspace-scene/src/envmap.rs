//! Lat-long environment maps (Mitsuba 3's `envmap`): loading `.exr` and `.hdr` files and the
//! map between directions and texture coordinates.
//!
//! | parameter  | type      | default  | meaning                                   |
//! |------------|-----------|----------|-------------------------------------------|
//! | `filename` | string    | required | lat-long `.exr` (R, G, B) or `.hdr` image |
//! | `scale`    | float     | 1        | multiplier on the radiance                |
//! | `to_world` | transform | identity | orientation (local +y is up)              |
//!
//! Orientation (Mitsuba's): a local direction d maps to u = atan2(d.x, −d.z) / 2π (wrapped
//! into [0, 1)) and v = acos(d.y) / π, with row 0 of the image at v = 0 (up). Texel (j, i)
//! lies at u = (j + ½) / width (texel-centred, wrapping) and v = i / (height − 1) (rows at the
//! poles), interpolated bilinearly, as Mitsuba 3.9 evaluates it (checked by probing its
//! `envmap` with a 4 × 3 map). Texels must be finite and non-negative,
//! and some texel must be positive: anything else is an error, not clamped.

use crate::texture::Bitmap;
use pathspace_math::{PI, Rgb, Vec2, Vec3};
use std::path::Path;

/// Texture coordinates of a local direction.
#[inline]
pub fn direction_to_uv(d: Vec3) -> Vec2 {
    let u = d.x.atan2(-d.z) * (0.5 / PI);
    Vec2::new(u - u.floor(), d.y.clamp(-1.0, 1.0).acos() / PI)
}

/// Local direction of texture coordinates `uv`.
#[inline]
pub fn uv_to_direction(uv: Vec2) -> Vec3 {
    let (sin_phi, cos_phi) = (2.0 * PI * uv.x).sin_cos();
    let (sin_theta, cos_theta) = (PI * uv.y).sin_cos();
    Vec3::new(sin_phi * sin_theta, cos_theta, -cos_phi * sin_theta)
}

/// Bilinear lookup at `uv`: texel-centred in u (wrapping), rows at the poles in v (clamped).
#[inline]
pub fn lookup(map: &Bitmap, uv: Vec2) -> Rgb {
    let (w, h) = (map.width, map.height);
    let x = uv.x * w as f32 - 0.5;
    let y = uv.y * (h.max(2) - 1) as f32;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let texel = |xi: i64, yi: i64| {
        let xi = xi.rem_euclid(w as i64) as usize;
        let yi = (yi.max(0) as usize).min(h - 1);
        map.texels[yi * w + xi]
    };
    let (x0, y0) = (x0 as i64, y0 as i64);
    let top = texel(x0, y0) * (1.0 - fx) + texel(x0 + 1, y0) * fx;
    let bottom = texel(x0, y0 + 1) * (1.0 - fx) + texel(x0 + 1, y0 + 1) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// Read a lat-long environment map (`.exr` or `.hdr`) as linear RGB, and check its texels.
pub fn load(path: &Path) -> Result<Bitmap, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let map = match ext.as_deref() {
        Some("exr") => load_exr(path)?,
        Some("hdr") => load_hdr(path)?,
        _ => return Err("an environment map must be an .exr or .hdr file".into()),
    };
    validate(&map)?;
    Ok(map)
}

fn load_exr(path: &Path) -> Result<Bitmap, String> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| e.to_string())?;
    let size = image.layer_data.size;
    let (width, height) = (size.width(), size.height());
    let mut texels = vec![Rgb::ZERO; width * height];
    for (c, name) in ["R", "G", "B"].iter().enumerate() {
        let ch = image
            .layer_data
            .channel_data
            .list
            .iter()
            .find(|ch| ch.name.to_string() == *name)
            .ok_or_else(|| format!("no channel '{name}' (expected R, G and B)"))?;
        for (t, v) in texels.iter_mut().zip(ch.sample_data.values_as_f32()) {
            t[c] = v;
        }
    }
    Ok(Bitmap {
        width,
        height,
        texels,
    })
}

fn load_hdr(path: &Path) -> Result<Bitmap, String> {
    let img = image::open(path).map_err(|e| e.to_string())?.to_rgb32f();
    let (w, h) = img.dimensions();
    Ok(Bitmap {
        width: w as usize,
        height: h as usize,
        texels: img.pixels().map(|p| Rgb::new(p[0], p[1], p[2])).collect(),
    })
}

/// Texels finite and non-negative, at least one positive, at least 2 × 2.
pub fn validate(map: &Bitmap) -> Result<(), String> {
    if map.width < 2 || map.height < 2 {
        return Err(format!(
            "an environment map needs at least 2 × 2 texels, this one has {} × {}",
            map.width, map.height
        ));
    }
    if let Some(i) = map
        .texels
        .iter()
        .position(|t| !t.is_finite() || t.min_element() < 0.0)
    {
        return Err(format!(
            "texel ({}, {}) is {:?}; environment texels must be finite and non-negative",
            i % map.width,
            i / map.width,
            map.texels[i].to_array()
        ));
    }
    if map.texels.iter().all(|t| t.max_element() == 0.0) {
        return Err("every texel is zero: the environment emits nothing".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uv_and_direction_round_trip_in_mitsubas_orientation() {
        // Up is v = 0; u = 0.5 looks along +z, u = 0.25 along +x.
        assert!((uv_to_direction(Vec2::new(0.3, 0.0)) - Vec3::Y).length() < 1e-6);
        assert!((direction_to_uv(Vec3::Z) - Vec2::new(0.5, 0.5)).length() < 1e-6);
        assert!((direction_to_uv(Vec3::X) - Vec2::new(0.25, 0.5)).length() < 1e-6);
        for uv in [
            Vec2::new(0.1, 0.2),
            Vec2::new(0.7, 0.9),
            Vec2::new(0.55, 0.5),
        ] {
            assert!((direction_to_uv(uv_to_direction(uv)) - uv).length() < 1e-5);
        }
    }

    #[test]
    fn lookup_matches_mitsubas_envmap() {
        // Texel (j, i) = (j + 1, 10 (i + 1), 0); values probed from Mitsuba 3.9.1's `envmap`.
        let texels = (0..3)
            .flat_map(|i| (0..4).map(move |j| Rgb::new(j as f32 + 1.0, 10.0 * (i + 1) as f32, 0.0)))
            .collect();
        let map = Bitmap {
            width: 4,
            height: 3,
            texels,
        };
        for (uv, mitsuba) in [
            ((0.125, 1.0), (1.0, 30.0)),
            ((0.375, 0.5), (2.0, 20.0)),
            ((0.25, 0.25), (1.5, 15.0)),
            ((0.0, 0.5), (2.5, 20.0)),
        ] {
            let v = lookup(&map, Vec2::new(uv.0, uv.1));
            assert!(
                (v - Rgb::new(mitsuba.0, mitsuba.1, 0.0)).length() < 1e-4,
                "{uv:?}: {v:?}"
            );
        }
    }

    #[test]
    fn bad_texels_and_empty_maps_are_errors() {
        let map = |t: Rgb| Bitmap {
            width: 2,
            height: 2,
            texels: vec![Rgb::ONE, t, Rgb::ONE, Rgb::ONE],
        };
        assert!(validate(&map(Rgb::ONE)).is_ok());
        assert!(
            validate(&map(Rgb::new(f32::NAN, 0.0, 0.0)))
                .unwrap_err()
                .contains("(1, 0)")
        );
        assert!(
            validate(&map(Rgb::splat(-1.0)))
                .unwrap_err()
                .contains("non-negative")
        );
        assert!(validate(&map(Rgb::splat(f32::INFINITY))).is_err());
        let zero = Bitmap {
            width: 2,
            height: 2,
            texels: vec![Rgb::ZERO; 4],
        };
        assert!(validate(&zero).unwrap_err().contains("every texel is zero"));
        let err = load(Path::new("/nonexistent/sky.png")).unwrap_err();
        assert!(err.contains(".exr or .hdr"), "{err}");
    }
}
