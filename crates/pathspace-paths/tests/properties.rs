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

fn anchored(alt: &Node) -> (Node, Node) {
    let any = Node::Repeat {
        node: Box::new(Node::Vertex(VertexPred::kinds(KindSet::X))),
        min: 0,
        max: None,
    };
    let mut head = vec![];
    if Pattern::needs_head(alt) {
        head.push(Node::Vertex(VertexPred::kinds(KindSet::of(Kind::L))));
        head.push(any.clone());
    }
    head.push(alt.clone());
    let mut full = head.clone();
    if Pattern::needs_tail(alt) {
        full.push(any);
        full.push(Node::Vertex(VertexPred::kinds(KindSet::of(Kind::E))));
    }
    (Node::Seq(head), Node::Seq(full))
}

fn reference_matches(p: &Pattern, path: &[Token]) -> bool {
    p.root
        .alternatives()
        .iter()
        .any(|alt| ends(&anchored(alt).1, path, 0).contains(&path.len()))
}

/// Whether the user's pattern (with its implicit head) ends exactly after `path[..k]`.
fn reference_completed(p: &Pattern, path: &[Token], k: usize) -> bool {
    p.root
        .alternatives()
        .iter()
        .any(|alt| ends(&anchored(alt).0, path, 0).contains(&k))
}

// ---------- generators ----------

fn vertex_strategy() -> impl Strategy<Value = VertexPred> {
    let kinds = prop_oneof![
        Just(KindSet::of(Kind::L)),
        Just(KindSet::of(Kind::E)),
        Just(KindSet::of(Kind::D)),
        Just(KindSet::of(Kind::G)),
        Just(KindSet::of(Kind::S)),
        Just(KindSet::X),
        Just(KindSet(KindSet::of(Kind::D).0 | KindSet::of(Kind::G).0)),
        Just(KindSet(KindSet::of(Kind::G).0 | KindSet::of(Kind::S).0)),
    ];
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

fn node_strategy() -> impl Strategy<Value = Node> {
    vertex_strategy()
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
    fn printing_round_trips(root in node_strategy()) {
        let n = names();
        let p = Pattern { root };
        let text = print(&p, &n);
        let back = parse(&text, &n).map_err(|e| TestCaseError::fail(format!("{text}: {e}")))?;
        prop_assert_eq!(back, p, "{}", text);
    }

    #[test]
    fn compiled_matcher_agrees_with_backtracking_reference(root in node_strategy(), paths in prop::collection::vec(path_strategy(), 1..6)) {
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
            }
        }
    }

    #[test]
    fn a_set_steps_like_its_members(roots in prop::collection::vec(node_strategy(), 2..5), path in path_strategy()) {
        let patterns: Vec<Pattern> = roots.into_iter().map(|root| Pattern { root }).collect();
        let Ok(set) = FilterSet::compile(&patterns) else { return Ok(()) };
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
fn equivalent_heckbert_and_lpe_pairs_agree_on_random_paths() {
    let n = names();
    let pairs = [
        ("L S+ D E", "CD S+ L"),
        ("L D E", "C D L"),
        ("L X* S^R_mirror E", "C <R S 'mirror'> .* L"),
        ("L [DG]^R+ E", "C <R [DG]>+ L"),
        (
            "L_key S^T_glass S^T_glass D E",
            "C D <T S 'glass'> <T S 'glass'> 'key'",
        ),
        ("L X{2,3} E", "C [DGS]{2,3} L"),
    ];
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    for (h, l) in pairs {
        let a = parse(h, &n).unwrap();
        let b = parse_lpe(l, &n).unwrap();
        let set = FilterSet::compile(&[a, b]).unwrap();
        for _ in 0..2000 {
            let path = path_strategy().new_tree(&mut runner).unwrap().current();
            assert_eq!(
                set.matches(&path, 0),
                set.matches(&path, 1),
                "{h} vs {l} on {path:?}"
            );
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
    let mut completed_at = vec![];
    for (i, &t) in path.iter().enumerate() {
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
