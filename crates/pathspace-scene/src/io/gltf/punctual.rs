//! `KHR_lights_punctual` lights and perspective cameras, in node space and pathspace's units
//! and conventions.
//!
//! Photometric to radiometric: glTF gives point and spot intensities in candela (lm/sr) and
//! directional illuminance in lux (lm/m²); pathspace's lights are in W/sr and W/m². Both divide
//! by 683 lm/W, the luminous efficacy of 555 nm light (the SI definition of the candela), which
//! is also what Blender's glTF importer and exporter use in their "Standard" lighting mode.

use super::Loader;
use crate::LightKind;
use crate::camera::{Camera, FovAxis};
use crate::error::SceneError;
use crate::limits::MAX_EMISSION;
use gltf::khr_lights_punctual::{Kind, Light};
use pathspace_math::{Mat4, Rgb, Transform, Vec3};

/// Lumens per watt: photometric glTF intensities divided by this are radiometric.
pub const LUMENS_PER_WATT: f32 = 683.0;

/// Rotation by 180° about y: maps pathspace's +z view / spot axis onto glTF's −z (and
/// pathspace's camera +x, which is image-left, onto glTF's −x, which is also image-left).
pub fn gltf_axes() -> Transform {
    Transform::from_matrix(Mat4::from_rotation_y(std::f32::consts::PI)).unwrap_or_default()
}

/// The light in its node's space.
pub fn light(loader: &Loader, l: &Light) -> Result<LightKind, SceneError> {
    let name = l
        .name()
        .map_or(format!("{}", l.index()), |n| format!("'{n}'"));
    let color = Rgb::from(l.color());
    let watts = color * (l.intensity() / LUMENS_PER_WATT);
    let ok = |v: f32| v.is_finite() && (0.0..=MAX_EMISSION).contains(&v);
    if !(ok(watts.x) && ok(watts.y) && ok(watts.z)) {
        return Err(loader.invalid(format!(
            "KHR_lights_punctual light {name}: colour × intensity / 683 must be finite and between 0 and {MAX_EMISSION:e}"
        )));
    }
    if l.range().is_some() {
        tracing::warn!(
            "{}: light {name}: 'range' is ignored (pathspace's lights fall off physically)",
            loader.file.display()
        );
    }
    Ok(match l.kind() {
        Kind::Point => LightKind::Point {
            position: Vec3::ZERO,
            intensity: watts,
        },
        Kind::Directional => LightKind::Directional {
            direction: Vec3::NEG_Z,
            irradiance: watts,
        },
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            let (inner, outer) = (inner_cone_angle, outer_cone_angle);
            if !(inner.is_finite() && outer.is_finite() && 0.0 <= inner && inner < outer)
                || outer > std::f32::consts::FRAC_PI_2
            {
                return Err(loader.invalid(format!(
                    "KHR_lights_punctual spot {name}: expected 0 ≤ innerConeAngle < outerConeAngle ≤ π/2, found {inner} and {outer}"
                )));
            }
            LightKind::Spot {
                to_world: gltf_axes(),
                intensity: watts,
                cutoff_angle: outer.to_degrees(),
                beam_width: inner.to_degrees(),
            }
        }
    })
}

/// A perspective camera with the node's pose filled in later; `None` for orthographic ones.
/// Also returns the image aspect ratio when the file gives one.
pub fn camera(
    loader: &Loader,
    c: &gltf::Camera,
) -> Result<Option<(Camera, Option<f32>)>, SceneError> {
    let name = c
        .name()
        .map_or(format!("{}", c.index()), |n| format!("'{n}'"));
    let gltf::camera::Projection::Perspective(p) = c.projection() else {
        return Ok(None);
    };
    let yfov = p.yfov();
    if !(yfov.is_finite() && yfov > 0.0 && yfov < std::f32::consts::PI) {
        return Err(loader.invalid(format!(
            "camera {name}: yfov must be between 0 and π radians, found {yfov}"
        )));
    }
    let near = p.znear();
    let far = p.zfar().unwrap_or(Camera::default().far_clip);
    if !(near.is_finite() && far.is_finite() && 0.0 < near && near < far) {
        return Err(loader.invalid(format!(
            "camera {name}: expected 0 < znear < zfar, found {near} and {far}"
        )));
    }
    let aspect = p.aspect_ratio().filter(|a| a.is_finite() && *a > 0.0);
    Ok(Some((
        Camera {
            to_world: gltf_axes().into(),
            fov: yfov.to_degrees(),
            fov_axis: FovAxis::Y,
            near_clip: near,
            far_clip: far,
        },
        aspect,
    )))
}
