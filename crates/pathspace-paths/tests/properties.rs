//! Property tests: the compiled matcher agrees with a backtracking reference matcher written
//! here, in both reading directions; printing round-trips; the two syntaxes agree; a
//! disjoint, exhaustive set of light path expressions partitions random paths; and the
//! parsers never panic.

use pathspace_paths::ast::{KindSet, Node, ObjectSet, VertexPred};
use pathspace_paths::{
    Direction, Event, FilterSet, Kind, Names, Pattern, PatternError, Status, Token, parse,
    parse_lpe, print,
};
use proptest::prelude::*;

mod common;
use proptest::strategy::ValueTree;

fn names() -> Names {
    Names::new(
        vec![
            "key".into(),
            "glass".into(),
            "floor".into(),
            "red wall".into(),
            "mirror".into(),
        ],
        vec!["P".into(), "Q".into()],
    )
}

/// Region membership used by both matchers: a deterministic function of the vertex.
fn in_region(region: u32, t: Token) -> bool {
    (t.object() + region).is_multiple_of(2)
}

// ---------- reference: backtracking over positions ----------

fn vertex_ok(v: &VertexPred, t: Token) -> bool {
    v.matches_token(t) && v.region.is_none_or(|r| in_region(r, t))
}

/// All end positions of matches of `n` starting at `i`.
fn ends(n: &Node, path: &[Token], i: usize) -> Vec<usize> {
    let mut out = match n {
        Node::Vertex(v) => {
            if i < path.len() && vertex_ok(v, path[i]) {
                vec![i + 1]
            } else {
                vec![]
            }
        }
        Node::Seq(items) => {
            let mut cur = vec![i];
            for it in items {
                cur = cur.iter().flat_map(|&j| ends(it, path, j)).collect();
                cur.sort_unstable();
                cur.dedup();
            }
            cur
        }
        Node::Alt(items) => items.iter().flat_map(|it| ends(it, path, i)).collect(),
        Node::Repeat { node, min, max } => {
            let mut result = vec![];
            let mut cur = vec![i];
            let mut count = 0;
            loop {
                if count >= *min {
                    result.extend(cur.iter().copied());
                }
                if max.is_some_and(|m| count >= m)
                    || cur.is_empty()
                    || count as usize > path.len() + 1
                {
                    break;
                }
                cur = cur.iter().flat_map(|&j| ends(node, path, j)).collect();
                cur.sort_unstable();
                cur.dedup();
                count += 1;
            }
            result
        }
    };
    out.sort_unstable();
    out.dedup();
    out
}

fn is_x(t: &Token) -> bool {
    matches!(t.kind(), Kind::D | Kind::G | Kind::S)
}

/// DESIGN.md's anchoring, applied to a match `path[i..j]` of one alternative: a match that
/// begins with an L vertex must start the path; any other match (the empty one too) must be
/// preceded by exactly `L X*`.
fn head_ok(path: &[Token], i: usize, j: usize) -> bool {
    if j > i && path[i].kind() == Kind::L {
        i == 0
    } else {
        i >= 1 && path[0].kind() == Kind::L && path[1..i].iter().all(is_x)
    }
}

/// Likewise at the eye end: a match that ends with an E vertex must end the path; any other
/// must be followed by exactly `X* E`.
fn tail_ok(path: &[Token], i: usize, j: usize) -> bool {
    let n = path.len();
    if j > i && path[j - 1].kind() == Kind::E {
        j == n
    } else {
        j < n && path[n - 1].kind() == Kind::E && path[j..n - 1].iter().all(is_x)
    }
}

fn alternatives(n: &Node) -> Vec<&Node> {
    match n {
        Node::Alt(v) => v.iter().collect(),
        n => vec![n],
    }
}

fn reference_matches(p: &Pattern, path: &[Token]) -> bool {
    alternatives(&p.root).iter().any(|alt| {
        (0..=path.len()).any(|i| {
            ends(alt, path, i)
                .into_iter()
                .any(|j| head_ok(path, i, j) && tail_ok(path, i, j))
        })
    })
}

/// Whether a match of the user's pattern, properly headed, ends exactly after `path[..k]`.
fn reference_completed(p: &Pattern, path: &[Token], k: usize) -> bool {
    alternatives(&p.root)
        .iter()
        .any(|alt| (0..=k).any(|i| ends(alt, path, i).contains(&k) && head_ok(path, i, k)))
}

// ---------- generators ----------

/// Vertex predicates; `mixed` adds kind sets that only OSL expressions make (`.` and bare
/// labels: a light, the eye or a scattering vertex), which the Heckbert printer spells as
/// groups.
fn vertex_strategy(mixed: bool) -> impl Strategy<Value = VertexPred> {
    let every = KindSet::ANY;
    let l_or_d = KindSet(KindSet::of(Kind::L).0 | KindSet::of(Kind::D).0);
    let e_or_s = KindSet(KindSet::of(Kind::E).0 | KindSet::of(Kind::S).0);
    let plain = prop_oneof![
        Just(KindSet::of(Kind::L)),
        Just(KindSet::of(Kind::E)),
        Just(KindSet::of(Kind::D)),
        Just(KindSet::of(Kind::G)),
        Just(KindSet::of(Kind::S)),
        Just(KindSet::X),
        Just(KindSet(KindSet::of(Kind::D).0 | KindSet::of(Kind::G).0)),
        Just(KindSet(KindSet::of(Kind::G).0 | KindSet::of(Kind::S).0)),
    ];
    let kinds = if mixed {
        prop_oneof![6 => plain, 1 => Just(every), 1 => Just(l_or_d), 1 => Just(e_or_s)].boxed()
    } else {
        plain.boxed()
    };
    let event = prop_oneof![3 => Just(None), 1 => Just(Some(Event::R)), 1 => Just(Some(Event::T))];
    let object = prop_oneof![3 => Just(None), 2 => (0u32..5, any::<bool>()).prop_map(|(i, n)| Some(ObjectSet { ids: vec![i], negated: n }))];
    let region = prop_oneof![4 => Just(None), 1 => (0u32..2).prop_map(Some)];
    (kinds, event, object, region).prop_map(|(kinds, event, object, region)| VertexPred {
        kinds,
        event,
        object,
        region,
    })
}

fn node_strategy(mixed: bool) -> impl Strategy<Value = Node> {
    vertex_strategy(mixed)
        .prop_map(Node::Vertex)
        .prop_recursive(3, 12, 3, |inner| {
            prop_oneof![
                prop::collection::vec(inner.clone(), 2..4).prop_map(Node::Seq),
                prop::collection::vec(inner.clone(), 2..3).prop_map(Node::Alt),
                (inner, 0u32..3, prop::option::of(0u32..2)).prop_map(|(n, min, extra)| {
                    Node::Repeat {
                        node: Box::new(n),
                        min,
                        max: extra.map(|e| min + e),
                    }
                }),
            ]
        })
}

fn token_strategy() -> impl Strategy<Value = Token> {
    (0usize..5, 0usize..3, 0u32..6).prop_map(|(k, e, o)| {
        let kind = Kind::ALL[k];
        let event = if matches!(kind, Kind::L | Kind::E) {
            Event::None
        } else {
            [Event::R, Event::T, Event::None][e]
        };
        Token::new(kind, event, o)
    })
}

/// Paths shaped like real ones (L first, E last, scattering with events between) or random.
fn path_strategy() -> impl Strategy<Value = Vec<Token>> {
    prop_oneof![
        prop::collection::vec(token_strategy(), 0..7),
        (
            0u32..5,
            prop::collection::vec((2usize..5, 1usize..3, 0u32..6), 0..6)
        )
            .prop_map(|(l, mid)| {
                let mut p = vec![Token::new(Kind::L, Event::None, l)];
                p.extend(mid.into_iter().map(|(k, e, o)| {
                    Token::new(Kind::ALL[k], [Event::None, Event::R, Event::T][e], o)
                }));
                p.push(Token::new(Kind::E, Event::None, pathspace_paths::NO_OBJECT));
                p
            }),
    ]
}

fn run(set: &FilterSet, dir: Direction, path: &[Token]) -> Vec<pathspace_paths::MatchState> {
    let mut s = set.start(dir);
    let mut states = vec![s];
    for &t in path {
        s = set.step_with(dir, s, t, |r| in_region(r, t));
        states.push(s);
    }
    states
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn printing_round_trips(root in node_strategy(false)) {
        let n = names();
        let p = Pattern { root };
        let text = print(&p, &n);
        let back = parse(&text, &n).map_err(|e| TestCaseError::fail(format!("{text}: {e}")))?;
        prop_assert_eq!(back, p, "{}", text);
    }

    #[test]
    fn compiled_matcher_agrees_with_backtracking_reference(root in node_strategy(true), paths in prop::collection::vec(path_strategy(), 1..6)) {
        let p = Pattern { root };
        let set = match FilterSet::compile(std::slice::from_ref(&p)) {
            Ok(s) => s,
            Err(PatternError::TooComplex(_)) => return Ok(()),
            Err(e) => return Err(TestCaseError::fail(e.to_string())),
        };
        for path in &paths {
            let expected = reference_matches(&p, path);
            let fwd = run(&set, Direction::FromLight, path);
            prop_assert_eq!(set.status(Direction::FromLight, *fwd.last().unwrap(), 0) == Status::Matched, expected, "from light: {:?} on {:?}", p, path);
            let rev: Vec<Token> = path.iter().rev().copied().collect();
            let bwd = run(&set, Direction::FromEye, &rev);
            prop_assert_eq!(set.status(Direction::FromEye, *bwd.last().unwrap(), 0) == Status::Matched, expected, "from eye: {:?} on {:?}", p, path);
            for (k, s) in fwd.iter().enumerate() {
                prop_assert_eq!(set.completed(Direction::FromLight, *s) & 1 == 1, reference_completed(&p, path, k), "completed after {} of {:?}", k, path);
                if set.status(Direction::FromLight, *s, 0) == Status::CannotMatch {
                    prop_assert!(!expected, "dead after {} tokens but the path matches", k);
                }
                // The retargets skip vertices by this bound: it must never miss a completion.
                if let Some(next) = fwd.get(k + 1) {
                    let (may, done) = (set.may_complete(Direction::FromLight, *s), set.completed(Direction::FromLight, *next));
                    prop_assert_eq!(done & !may, 0, "completion after {} tokens of {:?} not foreseen", k + 1, path);
                }
                // A sub-path drops its edit state by this one: no later completion may be missed.
                let later = fwd[k + 1..].iter().fold(0, |m, t| m | set.completed(Direction::FromLight, *t));
                prop_assert_eq!(later & !set.may_ever_complete(Direction::FromLight, *s), 0, "a completion after {} tokens of {:?} not foreseen", k, path);
            }
            for w in bwd.windows(2) {
                prop_assert_eq!(set.completed(Direction::FromEye, w[1]) & !set.may_complete(Direction::FromEye, w[0]), 0);
            }
        }
    }

    #[test]
    fn a_set_steps_like_its_members(roots in prop::collection::vec(node_strategy(true), 2..5), path in path_strategy()) {
        let patterns: Vec<Pattern> = roots.into_iter().map(|root| Pattern { root }).collect();
        let set = match FilterSet::compile(&patterns) {
            Ok(s) => s,
            // The one documented way for a valid pattern set to fail to compile.
            Err(PatternError::TooComplex(_)) => return Ok(()),
            Err(e) => return Err(TestCaseError::fail(e.to_string())),
        };
        let s = *run(&set, Direction::FromLight, &path).last().unwrap();
        for (i, p) in patterns.iter().enumerate() {
            prop_assert_eq!(set.matched(Direction::FromLight, s) >> i & 1 == 1, reference_matches(p, &path));
        }
    }

    #[test]
    fn parsers_never_panic(s in "\\PC{0,40}", bytes in prop::collection::vec(any::<u8>(), 0..40)) {
        let n = names();
        let _ = parse(&s, &n);
        let _ = parse_lpe(&s, &n);
        let latin: String = bytes.iter().map(|&b| b as char).collect();
        let _ = parse(&latin, &n);
        let _ = parse_lpe(&latin, &n);
    }

    #[test]
    fn parsers_never_panic_on_near_valid_input(parts in prop::collection::vec(prop::sample::select(vec!["L", "E", "D", "S^T", "G^R", "X", "_glass", "_{red wall}", "_!3", "@P", "(", ")", "|", "*", "+", "?", "{2}", "{1,}", "{1,3}", "[DG]", "[^S]", "<R D>", "<T.'glass'>", "C", "'floor'", ".", "^", "_", "{", "}", " "]), 0..12)) {
        let n = names();
        let s: String = parts.concat();
        let _ = parse(&s, &n);
        let _ = parse_lpe(&s, &n);
    }
}

#[test]
fn equivalent_heckbert_and_lpe_pairs_agree_on_hand_written_paths() {
    let n = names();
    // (Heckbert, LPE, paths both match, paths neither matches), from the tables of
    // docs/path-notation.md. The non-matching paths each miss by one detail.
    let pairs: &[(&str, &str, &[&str], &[&str])] = &[
        (
            "L S+ D E",
            "CD S+ L",
            &["L_key S D E", "L S^T_glass S^T_glass D^R_floor E"],
            &["L D E", "L S S G E", "L S D D E", "L S D"],
        ),
        (
            "L D E",
            "C D L",
            &["L_key D_floor E", "L D^T E"],
            &["L G E", "L D D E", "L E"],
        ),
        (
            // `.` is any event, lights and the eye included: the Heckbert side says so too.
            "L (L|E|X)* S^R_mirror E",
            "C <R S 'mirror'> .* L",
            &[
                "L S^R_mirror E",
                "L D_floor G S^R_mirror E",
                // Not a path an integrator makes, but a token sequence `.` accepts.
                "L L S^R_mirror E",
            ],
            &["L S^T_mirror E", "L S^R_glass E", "L S^R_mirror D E"],
        ),
        (
            "L [DG]^R+ E",
            "C <R [DG]>+ L",
            &["L D E", "L G^R D^R G^R E"],
            &["L D^T E", "L S E", "L D S D E", "L E"],
        ),
        (
            "L_key S^T_glass S^T_glass D E",
            "C D <T S 'glass'> <T S 'glass'> 'key'",
            &["L_key S^T_glass S^T_glass D_floor E"],
            &[
                "L_mirror S^T_glass S^T_glass D E",
                "L_key S^T_glass D E",
                "L_key S^R_glass S^T_glass D E",
                "L_key S^T_glass S^T_glass D D E",
                // The label is the light, not a scattering vertex after it.
                "L D_key S^T_glass S^T_glass D E",
            ],
        ),
        (
            "L X{2,3} E",
            "C [DGS]{2,3} L",
            &["L D S E", "L G G D E"],
            &["L D E", "L D D D D E", "L D L E"],
        ),
    ];
    for (h, l, yes, no) in pairs {
        let a = parse(h, &n).unwrap();
        let b = parse_lpe(l, &n).unwrap();
        let set = FilterSet::compile(&[a, b]).unwrap();
        for (paths, expected) in [(*yes, true), (*no, false)] {
            for text in paths {
                let p = common::path(text, &n);
                assert_eq!(set.matches(&p, 0), expected, "{h} on {text}");
                assert_eq!(set.matches(&p, 1), expected, "{l} on {text}");
            }
        }
    }
}

#[test]
fn disjoint_exhaustive_lpes_partition_paths() {
    let n = names();
    let lpes = [
        "C L",
        "C <R D> L",
        "C <R D> .+ L",
        "C <R [SG]> L",
        "C <R [SG]> .+ L",
        "C <T .> .* L",
    ];
    let set = FilterSet::compile(
        &lpes
            .iter()
            .map(|l| parse_lpe(l, &n).unwrap())
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let real = (
        0u32..5,
        prop::collection::vec((2usize..5, 1usize..3, 0u32..6), 0..8),
    )
        .prop_map(|(l, mid)| {
            let mut p = vec![Token::new(Kind::L, Event::None, l)];
            p.extend(mid.into_iter().map(|(k, e, o)| {
                Token::new(Kind::ALL[k], [Event::None, Event::R, Event::T][e], o)
            }));
            p.push(Token::new(Kind::E, Event::None, pathspace_paths::NO_OBJECT));
            p
        });
    for _ in 0..20_000 {
        let path = real.new_tree(&mut runner).unwrap().current();
        let s = path.iter().fold(set.start(Direction::FromLight), |s, &t| {
            set.step(Direction::FromLight, s, t)
        });
        assert_eq!(
            set.matched(Direction::FromLight, s).count_ones(),
            1,
            "{path:?} matched {:b}",
            set.matched(Direction::FromLight, s)
        );
    }
}

#[test]
fn last_user_vertex_is_reported_from_both_ends() {
    let n = names();
    // A caustic prefix filter: the receiver D is the vertex a light-side retarget moves.
    let p = parse("L S^T_glass S^T_glass D", &n).unwrap();
    let set = FilterSet::compile(&[p]).unwrap();
    let glass = n.object("glass").unwrap();
    let path = [
        Token::new(Kind::L, Event::None, 0),
        Token::new(Kind::S, Event::T, glass),
        Token::new(Kind::S, Event::T, glass),
        Token::new(Kind::D, Event::R, 2),
        Token::new(Kind::D, Event::R, 3),
        Token::new(Kind::E, Event::None, pathspace_paths::NO_OBJECT),
    ];
    let mut s = set.start(Direction::FromLight);
    let (mut completed_at, mut foreseen_at, mut possible_at) = (vec![], vec![], vec![]);
    for (i, &t) in path.iter().enumerate() {
        if set.may_complete(Direction::FromLight, s) & 1 == 1 {
            foreseen_at.push(i);
        }
        if set.may_ever_complete(Direction::FromLight, s) & 1 == 1 {
            possible_at.push(i);
        }
        s = set.step(Direction::FromLight, s, t);
        if set.completed(Direction::FromLight, s) & 1 == 1 {
            completed_at.push(i);
        }
        let expected = if i < path.len() - 1 {
            Status::Undecided
        } else {
            Status::Matched
        };
        assert_eq!(set.status(Direction::FromLight, s, 0), expected);
    }
    assert_eq!(completed_at, vec![3]);
    // Only the state before the receiver can complete the filter with its next vertex.
    assert_eq!(foreseen_at, vec![3]);
    // Once the receiver has been read, no later vertex can complete it.
    assert_eq!(possible_at, vec![0, 1, 2, 3]);
    // An eye-side reflection filter: the vertex seen in the mirror completes it from the eye.
    let p = parse("X@P S^R_mirror E", &n).unwrap();
    let set = FilterSet::compile(&[p]).unwrap();
    let mirror = n.object("mirror").unwrap();
    let eye_first = [
        Token::new(Kind::E, Event::None, pathspace_paths::NO_OBJECT),
        Token::new(Kind::S, Event::R, mirror),
        Token::new(Kind::D, Event::R, 0),
    ];
    let mut s = set.start(Direction::FromEye);
    for (i, &t) in eye_first.iter().enumerate() {
        s = set.step_with(Direction::FromEye, s, t, |_| true);
        assert_eq!(set.completed(Direction::FromEye, s) & 1 == 1, i == 2);
    }
    // Outside the region the same path cannot match.
    let s = eye_first
        .iter()
        .fold(set.start(Direction::FromEye), |s, &t| {
            set.step_with(Direction::FromEye, s, t, |_| false)
        });
    assert_eq!(set.status(Direction::FromEye, s, 0), Status::CannotMatch);
}

#[test]
fn automaton_size_is_limited_with_a_clear_error() {
    let n = names();
    // The classic exponential DFA: "a D 16 vertices from the end".
    let p = parse("L X* D X{16} E", &n).unwrap();
    match FilterSet::compile(&[p]) {
        Err(PatternError::TooComplex(msg)) => assert!(msg.contains("states"), "{msg}"),
        other => panic!(
            "expected a size error, got {:?}",
            other.map(|s| s.state_count())
        ),
    }
    assert!(
        parse("D{65}", &n)
            .unwrap_err()
            .to_string()
            .contains("at most 64")
    );
}
