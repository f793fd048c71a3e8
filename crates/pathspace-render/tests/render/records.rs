//! Path records: for photons kept by SPPM, the token prefix agrees with the recorded vertex
//! positions and with the objects those positions lie on, and the budget is respected.

use pathspace_math::ray::spawn_ray;
use pathspace_math::{Ray, Vec3};
use pathspace_paths::Kind;
use pathspace_render::light::RenderLight;
use pathspace_render::{PathSettings, PerspectiveCamera, RenderScene, Sppm, SppmSettings};
use pathspace_scene::ObjectId;
use std::path::Path;
use std::sync::Arc;

fn caustic_box() -> Arc<RenderScene> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ))
}

fn sppm(scene: &Arc<RenderScene>, records: usize, iterations: u32) -> Sppm {
    let camera = PerspectiveCamera::new(&scene.scene.camera, 64, 48, 0.0);
    let settings = SppmSettings {
        records,
        ..SppmSettings::new(PathSettings::from_mitsuba(12, 5), 20_000)
    };
    let mut s = Sppm::new(scene.clone(), camera, settings, 11, None);
    for _ in 0..iterations {
        s.iterate();
    }
    s
}

/// Closeness of recorded and re-traced positions, relative to the scene size.
fn close(a: Vec3, b: Vec3, scene: &RenderScene) -> bool {
    (a - b).length() <= 1e-3 * scene.radius
}

#[test]
fn record_prefixes_agree_with_positions_and_objects() {
    let scene = caustic_box();
    let s = sppm(&scene, 64 << 20, 3);
    let records = s.records().expect("records were asked for");
    assert!(records.len() > 10_000, "{} records", records.len());
    let name = |o: u32| scene.scene.objects[o as usize].name.clone();
    let (mut segments, mut specular, mut through_glass) = (0, 0, 0);
    for r in records.iter().step_by(7).take(4000) {
        let (prefix, vertices) = (r.prefix, r.vertices);
        assert!(!prefix.is_empty() && prefix.len() == vertices.len());
        // The first vertex is on the light its token names.
        assert_eq!(prefix[0].kind(), Kind::L);
        let li = scene
            .lights
            .objects
            .iter()
            .position(|o| o.0 == prefix[0].object())
            .expect("a light's object");
        match &scene.lights.lights[li] {
            RenderLight::Spot { to_world, .. } => {
                assert!(close(vertices[0], to_world.point(Vec3::ZERO), &scene))
            }
            RenderLight::Area { .. } => {
                // Seen back from the next vertex, the light's own surface is at vertex 0.
                let next = vertices.get(1).copied().unwrap_or(r.position);
                let d = (vertices[0] - next).normalize();
                let hit = scene
                    .intersect(&Ray::new(next + d * 1e-4 * scene.radius, d))
                    .expect("the path's first segment reaches back to the light");
                assert_eq!(
                    hit.object.0,
                    prefix[0].object(),
                    "{prefix:?} {vertices:?} {:?} hit {} at {:?}",
                    r.position,
                    name(hit.object.0),
                    hit.p
                );
                assert!(close(hit.p, vertices[0], &scene));
            }
            other => panic!("unexpected light {other:?}"),
        }
        // Every segment, re-traced, ends where the next vertex was recorded, on its object.
        let mut points: Vec<Vec3> = vertices.to_vec();
        points.push(r.position);
        let objects: Vec<u32> = prefix
            .iter()
            .skip(1)
            .map(|t| t.object())
            .chain([r.object.0])
            .collect();
        let mut prev_ng: Option<Vec3> = None;
        for (i, w) in points.windows(2).enumerate() {
            let ray = match prev_ng {
                // Off the surface of vertex i, as the photon left it.
                Some(ng) => spawn_ray(w[0], ng, (w[1] - w[0]).normalize()),
                None => {
                    let d = (w[1] - w[0]).normalize();
                    Ray::new(w[0] + d * 1e-4 * scene.radius, d)
                }
            };
            let hit = scene.intersect(&ray).expect("a recorded segment hits");
            assert!(
                close(hit.p, w[1], &scene),
                "segment {i} of {prefix:?} lands at {:?}, recorded {:?}",
                hit.p,
                w[1]
            );
            assert_eq!(
                hit.object.0,
                objects[i],
                "segment {i} of {prefix:?} lands on {} not {}",
                name(hit.object.0),
                name(objects[i])
            );
            // The scattering kind agrees with the material there.
            prev_ng = Some(hit.ng);
            let bsdf = scene.bsdf(&hit);
            if i + 1 < prefix.len() {
                let kind = prefix[i + 1].kind();
                assert_eq!(kind == Kind::S, !bsdf.has_smooth(), "{prefix:?} at {i}");
                specular += (kind == Kind::S) as u32;
            } else {
                assert!(
                    bsdf.has_smooth(),
                    "photons land on diffuse or glossy surfaces"
                );
            }
            segments += 1;
        }
        let glass = |t: &pathspace_paths::Token| name(t.object()).starts_with("glass");
        through_glass += prefix.iter().any(glass) as u32;
        assert!(r.power.is_finite() && r.power.min_element() >= 0.0);
        let _ = ObjectId(r.object.0);
    }
    eprintln!(
        "checked {segments} segments, {specular} specular vertices, {through_glass} paths through glass; {} records, {:.1} bytes each",
        records.len(),
        records.bytes_per_record()
    );
    assert!(specular > 100 && through_glass > 50);
}

#[test]
fn records_stay_within_their_budget_and_keep_the_newest_passes() {
    let scene = caustic_box();
    let one_pass = sppm(&scene, 1 << 30, 1).records().unwrap().bytes();
    let budget = 3 * one_pass + one_pass / 2;
    let s = sppm(&scene, budget, 8);
    let r = s.records().unwrap();
    assert!(r.bytes() <= budget, "{} > {budget}", r.bytes());
    let iterations: Vec<u32> = r.blocks().map(|b| b.iteration).collect();
    assert!(iterations.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(iterations.last(), Some(&7));
    assert!(*iterations.first().unwrap() >= 4, "{iterations:?}");
    // Flux normalisation covers exactly the retained blocks.
    assert_eq!(r.emitted(), r.blocks().map(|b| b.emitted).sum::<u64>());
    assert!(r.emitted() >= 3 * 20_000 && r.emitted() <= 4 * 20_000);
    // Without a budget nothing is kept, and the image is the same.
    let off = sppm(&scene, 0, 8);
    assert!(off.records().is_none());
    assert!(off.image() == s.image(), "records changed the image");
}
