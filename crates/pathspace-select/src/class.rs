//! Path classes of selected vertices: the tokens from the sub-path's start (the light for
//! photons, the eye for importons) to the vertex before the one in the region, plus the object
//! of that vertex. Classes can be grouped by higher-level descriptors for large scenes, and each
//! becomes a pattern of the notation engine that selects exactly its vertices.

use pathspace_paths::{
    Event, Kind, KindSet, MAX_PATH, Node, ObjectSet, PathPrefix, Pattern, Token, VertexPred,
};

/// Which sub-paths are binned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Photons: light sub-paths (`L … X@P`).
    Light,
    /// Importons: eye sub-paths (`X@P … E`).
    Eye,
}

/// How finely classes are told apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Grouping {
    /// Every token sequence is its own class.
    Exact,
    /// Runs of vertices with the same token collapse into one repeated vertex
    /// (`S^T_glass S^T_glass` and `S^T_glass` → `S^T_glass+`).
    Runs,
    /// Only the objects count (kinds and events are dropped), runs collapsed.
    Objects,
    /// Only kinds and events count (objects are dropped), runs collapsed.
    Kinds,
}

/// The exact class of one record: its prefix tokens and the object it landed on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ExactClass {
    /// Tokens before the selected vertex, from the start of the sub-path.
    pub prefix: PathPrefix,
    /// Object of the selected vertex.
    pub landing: u32,
}

impl ExactClass {
    /// The class of a record's prefix (longer prefixes are cut at [`MAX_PATH`] tokens).
    pub fn new(prefix: &[Token], landing: u32) -> Self {
        let mut p = PathPrefix::new();
        for &t in &prefix[..prefix.len().min(MAX_PATH)] {
            p.push(t);
        }
        Self { prefix: p, landing }
    }
}

/// One vertex of a grouped class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Step {
    /// Kind (`None`: any scattering kind).
    pub kind: Option<Kind>,
    /// Event (`None`: either).
    pub event: Option<Event>,
    /// Object (`None`: any).
    pub object: Option<u32>,
    /// One or more such vertices in a row.
    pub repeated: bool,
}

/// A class as ranked: steps in sub-path order (from its start) and the landing object.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Class {
    /// Vertices before the selected one, from the start of the sub-path.
    pub steps: Vec<Step>,
    /// Object of the selected vertex.
    pub landing: u32,
}

impl Class {
    /// Group an exact class.
    pub fn group(exact: &ExactClass, grouping: Grouping) -> Class {
        let mut steps: Vec<Step> = vec![];
        for (i, t) in exact.prefix.as_slice().iter().enumerate() {
            // The start (L or E) is never generalised.
            let keep_kind = i == 0 || grouping != Grouping::Objects;
            let s = Step {
                kind: keep_kind.then(|| t.kind()),
                event: (keep_kind && t.event() != Event::None).then(|| t.event()),
                object: (i == 0 || grouping != Grouping::Kinds)
                    .then(|| t.object())
                    .filter(|&o| o != pathspace_paths::NO_OBJECT),
                // Grouped classes are sequences of runs: each step stands for one or more
                // vertices, so that the classes still partition the records and each
                // pattern (`a+ b+ a+`) selects exactly its own.
                repeated: i > 0 && grouping != Grouping::Exact,
            };
            if grouping == Grouping::Exact || i == 0 || steps.last() != Some(&s) {
                steps.push(s);
            }
        }
        Class {
            steps,
            landing: exact.landing,
        }
    }

    /// Whether the class visits `objects` in this order (light side: in the order light
    /// meets them; the landing object counts last).
    pub fn visits_in_order(exact: &ExactClass, objects: &[u32]) -> bool {
        visits_in_order(exact.prefix.as_slice(), exact.landing, objects)
    }

    /// The pattern (light → eye) selecting this class's vertices; `region` names the region
    /// the selected vertex must lie in.
    pub fn pattern(&self, side: Side, region: Option<u32>) -> Pattern {
        let vertex = |s: &Step| {
            let pred = VertexPred {
                kinds: s.kind.map_or(KindSet::X, KindSet::of),
                event: s.event,
                object: s.object.map(|o| ObjectSet {
                    ids: vec![o],
                    negated: false,
                }),
                region: None,
            };
            if s.repeated {
                Node::Repeat {
                    node: Box::new(Node::Vertex(pred)),
                    min: 1,
                    max: None,
                }
            } else {
                Node::Vertex(pred)
            }
        };
        let landing = Node::Vertex(VertexPred {
            kinds: KindSet::X,
            event: None,
            object: Some(ObjectSet {
                ids: vec![self.landing],
                negated: false,
            }),
            region,
        });
        let mut nodes: Vec<Node> = self.steps.iter().map(vertex).collect();
        match side {
            Side::Light => nodes.push(landing),
            Side::Eye => {
                nodes.reverse();
                nodes.insert(0, landing);
            }
        }
        Pattern {
            root: Node::Seq(nodes),
        }
    }
}

/// Whether a sub-path (its prefix, then the landing object) visits `objects` in this order.
pub fn visits_in_order(prefix: &[Token], landing: u32, objects: &[u32]) -> bool {
    let mut want = objects.iter();
    let mut next = want.next();
    for o in prefix.iter().map(|t| t.object()).chain([landing]) {
        if next == Some(&o) {
            next = want.next();
        }
    }
    next.is_none()
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_paths::Names;

    fn t(k: Kind, e: Event, o: u32) -> Token {
        Token::new(k, e, o)
    }

    #[test]
    fn grouping_collapses_runs_and_drops_details() {
        let prefix = [
            t(Kind::L, Event::None, 9),
            t(Kind::S, Event::T, 6),
            t(Kind::S, Event::T, 6),
            t(Kind::D, Event::R, 3),
        ];
        let e = ExactClass::new(&prefix, 0);
        assert_eq!(Class::group(&e, Grouping::Exact).steps.len(), 4);
        let runs = Class::group(&e, Grouping::Runs);
        assert_eq!(runs.steps.len(), 3);
        assert!(!runs.steps[0].repeated && runs.steps[1].repeated && runs.steps[2].repeated);
        // One glass vertex or two: the same run class.
        let once = ExactClass::new(&[prefix[0], prefix[1], prefix[3]], 0);
        assert_eq!(Class::group(&once, Grouping::Runs), runs);
        let objects = Class::group(&e, Grouping::Objects);
        assert_eq!(objects.steps[1].kind, None);
        assert_eq!(objects.steps[0].kind, Some(Kind::L));
        let kinds = Class::group(&e, Grouping::Kinds);
        assert_eq!(
            (kinds.steps[1].object, kinds.steps[0].object),
            (None, Some(9))
        );
        assert!(Class::visits_in_order(&e, &[6, 3, 0]));
        assert!(!Class::visits_in_order(&e, &[3, 6]));
    }

    #[test]
    fn patterns_print_and_parse_back() {
        let names = Names::new((0..10).map(|i| format!("o{i}")).collect(), vec!["P".into()]);
        let prefix = [
            t(Kind::L, Event::None, 9),
            t(Kind::S, Event::T, 6),
            t(Kind::S, Event::T, 6),
        ];
        let c = Class::group(&ExactClass::new(&prefix, 0), Grouping::Runs);
        let text = pathspace_paths::print(&c.pattern(Side::Light, Some(0)), &names);
        assert_eq!(text, "L_o9 S^T_o6+ X_o0@P");
        let back = pathspace_paths::parse(&text, &names).unwrap();
        assert_eq!(back, c.pattern(Side::Light, Some(0)));
        let eye = [
            t(Kind::E, Event::None, pathspace_paths::NO_OBJECT),
            t(Kind::S, Event::R, 5),
        ];
        let c = Class::group(&ExactClass::new(&eye, 2), Grouping::Exact);
        let text = pathspace_paths::print(&c.pattern(Side::Eye, Some(0)), &names);
        assert_eq!(text, "X_o2@P S^R_o5 E");
    }
}
