//! The documented notation, feature by feature (docs/path-notation.md and DESIGN.md, "The path
//! notation"): each row is an expression, its syntax, a hand-written path (light first) and
//! whether it matches. Every expression has at least one path that matches and one that does
//! not.

mod common;

use pathspace_paths::{Direction, FilterSet, Names, Pattern, Status, parse, parse_lpe};
use std::collections::BTreeMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Syntax {
    /// Extended Heckbert notation, light → eye.
    H,
    /// OSL light path expression, eye → light.
    Lpe,
}
use Syntax::{H, Lpe};

/// key (0) is a spot light, panel (5) an emissive surface, sky (6) an environment light.
fn names() -> Names {
    Names::new(
        vec![
            "key".into(),
            "glass".into(),
            "floor".into(),
            "red wall".into(),
            "mirror".into(),
            "panel".into(),
            "sky".into(),
        ],
        vec!["P".into(), "Q".into()],
    )
    .with_light_classes(vec![5], vec![6])
}

#[rustfmt::skip]
const ROWS: &[(&str, Syntax, &str, bool)] = &[
    // ---- Heckbert: kinds ----
    ("L D E", H, "L_key D_floor E", true),
    ("L D E", H, "L G E", false),
    ("L D E", H, "L D D E", false),
    ("L G E", H, "L G^T E", true),
    ("L G E", H, "L S E", false),
    ("L S E", H, "L S^R_mirror E", true),
    ("L S E", H, "L G E", false),
    ("L E", H, "L_key E", true),
    ("L E", H, "L D E", false),
    // X is D, G or S.
    ("L X E", H, "L G E", true),
    ("L X E", H, "L S^T E", true),
    ("L X E", H, "L D D E", false),
    ("L X E", H, "L E", false),
    // Kind sets.
    ("L [DG] E", H, "L G E", true),
    ("L [DG] E", H, "L D E", true),
    ("L [DG] E", H, "L S E", false),
    ("L [^S] E", H, "L D E", true),
    ("L [^S] E", H, "L S E", false),
    ("L [^DG] E", H, "L S E", true),
    ("L [^DG] E", H, "L G E", false),
    // Events.
    ("L D^R E", H, "L D^R E", true),
    ("L D^R E", H, "L D^T E", false),
    ("L S^T E", H, "L S^T E", true),
    ("L S^T E", H, "L S^R E", false),
    ("L X^T E", H, "L G^T E", true),
    ("L X^T E", H, "L G^R E", false),
    // Objects: by name, by id, in braces, negated; on lights too.
    ("L D_floor E", H, "L D_floor E", true),
    ("L D_floor E", H, "L D_mirror E", false),
    ("L D_floor E", H, "L D E", false),
    ("L D_2 E", H, "L D_floor E", true),
    ("L D_2 E", H, "L D_3 E", false),
    ("L D_{red wall} E", H, "L D_3 E", true),
    ("L D_{red wall} E", H, "L D_floor E", false),
    ("L D_!floor E", H, "L D_mirror E", true),
    ("L D_!floor E", H, "L D_floor E", false),
    ("L D_!!floor E", H, "L D_floor E", true),
    ("L D_!!floor E", H, "L D_mirror E", false),
    ("L_key D E", H, "L_key D E", true),
    ("L_key D E", H, "L_panel D E", false),
    ("L_!key X+ E", H, "L_panel D S E", true),
    ("L_!key X+ E", H, "L_key D S E", false),
    // Regions.
    ("L D@P E", H, "L D_floor@P E", true),
    ("L D@P E", H, "L D_floor@Q E", false),
    ("L D@P E", H, "L D_floor E", false),
    ("L D_floor@P E", H, "L D_floor@P@Q E", true),
    ("L D_floor@P E", H, "L D_mirror@P E", false),
    // Repetition.
    ("L D* E", H, "L E", true),
    ("L D* E", H, "L D D D E", true),
    ("L D* E", H, "L D G E", false),
    ("L D+ E", H, "L D D E", true),
    ("L D+ E", H, "L E", false),
    ("L D? E", H, "L E", true),
    ("L D? E", H, "L D E", true),
    ("L D? E", H, "L D D E", false),
    ("L D{2} E", H, "L D D E", true),
    ("L D{2} E", H, "L D E", false),
    ("L D{2} E", H, "L D D D E", false),
    ("L D{2,} E", H, "L D D D E", true),
    ("L D{2,} E", H, "L D E", false),
    ("L D{1,2} E", H, "L D D E", true),
    ("L D{1,2} E", H, "L E", false),
    ("L D{1,2} E", H, "L D D D E", false),
    ("L D{0,1} E", H, "L E", true),
    ("L D{0,1} E", H, "L D D E", false),
    // Groups and alternation.
    ("L (D S)+ E", H, "L D S D S E", true),
    ("L (D S)+ E", H, "L D S D E", false),
    ("L (D|G) E", H, "L G E", true),
    ("L (D|G) E", H, "L S E", false),
    ("L D E | L G G E", H, "L G G E", true),
    ("L D E | L G G E", H, "L G E", false),
    ("L ((D|G) S)? E", H, "L G S E", true),
    ("L ((D|G) S)? E", H, "L S S E", false),
    // Anchoring: `L X*` in front of a pattern that does not begin with L.
    ("S D E", H, "L S D E", true),
    ("S D E", H, "L D G S D E", true),
    ("S D E", H, "L S D D E", false),
    // `X* E` behind one that does not end with E: a prefix filter.
    ("L S", H, "L S D G E", true),
    ("L S", H, "L S E", true),
    ("L S", H, "L D S E", false),
    // Both ends.
    ("D_floor", H, "L S G D_floor G S E", true),
    ("D_floor", H, "L S G E", false),
    // Per top-level alternative.
    ("L D E | S", H, "L G S G E", true),
    ("L D E | S", H, "L D G E", false),
    // A group every alternative of which begins with L needs no `L X*`.
    ("(L_key | L_panel) D E", H, "L_panel D E", true),
    ("(L_key | L_panel) D E", H, "L_sky D E", false),
    // Free whitespace: the DESIGN's example.
    ("L_key S^T_glass S^T_glass X@P E", H, "L_key S^T_glass S^T_glass D_floor@P E", true),
    ("L_key S^T_glass S^T_glass X@P E", H, "L_key S^T_glass S^T_glass D_floor E", false),
    ("L S^T S^T X@P", H, "L_key S^T_glass S^T_glass G@P D S E", true),
    ("L S^T S^T X@P", H, "L_key S^T_glass D S^T_glass G@P E", false),
    // ---- Heckbert: the docs' table of examples ----
    ("L S+ D E", H, "L S^R_mirror S^T_glass D E", true),
    ("L S+ D E", H, "L D E", false),
    ("L_key S^T_glass S^T_glass D_floor E", H, "L_key S^T_glass S^T_glass D_floor E", true),
    ("L_key S^T_glass S^T_glass D_floor E", H, "L_key S^T_glass S^T_glass D_3 E", false),
    ("L X* S^R_mirror E", H, "L D G S^R_mirror E", true),
    ("L X* S^R_mirror E", H, "L S^R_mirror D E", false),
    ("L D D+ E", H, "L D D E", true),
    ("L D D+ E", H, "L D E", false),
    ("L [DG]^R{1,3} E", H, "L G^R D^R G^R E", true),
    ("L [DG]^R{1,3} E", H, "L G^R D^T E", false),
    ("L [DG]^R{1,3} E", H, "L D D D D E", false),
    ("X@P S^R_mirror E", H, "L S D_floor@P S^R_mirror E", true),
    ("X@P S^R_mirror E", H, "L S D_floor S^R_mirror E", false),
    // ---- LPE: single events ----
    ("C L", Lpe, "L_key E", true),
    ("C L", Lpe, "L D E", false),
    ("C D L", Lpe, "L D^T E", true),
    ("C D L", Lpe, "L G E", false),
    ("C G L", Lpe, "L G^R E", true),
    ("C G L", Lpe, "L S E", false),
    ("C S L", Lpe, "L S^T E", true),
    ("C S L", Lpe, "L D E", false),
    ("C R L", Lpe, "L G^R E", true),
    ("C R L", Lpe, "L G^T E", false),
    ("C T L", Lpe, "L D^T E", true),
    ("C T L", Lpe, "L S^R E", false),
    // O: an emissive surface; B: an environment light.
    ("C D O", Lpe, "L_panel D E", true),
    ("C D O", Lpe, "L_key D E", false),
    ("C D B", Lpe, "L_sky D E", true),
    ("C D B", Lpe, "L_panel D E", false),
    // `.`: any one event.
    ("C . L", Lpe, "L S^T E", true),
    ("C . L", Lpe, "L E", false),
    ("C . L", Lpe, "L D D E", false),
    // Sets.
    ("C [DG] L", Lpe, "L G E", true),
    ("C [DG] L", Lpe, "L S E", false),
    ("C [^S] L", Lpe, "L D E", true),
    ("C [^S] L", Lpe, "L S E", false),
    // `s`: straight scattering; pathspace makes no such vertices.
    ("C s L", Lpe, "L S E", false),
    ("C s L", Lpe, "L E", false),
    ("C s? L", Lpe, "L E", true),
    ("C s? L", Lpe, "L S E", false),
    // ---- LPE: events in angle brackets ----
    ("C <R D> L", Lpe, "L D^R E", true),
    ("C <R D> L", Lpe, "L D^T E", false),
    ("C <T S 'glass'> L", Lpe, "L S^T_glass E", true),
    ("C <T S 'glass'> L", Lpe, "L S^T_mirror E", false),
    ("C <T S 'glass'> L", Lpe, "L S^R_glass E", false),
    ("C <[RT] [DG]> L", Lpe, "L D^T E", true),
    ("C <[RT] [DG]> L", Lpe, "L S^R E", false),
    ("C <. D> L", Lpe, "L D^T E", true),
    ("C <. D> L", Lpe, "L G E", false),
    ("C <R .> L", Lpe, "L S^R E", true),
    ("C <R .> L", Lpe, "L S^T E", false),
    ("C <R D 'floor'> L", Lpe, "L D^R_floor E", true),
    ("C <R D 'floor'> L", Lpe, "L D^R_mirror E", false),
    ("C <R D 'red wall'> L", Lpe, "L D^R_3 E", true),
    ("C <R D 'red wall'> L", Lpe, "L D^R_floor E", false),
    ("C <R D> <L 'key'>", Lpe, "L_key D E", true),
    ("C <R D> <L 'key'>", Lpe, "L_panel D E", false),
    // A bare label: any event on the object.
    ("C D 'glass' L", Lpe, "L S^T_glass D E", true),
    ("C D 'glass' L", Lpe, "L S^T_mirror D E", false),
    // ...and at the light end, as in OSL, the light with that label.
    ("C <R D 'floor'> <T S 'glass'>{2} 'key'", Lpe, "L_key S^T_glass S^T_glass D_floor E", true),
    ("C <R D 'floor'> <T S 'glass'>{2} 'key'", Lpe, "L_panel S^T_glass S^T_glass D_floor E", false),
    ("C <R D 'floor'> <T S 'glass'>{2} 'key'", Lpe, "L D_key S^T_glass S^T_glass D_floor E", false),
    ("C <R D 'floor'> <T S 'glass'>{2} 'key'", Lpe, "L_key S^T_glass D_floor E", false),
    ("C D 'panel'", Lpe, "L_panel D E", true),
    ("C D 'panel'", Lpe, "L_key D_panel D E", false),
    // `.` at the light end is the light: direct light.
    ("C <R D> .", Lpe, "L_key D E", true),
    ("C <R D> .", Lpe, "L_key G D E", false),
    ("C D [LO]", Lpe, "L_key D E", true),
    ("C D [LO]", Lpe, "L D D E", false),
    // ---- LPE: regular-expression operators ----
    ("C (D|G)+ L", Lpe, "L G D G E", true),
    ("C (D|G)+ L", Lpe, "L G S E", false),
    ("C D | C G G L", Lpe, "L S G G E", false),
    ("C D | C G G L", Lpe, "L G G E", true),
    ("C D? L", Lpe, "L E", true),
    ("C D? L", Lpe, "L D D E", false),
    ("C D* L", Lpe, "L D D D E", true),
    ("C D* L", Lpe, "L D S E", false),
    ("C D{2} L", Lpe, "L D D E", true),
    ("C D{2} L", Lpe, "L D E", false),
    ("C D{1,} L", Lpe, "L D D D E", true),
    ("C D{1,} L", Lpe, "L E", false),
    ("C D{1,2} L", Lpe, "L D D E", true),
    ("C D{1,2} L", Lpe, "L D D D E", false),
    // ---- LPE: anchoring like Heckbert when the light end is not a light ----
    ("C <R S 'mirror'>", Lpe, "L D G S^R_mirror E", true),
    ("C <R S 'mirror'>", Lpe, "L S^R_mirror D E", false),
    ("C D S+", Lpe, "L G S D E", true),
    ("C D S+", Lpe, "L G D E", false),
    // ---- LPE: the docs' table of Heckbert equivalents ----
    ("C D S+ L", Lpe, "L S S D E", true),
    ("C D S+ L", Lpe, "L D S E", false),
    ("C <R [DG]>+ L", Lpe, "L G^R D^R E", true),
    ("C <R [DG]>+ L", Lpe, "L G^R D^T E", false),
    ("C <R S 'mirror'> .* L", Lpe, "L D S^R_mirror E", true),
    ("C <R S 'mirror'> .* L", Lpe, "L S^R_mirror D E", false),
    ("C D <T S 'glass'> <T S 'glass'> 'key'", Lpe, "L_key S^T_glass S^T_glass D E", true),
    ("C D <T S 'glass'> <T S 'glass'> 'key'", Lpe, "L_panel S^T_glass S^T_glass D E", false),
    // ---- LPE: the docs' disjoint, exhaustive set ----
    ("C L", Lpe, "L_panel E", true),
    ("C <R D> L", Lpe, "L D^R_floor E", true),
    ("C <R D> L", Lpe, "L G^R E", false),
    ("C <R D> .+ L", Lpe, "L S D^R_floor E", true),
    ("C <R D> .+ L", Lpe, "L D^R_floor E", false),
    ("C <R [SG]> L", Lpe, "L S^R_mirror E", true),
    ("C <R [SG]> L", Lpe, "L D S^R_mirror E", false),
    ("C <R [SG]> .+ L", Lpe, "L D S^R_mirror E", true),
    ("C <R [SG]> .+ L", Lpe, "L S^R_mirror E", false),
    ("C <T .> .* L", Lpe, "L D S^T_glass E", true),
    ("C <T .> .* L", Lpe, "L S^T_glass D E", false),
];

fn compile(expr: &str, syntax: Syntax, names: &Names) -> FilterSet {
    let p: Pattern = match syntax {
        H => parse(expr, names),
        Lpe => parse_lpe(expr, names),
    }
    .unwrap_or_else(|e| panic!("{expr}: {e}"));
    FilterSet::compile(&[p]).unwrap_or_else(|e| panic!("{expr}: {e}"))
}

#[test]
fn documented_examples_match_what_the_docs_say() {
    let names = names();
    let mut failures = vec![];
    for &(expr, syntax, path, expected) in ROWS {
        let set = compile(expr, syntax, &names);
        let tokens = common::path_in_regions(path, &names);
        let s = tokens
            .iter()
            .fold(set.start(Direction::FromLight), |s, (t, r)| {
                set.step_with(Direction::FromLight, s, *t, |id| r.contains(&id))
            });
        let from_light = set.status(Direction::FromLight, s, 0) == Status::Matched;
        let s = tokens
            .iter()
            .rev()
            .fold(set.start(Direction::FromEye), |s, (t, r)| {
                set.step_with(Direction::FromEye, s, *t, |id| r.contains(&id))
            });
        let from_eye = set.status(Direction::FromEye, s, 0) == Status::Matched;
        if from_light != expected || from_eye != expected {
            failures.push(format!(
                "{syntax:?} {expr:?} on {path:?}: expected {expected}, from the light {from_light}, from the eye {from_eye}"
            ));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn every_expression_has_a_matching_and_a_non_matching_row() {
    let mut seen: BTreeMap<(Syntax, &str), (bool, bool)> = BTreeMap::new();
    for &(expr, syntax, _, expected) in ROWS {
        let e = seen.entry((syntax, expr)).or_default();
        if expected {
            e.0 = true;
        } else {
            e.1 = true;
        }
    }
    let lacking: Vec<_> = seen
        .iter()
        .filter(|(k, (yes, no))| !(*yes && *no) && k.1 != "C s L")
        .map(|(k, _)| k)
        .collect();
    assert!(lacking.is_empty(), "{lacking:?}");
}
