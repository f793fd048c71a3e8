//! Consistency of edits across estimators (paper §5.1.1): for each edit kind, `pt` (with the
//! paths a light-side retarget moves left to a light tracer beside it), `lt` where it applies,
//! SPPM and BDPT render the same edited image.
//!
//! What is compared is the edit's effect — edited minus unedited, each estimator with the same
//! seeds for both renders, so that what the edit leaves alone cancels — summed over the whole
//! image and over one path class's layer, for 8 seeds each, with Welch t-tests (Šidák-corrected,
//! `agree.rs`). SPPM's kernel blurs light over surfaces; sums over the whole image, or over
//! windows that contain a moved patch plus its kernel radius, conserve it, so no allowance is
//! made for it. (The unedited images differ on their own on the caustic box: a path tracer
//! cannot find the spot light's caustics, `L S+ D E`; that is the estimators' coverage, see
//! `pathspace_render::coverage`.)

use crate::agree::{
    Estimate, Setup, assert_agree, edits, object_mask, renders, renders_with_layer, scene,
};
use pathspace_math::{Vec2, Vec3};
use pathspace_render::{Estimator, PerspectiveCamera};

const SEEDS: std::ops::Range<u64> = 0..8;

/// One edit of the Cornell box and the class layer compared besides the beauty.
struct Case {
    name: &'static str,
    edit: &'static str,
    layer: &'static str,
    /// Whether the light tracer renders it (it builds no eye paths).
    lt: bool,
    /// Frame time.
    time: f32,
}

const CORNELL_CASES: &[Case] = &[
    Case {
        name: "light-side retarget",
        edit: r#"{"type": "retarget", "region": "Q", "filter": "L D_floor@Q",
                  "transform": {"translate": [-0.3, 0, 0.2]}}"#,
        layer: "L D_floor E",
        lt: true,
        time: 0.0,
    },
    Case {
        name: "identity light-side retarget (a track's first key)",
        edit: r#"{"type": "retarget", "region": "Q", "filter": "L D_floor@Q",
                  "transform": {"translate": {"keys": [{"t": 0, "v": [0, 0, 0]},
                                                       {"t": 1, "v": [-0.4, 0, 0.4]}]}}}"#,
        layer: "L D_floor E",
        lt: true,
        time: 0.0,
    },
    Case {
        name: "keyframed light-side retarget (between keys)",
        edit: r#"{"type": "retarget", "region": "Q", "filter": "L D_floor@Q",
                  "transform": {"translate": {"keys": [{"t": 0, "v": [0, 0, 0]},
                                                       {"t": 1, "v": [-0.4, 0, 0.4]}]}}}"#,
        layer: "L D_floor E",
        lt: true,
        time: 0.5,
    },
    Case {
        name: "eye-side retarget",
        edit: r#"{"type": "retarget", "side": "eye", "mode": "all", "filter": "D_back_wall E",
                  "anchor": [0, 0, -1], "transform": {"translate": [0.25, 0.2, 0]}}"#,
        layer: "L D D_back_wall E",
        lt: false,
        time: 0.0,
    },
    Case {
        name: "colour",
        edit: r#"{"type": "color", "filter": "L D_floor E", "scale": [0.3, 1.0, 2.0],
                  "hue": 30}"#,
        layer: "L D_floor E",
        lt: true,
        time: 0.0,
    },
    Case {
        name: "proxy",
        edit: r#"{"type": "proxy", "object": "short_box", "filter": "L D_floor E",
                  "transform": {"translate": [-0.4, 0, 0]}}"#,
        layer: "L D_floor E",
        lt: true,
        time: 0.0,
    },
    Case {
        name: "two proxies (a moved shadow, and a copy only red-wall light sees)",
        edit: r#"{"type": "proxy", "name": "shadow", "object": "short_box",
                  "filter": "L D_floor E", "transform": {"translate": [-0.4, 0, 0]}},
                 {"type": "proxy", "name": "red bounce", "object": "tall_box",
                  "filter": "L D_red_wall X+ E",
                  "transform": {"translate": [0.3, 0, 0.2], "rotate": [0, 30, 0]}}"#,
        layer: "L D_red_wall X+ E",
        lt: true,
        time: 0.0,
    },
    Case {
        name: "shadow_proxy preset",
        edit: r#"{"type": "shadow_proxy", "object": "tall_box",
                  "transform": {"translate": [0.3, 0, 0.3]}}"#,
        layer: "L D_floor E",
        lt: true,
        time: 0.0,
    },
    Case {
        name: "light_link preset",
        edit: r#"{"type": "light_link", "light": "light", "object": "tall_box"}"#,
        // (Not `L D_tall_box E`, which is zero by construction in pt and lt: SPPM's kernel
        // brings a little of the floor's direct light onto the box where they meet.)
        layer: "L D D_tall_box E",
        lt: true,
        time: 0.0,
    },
    Case {
        name: "shadow_link preset",
        edit: r#"{"type": "shadow_link", "light": "light", "object": "tall_box"}"#,
        layer: "L D_floor E",
        lt: true,
        time: 0.0,
    },
];

#[test]
fn every_edit_kind_renders_alike_in_pt_lt_and_sppm_on_the_cornell_box() {
    let scene = scene("cornell-box.xml");
    let size = (48, 36);
    let all = vec![true; (size.0 * size.1) as usize];
    let estimators = [
        (Estimator::Path, 16),
        (Estimator::Light, 16),
        (Estimator::Sppm, 16),
        (Estimator::Bdpt, 8),
    ];
    // SPPM's kernel bias at the floor's edges (light blurred onto the walls and boxes that
    // meet it) is proportional to its radius: at two pixel footprints it is 1.6% of the
    // floor's direct light here, at 2 cm (a third of a footprint) 0.3%, below the noise of 8
    // seeds.
    let setups = estimators.map(|(estimator, iterations)| match estimator {
        Estimator::Sppm => Setup {
            photons: 40_000,
            radius: Some(0.02),
            ..Setup::new(estimator, iterations, size)
        },
        _ => Setup::new(estimator, iterations, size),
    });
    // The unedited box is the same for every case (it is static, and the beauty does not
    // depend on the layers a session classifies into): one set of runs per estimator, paired
    // by seed with each case's edited runs.
    let plain = setups.map(|setup| renders(&scene, None, setup, SEEDS));
    for case in CORNELL_CASES {
        let doc = format!(
            r#"{{"version": 1,
                "regions": {{"Q": {{"type": "sphere", "center": [0.1, -1, 0.4], "radius": 0.35}}}},
                "edits": [{}]}}"#,
            case.edit
        );
        let edited = edits(&scene, &doc, case.time);
        let mut effects = vec![];
        for (setup, b0) in setups.iter().zip(&plain) {
            if setup.estimator == Estimator::Light && !case.lt {
                continue;
            }
            let (b1, l1) =
                renders_with_layer(&scene, Some(edited.clone()), *setup, SEEDS, case.layer);
            effects.push((
                setup.estimator,
                Estimate::paired(&b1, b0, &all),
                Estimate::window(&l1, &all),
            ));
        }
        let mut pairs = vec![];
        for (e, beauty, layer) in &effects[1..] {
            pairs.push((format!("pt vs {e:?}: image effect"), effects[0].1, *beauty));
            pairs.push((
                format!("pt vs {e:?}: edited '{}'", case.layer),
                effects[0].2,
                *layer,
            ));
        }
        let pairs: Vec<_> = pairs.iter().map(|(n, a, b)| (n.as_str(), *a, *b)).collect();
        assert_agree(case.name, &pairs);
    }
}

/// Asking for layers leaves every estimator's beauty bit-identical (what the test above
/// relies on to share its unedited runs between cases).
#[test]
fn layers_leave_the_beauty_unchanged_in_every_estimator() {
    let scene = scene("cornell-box.xml");
    for estimator in [
        Estimator::Path,
        Estimator::Light,
        Estimator::Sppm,
        Estimator::Bdpt,
    ] {
        let setup = Setup::new(estimator, 2, (24, 18));
        let plain = renders(&scene, None, setup, 0..2);
        let (beauty, layer) = renders_with_layer(&scene, None, setup, 0..2, "L D_floor E");
        assert!(plain == beauty, "{estimator:?}: layers changed the beauty");
        assert!(
            layer[0].iter().sum::<f64>() > 0.0,
            "{estimator:?}: empty layer"
        );
    }
}

/// SPPM with next-event estimation in the eye pass leaves first-bounce photons to it, except
/// where a light-side retarget applies: that direct light is moved by the photons and left out
/// of next-event estimation. (Before, the retarget did nothing with `--nee`.)
#[test]
fn sppm_with_next_event_estimation_moves_retargeted_direct_light() {
    let scene = scene("cornell-box.xml");
    let size = (48, 36);
    let all = vec![true; (size.0 * size.1) as usize];
    let doc = format!(
        r#"{{"version": 1,
            "regions": {{"Q": {{"type": "sphere", "center": [0.1, -1, 0.4], "radius": 0.35}}}},
            "edits": [{}]}}"#,
        CORNELL_CASES[0].edit
    );
    let edited = edits(&scene, &doc, 0.0);
    let layer = CORNELL_CASES[0].layer;
    let effect = |nee| {
        let setup = Setup {
            photons: 40_000,
            radius: Some(0.02),
            nee,
            ..Setup::new(Estimator::Sppm, 16, size)
        };
        let (b0, l0) = renders_with_layer(&scene, None, setup, SEEDS, layer);
        let (b1, l1) = renders_with_layer(&scene, Some(edited.clone()), setup, SEEDS, layer);
        [
            Estimate::paired(&b1, &b0, &all),
            Estimate::paired(&l1, &l0, &all),
        ]
    };
    let (plain, nee) = (effect(false), effect(true));
    // The edit moves the floor's direct light from under the short box into view: the
    // floor's layer gains.
    assert!(
        nee[1].mean > 6.0 * nee[1].var.sqrt(),
        "with NEE the retarget did nothing: {:?}",
        nee[1]
    );
    assert_agree(
        "SPPM with and without NEE",
        &[
            ("image effect", plain[0], nee[0]),
            ("'L D_floor E' effect", plain[1], nee[1]),
        ],
    );
}

// The caustic box: a light-side retarget moves the spot's direct light from a floor patch Q by
// d, to a patch the camera sees directly, away from the mirror and the glass (paths that see
// moved light through a specular vertex, `… X_floor S E`, are out of reach of a light tracer,
// so the path tracer cannot show them; SPPM can).
const Q: Vec3 = Vec3::new(0.0, 0.0, 0.7);
const R: f32 = 0.25;
const D: Vec3 = Vec3::new(0.6, 0.0, 0.5);

/// Pixels within `r` pixels of where `p` projects.
fn disc(camera: &PerspectiveCamera, (w, h): (u32, u32), p: Vec3, r: f32) -> Vec<bool> {
    let c = camera.connect(p).unwrap().raster;
    (0..w * h)
        .map(|i| (Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5) - c).length() <= r)
        .collect()
}

#[test]
fn path_tracing_and_sppm_agree_on_a_retargeted_caustic_box() {
    let scene = scene("caustic-box.xml");
    let size = (64, 48);
    let doc = format!(
        r#"{{"version": 1,
            "regions": {{"Q": {{"type": "sphere", "center": [{}, {}, {}], "radius": {R}}}}},
            "edits": [{{"type": "retarget", "name": "move", "region": "Q",
                        "filter": "L_key_spot X_floor@Q",
                        "transform": {{"translate": [{}, {}, {}]}}}}]}}"#,
        Q.x, Q.y, Q.z, D.x, D.y, D.z
    );
    let edited = edits(&scene, &doc, 0.0);
    let camera = PerspectiveCamera::new(&scene.scene.camera, size.0, size.1, 0.0);
    // Windows: source and target patches, their projected radius plus SPPM's kernel (a few
    // pixel footprints), and the whole image.
    let radius = |p: Vec3| {
        let c = camera.connect(p).unwrap().raster;
        let e = camera.connect(p + Vec3::new(R, 0.0, 0.0)).unwrap().raster;
        (e - c).length() + 3.0
    };
    let windows = [
        ("source", disc(&camera, size, Q, radius(Q))),
        ("target", disc(&camera, size, Q + D, radius(Q + D))),
        ("image", vec![true; (size.0 * size.1) as usize]),
    ];
    let effect = |estimator| {
        let setup = Setup {
            photons: 40_000,
            ..Setup::new(estimator, 24, size)
        };
        let plain = renders(&scene, None, setup, SEEDS);
        let moved = renders(&scene, Some(edited.clone()), setup, SEEDS);
        windows
            .iter()
            .map(|(_, m)| Estimate::paired(&moved, &plain, m))
            .collect::<Vec<_>>()
    };
    let (pt, sppm, bdpt) = (
        effect(Estimator::Path),
        effect(Estimator::Sppm),
        effect(Estimator::Bdpt),
    );
    let names: Vec<String> = windows
        .iter()
        .flat_map(|(n, _)| [format!("{n}: pt vs sppm"), format!("{n}: pt vs bdpt")])
        .collect();
    let pairs: Vec<_> = (0..windows.len())
        .flat_map(|i| [(pt[i], sppm[i]), (pt[i], bdpt[i])])
        .zip(&names)
        .map(|((a, b), n)| (n.as_str(), a, b))
        .collect();
    assert_agree("caustic box retarget", &pairs);
    // The edit did something: light left the source and arrived at the target, both well
    // beyond the noise.
    assert!(pt[0].mean < -6.0 * pt[0].var.sqrt(), "source {:?}", pt[0]);
    assert!(pt[1].mean > 6.0 * pt[1].var.sqrt(), "target {:?}", pt[1]);
}

/// Reflection editing (eye side, `X S^R_mirror E`): an identity edit changes nothing; a
/// translation changes only what the mirror shows (pixels whose footprint misses the mirror
/// stay bit-identical); and the path tracer and SPPM agree on the new reflection.
#[test]
fn eye_side_retargets_edit_the_reflection_alike_in_path_tracing_and_sppm() {
    let scene = scene("caustic-box.xml");
    let size = (64, 48);
    // The mirror shows part of the back wall; moved by s · (2.4, 2, 0.8) it shows the ceiling
    // around the fill light.
    let reflection = |s: f32| {
        let text = format!(
            r#"{{"version": 1, "edits": [{{"type": "retarget", "name": "mirror", "side": "eye",
                 "mode": "all", "filter": "X S^R_mirror E", "anchor": [0, 0, 0],
                 "transform": {{"translate": [{}, {}, {}]}}}}]}}"#,
            2.4 * s,
            2.0 * s,
            0.8 * s
        );
        edits(&scene, &text, 0.0)
    };
    let inside = object_mask(&scene, size, Some("mirror"), &|_| true);
    assert!(inside.iter().filter(|m| **m).count() > 40);
    let camera = PerspectiveCamera::new(&scene.scene.camera, size.0, size.1, 0.0);
    let mirror = scene.scene.find_object("mirror").unwrap();
    // Pixels whose whole footprint misses the mirror.
    let outside: Vec<usize> = (0..(size.0 * size.1) as usize)
        .filter(|&i| {
            let (x, y) = ((i as u32 % size.0) as f32, (i as u32 / size.0) as f32);
            [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
                .iter()
                .all(|(u, v)| {
                    let ray = camera.generate_ray(Vec2::new(x + u, y + v));
                    scene.intersect(&ray).is_none_or(|si| si.object != mirror)
                })
        })
        .collect();
    let mut effects = vec![];
    for estimator in [Estimator::Path, Estimator::Sppm, Estimator::Bdpt] {
        let setup = Setup {
            photons: 40_000,
            ..Setup::new(estimator, 24, size)
        };
        let render = |e, seed| crate::agree::render(&scene, e, setup, seed);
        let plain = render(None, 1);
        // (BDPT's strategies that the reflection edit excludes connect at the mirror, which
        // no strategy can: its image too is unchanged.)
        assert!(
            render(Some(reflection(0.0)), 1) == plain,
            "{estimator:?}: an identity reflection edit changed the image"
        );
        let moved = render(Some(reflection(1.0)), 1);
        for &i in &outside {
            assert_eq!(
                moved.pixels[i], plain.pixels[i],
                "{estimator:?}: pixel {i} changed"
            );
        }
        let plain = renders(&scene, None, setup, SEEDS);
        let moved = renders(&scene, Some(reflection(1.0)), setup, SEEDS);
        effects.push(Estimate::paired(&moved, &plain, &inside));
    }
    assert!(
        effects[0].mean.abs() > 6.0 * effects[0].var.sqrt(),
        "the edit did not change the reflection: {:?}",
        effects[0]
    );
    assert_agree(
        "mirror",
        &[
            ("reflection, pt vs sppm", effects[0], effects[1]),
            ("reflection, pt vs bdpt", effects[0], effects[2]),
        ],
    );
}
