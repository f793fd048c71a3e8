//! The gallery's edits (`scenes/gallery/`, `docs/gallery.md`) change what they should and
//! nothing else.
//!
//! Each edit of a gallery document is rendered alone (the others disabled) with SPPM, edited
//! and unedited at the same seeds, and its effect — edited minus unedited, paired by seed — is
//! summed over windows of path-class layers: where the edit moves light, the effect must be a
//! gain or loss significantly larger than a given fraction of what was there (one-sided t test
//! at 1%, Šidák over these checks: failing one means the edit does less than it should); where
//! physics says the edit cannot reach (another class, or the whole image for a class the edit
//! leaves alone), the effect must be indistinguishable from zero (two-sided, at `agree::ALPHA`
//! over these checks: failing one means the edit leaks).

use crate::agree::{
    Estimate, Setup, edits, mask, renders_with_layers, scene_at, threshold, threshold_at,
};
use pathspace_math::{Ray, Vec3};
use pathspace_render::{Estimator, RenderScene};
use pathspace_scene::LightKind;

const SEEDS: std::ops::Range<u64> = 0..8;

/// Pixels a check sums over, by what their camera rays see.
enum Window {
    /// The whole image.
    All,
    /// Points of an object within a ball.
    Near(&'static str, [f32; 3], f32),
    /// Points of an object where `f(point)` holds.
    Where(&'static str, fn(Vec3) -> bool),
    /// Points of any of these objects (the pieces of one thing).
    AnyOf(&'static [&'static str]),
    /// Points of a receiver in the shadow that an object casts from a spot or point light.
    Shadow {
        receiver: &'static str,
        caster: &'static str,
        light: &'static str,
    },
}

/// What an edit must do to a layer in a window.
enum Change {
    /// At least this fraction more light, significantly.
    Gains(f64),
    /// At least this fraction less light, significantly.
    Loses(f64),
    /// No significant change.
    Keeps,
}

/// One expectation: layer index into [`Case::layers`], window and change.
struct Check(usize, Window, Change);

/// One edit of a gallery document, rendered alone at `time` (which also poses an animated
/// scene).
struct Case {
    scene: &'static str,
    doc: &'static str,
    edit: &'static str,
    time: f32,
    size: (u32, u32),
    layers: &'static [&'static str],
    checks: &'static [Check],
}

/// The pieces of fig. 9's mug.
const MUG: &[&str] = &[
    "mug_shard_0",
    "mug_shard_1",
    "mug_shard_2",
    "mug_shard_3",
    "mug_handle",
    "mug_bottom",
];

const CASES: &[Case] = &[
    Case {
        scene: "gallery/buddha.xml",
        doc: "gallery/buddha.edits.json",
        edit: "reshape the Buddha's caustic",
        time: 0.0,
        size: (64, 48),
        layers: &["L S+ D E", "L D E"],
        checks: &[
            Check(
                0,
                Window::Near("floor", [0.0, 0.0, -0.05], 0.25),
                Change::Loses(0.3),
            ),
            Check(
                0,
                Window::Near("floor", [0.45, 0.0, -0.45], 0.2),
                Change::Gains(0.3),
            ),
            Check(1, Window::All, Change::Keeps),
        ],
    },
    Case {
        scene: "gallery/buddha.xml",
        doc: "gallery/buddha.edits.json",
        edit: "lean the Buddha's shadow",
        time: 0.0,
        size: (64, 48),
        layers: &["L D E", "L S+ D E"],
        checks: &[
            Check(
                0,
                Window::Shadow {
                    receiver: "floor",
                    caster: "buddha",
                    light: "key_spot",
                },
                Change::Gains(0.1),
            ),
            Check(1, Window::All, Change::Keeps),
        ],
    },
    Case {
        scene: "gallery/bendy-mirror.xml",
        doc: "gallery/bendy-mirror.edits.json",
        edit: "bend the mirror's light over the pillar",
        time: 0.0,
        size: (64, 48),
        layers: &["L S D E", "L D E"],
        checks: &[
            Check(
                0,
                Window::Where("left_wall", |p| p.y > 1.1),
                Change::Loses(0.5),
            ),
            Check(
                0,
                Window::Where("left_wall", |p| p.y < 0.3 && p.z < -1.3),
                Change::Gains(0.5),
            ),
            Check(1, Window::All, Change::Keeps),
        ],
    },
    Case {
        scene: "gallery/bunny.xml",
        doc: "gallery/bunny.edits.json",
        edit: "the shadow falls before the bunny's face",
        time: 0.0,
        size: (64, 48),
        layers: &["L D E", "L S+ D E"],
        checks: &[
            Check(
                0,
                Window::Shadow {
                    receiver: "floor",
                    caster: "glass_bunny",
                    light: "key_spot",
                },
                Change::Gains(0.5),
            ),
            Check(1, Window::All, Change::Keeps),
        ],
    },
    Case {
        scene: "gallery/bunny.xml",
        doc: "gallery/bunny.edits.json",
        edit: "move, squish and turn the caustic",
        time: 0.0,
        size: (64, 48),
        layers: &["L S+ D E", "L D E"],
        checks: &[
            Check(
                0,
                Window::Shadow {
                    receiver: "floor",
                    caster: "glass_bunny",
                    light: "key_spot",
                },
                Change::Loses(0.2),
            ),
            Check(1, Window::All, Change::Keeps),
        ],
    },
    Case {
        scene: "gallery/sphere-box.xml",
        doc: "gallery/sphere-box.edits.json",
        edit: "enlarge the sphere's shadow",
        time: 1.0,
        size: (48, 48),
        layers: &["L D E", "L S+ D E"],
        checks: &[
            Check(0, Window::All, Change::Loses(0.05)),
            Check(1, Window::All, Change::Keeps),
        ],
    },
    Case {
        scene: "gallery/sphere-box.xml",
        doc: "gallery/sphere-box.edits.json",
        edit: "move the caustic onto the right wall",
        time: 2.0,
        size: (48, 48),
        layers: &["L S+ D E", "L D E"],
        checks: &[
            Check(0, Window::Where("floor", |_| true), Change::Loses(0.5)),
            Check(0, Window::Where("right_wall", |_| true), Change::Gains(0.5)),
            Check(1, Window::All, Change::Keeps),
        ],
    },
    Case {
        scene: "gallery/sphere-box.xml",
        doc: "gallery/sphere-box.edits.json",
        edit: "stretch the light off the left wall",
        time: 3.0,
        size: (48, 48),
        layers: &["L X* D_left_wall D_floor E", "L D E"],
        checks: &[
            Check(
                0,
                Window::Where("floor", |p| p.x < -0.85),
                Change::Loses(0.3),
            ),
            Check(
                0,
                Window::Where("floor", |p| p.x > -0.6 && p.x < 0.2),
                Change::Gains(0.3),
            ),
            Check(1, Window::All, Change::Keeps),
        ],
    },
    Case {
        scene: "gallery/mug.gltf",
        doc: "gallery/mug.edits.json",
        edit: "throw the ball's caustic onto the mug",
        time: 0.0,
        size: (64, 48),
        layers: &["L S+ X E", "L D E"],
        checks: &[
            Check(
                0,
                Window::Near("table", [-0.246, 0.0, 0.059], 0.06),
                Change::Loses(0.5),
            ),
            Check(0, Window::AnyOf(MUG), Change::Gains(0.5)),
            Check(1, Window::All, Change::Keeps),
        ],
    },
    // The mug has shattered: the same edit's light flies on to the books behind it.
    Case {
        scene: "gallery/mug.gltf",
        doc: "gallery/mug.edits.json",
        edit: "throw the ball's caustic onto the mug",
        time: 1.8,
        size: (64, 48),
        layers: &["L S+ X E", "L D E"],
        checks: &[
            Check(
                0,
                Window::Near("table", [-0.246, 0.0, 0.059], 0.06),
                Change::Loses(0.5),
            ),
            Check(0, Window::Where("book_1", |_| true), Change::Gains(0.5)),
            Check(1, Window::All, Change::Keeps),
        ],
    },
];

/// The document's text with only the edit named `edit` enabled.
fn only(doc: &str, edit: &str) -> String {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let text = std::fs::read_to_string(root.join(doc)).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut found = false;
    for e in json["edits"].as_array_mut().unwrap() {
        let on = e["name"] == edit;
        found |= on;
        e["enabled"] = on.into();
    }
    assert!(found, "{doc} has no edit '{edit}'");
    json.to_string()
}

/// The pixels of `window`.
fn pixels(scene: &RenderScene, size: (u32, u32), window: &Window) -> Vec<bool> {
    let id = |name: &str| scene.scene.find_object(name).expect("object exists");
    match window {
        Window::All => vec![true; (size.0 * size.1) as usize],
        Window::Near(object, c, r) => {
            let (o, c) = (id(object), Vec3::from(*c));
            mask(scene, size, &|hit| {
                hit.is_some_and(|(h, p)| h == o && p.distance(c) < *r)
            })
        }
        Window::Where(object, f) => {
            let o = id(object);
            mask(scene, size, &|hit| hit.is_some_and(|(h, p)| h == o && f(p)))
        }
        Window::AnyOf(objects) => {
            let ids: Vec<_> = objects.iter().map(|o| id(o)).collect();
            mask(scene, size, &|hit| {
                hit.is_some_and(|(h, _)| ids.contains(&h))
            })
        }
        Window::Shadow {
            receiver,
            caster,
            light,
        } => {
            let (r, c) = (id(receiver), id(caster));
            let at = light_position(scene, id(light));
            mask(scene, size, &|hit| {
                hit.is_some_and(|(h, p)| {
                    let d = at - p;
                    let ray = Ray::with_t_max(p + d * 1e-4, d, 1.0 - 2e-4);
                    h == r && scene.intersect(&ray).is_some_and(|s| s.object == c)
                })
            })
        }
    }
}

/// Where a point or spot light sits.
fn light_position(scene: &RenderScene, object: pathspace_scene::ObjectId) -> Vec3 {
    let light = scene.scene.lights.iter().find(|l| l.object == object);
    match light.map(|l| &l.kind) {
        Some(LightKind::Point { position, .. }) => *position,
        Some(LightKind::Spot { to_world, .. }) => to_world.point(Vec3::ZERO),
        _ => panic!("not a point or spot light"),
    }
}

#[test]
fn each_gallery_edit_changes_what_it_should_and_nothing_else() {
    let checks = CASES.iter().flat_map(|c| c.checks);
    let keeps = checks.filter(|c| matches!(c.2, Change::Keeps)).count();
    let changes = CASES.iter().map(|c| c.checks.len()).sum::<usize>() - keeps;
    let mut failures = vec![];
    for case in CASES {
        let scene = scene_at(case.scene, case.time);
        let mut setup = Setup::new(Estimator::Sppm, 6, case.size);
        setup.photons = 30_000;
        let edited = edits(&scene, &only(case.doc, case.edit), case.time);
        let (_, before) = renders_with_layers(&scene, None, setup, SEEDS, case.layers);
        let (_, after) = renders_with_layers(&scene, Some(edited), setup, SEEDS, case.layers);
        for Check(layer, window, change) in case.checks {
            let px = pixels(&scene, case.size, window);
            assert!(px.iter().any(|&p| p), "{}: an empty window", case.edit);
            let base = Estimate::window(&before[*layer], &px).mean;
            let effect = Estimate::paired(&after[*layer], &before[*layer], &px);
            // The effect beyond `least` in units of its standard error.
            let t = |least: f64| {
                let excess = effect.mean - least;
                if effect.var > 0.0 {
                    excess / effect.var.sqrt()
                } else if excess == 0.0 {
                    0.0
                } else {
                    excess.signum() * f64::INFINITY
                }
            };
            // One-sided at 1%: the two-sided threshold at 2%.
            let one_sided = threshold_at(0.02, effect.dof, changes);
            let (ok, t, limit) = match change {
                Change::Gains(f) => {
                    let t = t(f * base.abs());
                    (t > one_sided, t, one_sided)
                }
                Change::Loses(f) => {
                    let t = t(-f * base.abs());
                    (t < -one_sided, t, one_sided)
                }
                Change::Keeps => {
                    let (t, limit) = (t(0.0), threshold(effect.dof, keeps));
                    (t.abs() <= limit, t, limit)
                }
            };
            let line = format!(
                "{} / layer {} over {}: effect {:+.4} of {:.4} ({:+.1}%), t = {t:.2} (limit {limit:.2})",
                case.edit,
                case.layers[*layer],
                describe(window),
                effect.mean,
                base,
                100.0 * effect.mean / base.abs().max(1e-12),
            );
            eprintln!("{line}");
            if !ok {
                failures.push(line);
            }
        }
    }
    assert!(failures.is_empty(), "failed:\n{}", failures.join("\n"));
}

/// A window's name for messages.
fn describe(window: &Window) -> String {
    match window {
        Window::All => "the image".into(),
        Window::Near(o, c, r) => format!("{o} within {r} of {c:?}"),
        Window::Where(o, _) => format!("part of {o}"),
        Window::AnyOf(objects) => objects.join(" + "),
        Window::Shadow {
            receiver, caster, ..
        } => format!("{caster}'s shadow on {receiver}"),
    }
}
