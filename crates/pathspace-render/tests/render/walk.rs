//! The shared path walk: defects that came from four diverging copies of the per-vertex state,
//! each held by a test that fails on it.

use crate::agree::{
    Estimate, Setup, assert_agree, assert_pixels_agree, edits, object_mask, renders, scene,
};
use pathspace_render::Estimator;

/// An identity light-side retarget (here the first key of a track that starts at zero) must
/// leave the path tracer's image unchanged: the path tracer leaves out exactly the paths a
/// retarget applies to, and the light tracer beside it must add exactly those back — an
/// identity move included. (It used to splat only paths that "moved", so the floor patch lost
/// its direct light.)
#[test]
fn an_identity_light_side_retarget_leaves_the_path_traced_image_unchanged() {
    let scene = scene("caustic-box.xml");
    let doc = r#"{"version": 1,
        "regions": {"Q": {"type": "sphere", "center": [0.3, 0, 0.6], "radius": 0.5}},
        "edits": [{"type": "retarget", "region": "Q", "filter": "L X_floor@Q",
                   "transform": {"translate": {"keys": [{"t": 0, "v": [0, 0, 0]},
                                                        {"t": 1, "v": [0.5, 0, 0]}]}}}]}"#;
    let setup = Setup::new(Estimator::Path, 8, (48, 36));
    let plain = renders(&scene, None, setup, 0..8);
    let edited = renders(&scene, Some(edits(&scene, doc, 0.0)), setup, 0..8);
    assert_pixels_agree("pt, identity retarget", &edited, &plain);
}

/// SPPM's eye pass collects environment emission where camera rays escape, as it collects
/// area emission: the background is the environment's radiance exactly (it was black), and
/// the lit objects agree with the path tracer.
#[test]
fn sppm_shows_a_constant_environment_where_camera_rays_escape() {
    let scene = scene("environment.xml");
    let size = (48, 36);
    let ball = object_mask(&scene, size, Some("ball"), &|_| true);
    let background = object_mask(&scene, size, None, &|_| true);
    assert!(background.iter().filter(|b| **b).count() > 100);
    let sppm = renders(&scene, None, Setup::new(Estimator::Sppm, 4, size), 0..2);
    for run in &sppm {
        for (v, _) in run.iter().zip(&background).filter(|(_, b)| **b) {
            assert!((v - 0.8).abs() < 1e-5, "background {v}, expected 0.8");
        }
    }
    // The ball is lit by photons from the environment: within noise of the path tracer. The
    // whole ball's sum is compared: SPPM's kernel blurs light within the ball's surface, which
    // conserves the sum up to the silhouette's few pixels (their radius is a pixel footprint).
    let pt = renders(&scene, None, Setup::new(Estimator::Path, 32, size), 0..8);
    let sppm = renders(&scene, None, Setup::new(Estimator::Sppm, 32, size), 0..8);
    assert_agree(
        "environment",
        &[(
            "ball",
            Estimate::window(&pt, &ball),
            Estimate::window(&sppm, &ball),
        )],
    );
}

/// Light tracing and SPPM's photon pass build their light paths with the same walk, so both
/// apply Veach's adjoint correction for shading normals (the photon pass used not to): on a
/// diffuse bunny with interpolated normals, and on an octahedron whose shading normals are 55°
/// from its faces' (where leaving the correction out of one of them changes the light the
/// floor gets from it by tens of percent), they estimate the same transport.
#[test]
fn light_tracing_and_sppm_agree_on_a_mesh_with_shading_normals() {
    let scene = scene("bunny-diffuse.xml");
    let size = (64, 48);
    let bunny = object_mask(&scene, size, Some("bunny"), &|_| true);
    let floor = object_mask(&scene, size, Some("floor"), &|_| true);
    let octahedron = object_mask(&scene, size, Some("octahedron"), &|_| true);
    let lt = renders(&scene, None, Setup::new(Estimator::Light, 48, size), 0..8);
    let sppm = renders(
        &scene,
        None,
        Setup {
            photons: 40_000,
            ..Setup::new(Estimator::Sppm, 24, size)
        },
        0..8,
    );
    assert_agree(
        "shading normals, lt vs sppm",
        &[
            (
                "bunny",
                Estimate::window(&lt, &bunny),
                Estimate::window(&sppm, &bunny),
            ),
            (
                "floor",
                Estimate::window(&lt, &floor),
                Estimate::window(&sppm, &floor),
            ),
            (
                "octahedron",
                Estimate::window(&lt, &octahedron),
                Estimate::window(&sppm, &octahedron),
            ),
        ],
    );
}
