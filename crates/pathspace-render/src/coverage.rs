//! Which transport each estimator can render, and which edits reach transport an estimator
//! cannot: a render warns instead of showing an edit that pops in or out between integrators.
//!
//! | estimator | cannot render |
//! |---|---|
//! | `pt` | light from a point, spot or directional light that meets a specular vertex first (`L_delta S X* E`: caustics of delta lights, their reflections in mirrors) |
//! | `lt` | light reaching the camera through a specular vertex (`X* S E`: mirrors, glass seen directly) and environment light seen directly (`L_env E`) |
//! | `sppm` | eye-side retargets behind a diffuse or glossy vertex (its eye pass stops at the first one) |
//! | `bdpt` | light from a point or spot light that meets a specular vertex first *and* reaches the camera through a specular vertex (`L_delta S X* S E`: a delta light's caustic seen in a mirror); light from a directional light or the environment that meets a specular vertex first (lights at infinity start no light sub-paths) |
//!
//! The tests are automaton queries: an edit's filter reaches unreachable transport when, after
//! the tokens that make a path unreachable, the filter can still match. Only retargets are
//! reported (light-side ones for `pt` and `lt`, eye-side ones for `sppm`): they are what makes
//! estimators disagree beyond their own coverage — with `pt`, the light tracer beside it renders
//! moved delta-light caustics that `pt` cannot render unmoved, so a keyframed move pops.

use crate::scene::RenderScene;
use crate::session::Estimator;
use pathspace_edit::{FrameEdit, FrameEdits, Side};
use pathspace_paths::{Direction, Event, Kind, Token};
use pathspace_scene::{LightKind, LobeKind, LobeSet, ObjectKind};

/// One warning per edit whose paths `estimator` cannot render (in part), naming the edit and
/// the transport.
pub fn unreachable_edits(
    scene: &RenderScene,
    edits: &FrameEdits,
    estimator: Estimator,
) -> Vec<String> {
    let s = &scene.scene;
    let specular: Vec<u32> = s
        .shapes
        .iter()
        .filter(|sh| {
            let l = s.materials[sh.material.0 as usize].lobes();
            l.0 & (LobeSet::bit(LobeKind::Specular, false) | LobeSet::bit(LobeKind::Specular, true))
                != 0
        })
        .map(|sh| sh.object.0)
        .collect();
    let lights_where = |delta: bool| -> Vec<u32> {
        s.objects
            .iter()
            .filter(|o| {
                matches!(o.kind, ObjectKind::Light(l) if {
                    let k = &s.lights[l].kind;
                    let is_delta = matches!(
                        k,
                        LightKind::Point { .. } | LightKind::Spot { .. } | LightKind::Directional { .. }
                    );
                    if delta { is_delta } else { k.is_environment() }
                })
            })
            .map(|o| o.id.0)
            .collect()
    };
    let f = &edits.filters;
    // The filters' state after `tokens`, read in `dir`.
    let state_after = |dir: Direction, tokens: &[Token]| {
        tokens
            .iter()
            .fold(f.start(dir), |st, &t| f.step(dir, st, t))
    };
    let alive_after = |dir: Direction, tokens: &[Token]| f.alive(dir, state_after(dir, tokens));
    let specular_tokens = || {
        specular
            .iter()
            .flat_map(|&o| [Event::R, Event::T].map(|e| Token::new(Kind::S, e, o)))
    };
    let eye = Token::new(Kind::E, Event::None, pathspace_paths::NO_OBJECT);
    let (mut mask, what) = (
        0u64,
        match estimator {
            Estimator::Path => {
                "light from a point, spot or directional light meeting a specular surface first (their caustics); use sppm"
            }
            Estimator::Light => {
                "light seen through a specular surface or an environment seen directly; use pt or sppm"
            }
            Estimator::Sppm => "an eye-side retarget behind a diffuse or glossy surface; use pt",
            Estimator::Bdpt => {
                "a point or spot light's caustic seen through a specular surface, or a caustic of a directional light or the environment; use sppm"
            }
        },
    );
    match estimator {
        Estimator::Path => {
            for l in lights_where(true) {
                let light = Token::new(Kind::L, Event::None, l);
                for t in specular_tokens() {
                    mask |= alive_after(Direction::FromLight, &[light, t]);
                }
            }
        }
        Estimator::Light => {
            for t in specular_tokens() {
                mask |= alive_after(Direction::FromEye, &[eye, t]);
            }
            for l in lights_where(false) {
                let light = Token::new(Kind::L, Event::None, l);
                let st = state_after(Direction::FromEye, &[eye, light]);
                mask |= f.matched(Direction::FromEye, st);
            }
        }
        Estimator::Bdpt => {
            let mut from_eye = 0u64;
            for t in specular_tokens() {
                from_eye |= alive_after(Direction::FromEye, &[eye, t]);
            }
            for l in lights_where(true) {
                let light = Token::new(Kind::L, Event::None, l);
                let infinite = s.objects.get(l as usize).is_some_and(|o| {
                    matches!(o.kind, ObjectKind::Light(i) if matches!(s.lights[i].kind, LightKind::Directional { .. }))
                });
                for t in specular_tokens() {
                    let caustic = alive_after(Direction::FromLight, &[light, t]);
                    // Lights at infinity start no light sub-paths: none of their caustics.
                    mask |= if infinite {
                        caustic
                    } else {
                        caustic & from_eye
                    };
                }
            }
            for l in lights_where(false) {
                let light = Token::new(Kind::L, Event::None, l);
                for t in specular_tokens() {
                    mask |= alive_after(Direction::FromLight, &[light, t]);
                }
            }
        }
        Estimator::Sppm => {
            // An eye-side retarget still undecided after a first diffuse or glossy vertex.
            let rough: Vec<u32> = s
                .shapes
                .iter()
                .filter(|sh| s.materials[sh.material.0 as usize].lobes().has_smooth())
                .map(|sh| sh.object.0)
                .collect();
            for o in rough {
                for k in [Kind::D, Kind::G] {
                    let t = Token::new(k, Event::R, o);
                    let st = state_after(Direction::FromEye, &[eye, t]);
                    mask |= f.alive(Direction::FromEye, st) & !f.completed(Direction::FromEye, st);
                }
            }
        }
    }
    // Retargets are what make estimators disagree beyond their own coverage: the light tracer
    // beside the path tracer renders moved paths it could not render unmoved (an animation
    // pops), while the light of a colour edit is simply absent where the estimator has none.
    let sides: &[Side] = match estimator {
        Estimator::Path | Estimator::Light => &[Side::Light],
        Estimator::Sppm => &[Side::Eye],
        Estimator::Bdpt => &[Side::Light, Side::Eye],
    };
    edits
        .edits
        .iter()
        .enumerate()
        .filter(|(i, (_, e))| {
            mask >> i & 1 == 1
                && matches!(e, FrameEdit::Retarget { side: s, .. } if sides.contains(s))
        })
        .map(|(_, (name, _))| {
            format!(
                "edit '{name}' selects transport that {} cannot render: {what}",
                match estimator {
                    Estimator::Path => "pt",
                    Estimator::Light => "lt",
                    Estimator::Sppm => "sppm",
                    Estimator::Bdpt => "bdpt",
                }
            )
        })
        .collect()
}
