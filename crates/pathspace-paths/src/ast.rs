//! The pattern syntax tree shared by both syntaxes (light → eye order).

use crate::token::{Event, Kind, Token};

/// A set of vertex kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct KindSet(pub u8);

impl KindSet {
    /// One kind.
    pub const fn of(k: Kind) -> Self {
        KindSet(1 << k as u8)
    }
    /// `X`: any scattering kind (D, G or S).
    pub const X: KindSet = KindSet(0b11100);
    /// Every kind.
    pub const ANY: KindSet = KindSet(0b11111);

    /// Whether the set holds `k`.
    #[inline]
    pub fn contains(self, k: Kind) -> bool {
        self.0 & (1 << k as u8) != 0
    }

    /// The kinds in order.
    pub fn kinds(self) -> impl Iterator<Item = Kind> {
        Kind::ALL.into_iter().filter(move |k| self.contains(*k))
    }
}

/// Which objects a vertex may be on.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObjectSet {
    /// Object ids, sorted and unique.
    pub ids: Vec<u32>,
    /// Match every object except those.
    pub negated: bool,
}

impl ObjectSet {
    /// Whether `object` is in the set.
    #[inline]
    pub fn contains(&self, object: u32) -> bool {
        self.ids.binary_search(&object).is_ok() != self.negated
    }
}

/// What one pattern vertex requires of a path vertex.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VertexPred {
    /// Allowed kinds.
    pub kinds: KindSet,
    /// Required event, if any.
    pub event: Option<Event>,
    /// Required object(s), if any.
    pub object: Option<ObjectSet>,
    /// Named region the vertex must lie in, if any.
    pub region: Option<u32>,
}

impl VertexPred {
    /// A vertex of any of `kinds`, with no other condition.
    pub fn kinds(kinds: KindSet) -> Self {
        Self {
            kinds,
            event: None,
            object: None,
            region: None,
        }
    }

    /// Whether a token satisfies everything but the region condition.
    #[inline]
    pub fn matches_token(&self, t: Token) -> bool {
        self.kinds.contains(t.kind())
            && self.event.is_none_or(|e| e == t.event())
            && self.object.as_ref().is_none_or(|o| o.contains(t.object()))
    }
}

/// A pattern node.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// One vertex.
    Vertex(VertexPred),
    /// Concatenation.
    Seq(Vec<Node>),
    /// Alternation.
    Alt(Vec<Node>),
    /// Repetition between `min` and `max` times (`None` = unbounded).
    Repeat {
        /// What repeats.
        node: Box<Node>,
        /// Fewest repetitions.
        min: u32,
        /// Most repetitions.
        max: Option<u32>,
    },
}

impl Node {
    /// The same pattern read in the other direction.
    pub fn reversed(&self) -> Node {
        match self {
            Node::Vertex(v) => Node::Vertex(v.clone()),
            Node::Seq(v) => Node::Seq(v.iter().rev().map(Node::reversed).collect()),
            Node::Alt(v) => Node::Alt(v.iter().map(Node::reversed).collect()),
            Node::Repeat { node, min, max } => Node::Repeat {
                node: Box::new(node.reversed()),
                min: *min,
                max: *max,
            },
        }
    }

    /// The top-level alternatives.
    pub fn alternatives(&self) -> Vec<&Node> {
        match self {
            Node::Alt(v) => v.iter().collect(),
            n => vec![n],
        }
    }

    /// The vertex every match necessarily starts with, if the node begins with a plain vertex.
    pub fn first_vertex(&self) -> Option<&VertexPred> {
        match self {
            Node::Vertex(v) => Some(v),
            Node::Seq(v) => v.first()?.first_vertex(),
            _ => None,
        }
    }

    /// The vertex every match necessarily ends with, if the node ends with a plain vertex.
    pub fn last_vertex(&self) -> Option<&VertexPred> {
        match self {
            Node::Vertex(v) => Some(v),
            Node::Seq(v) => v.last()?.last_vertex(),
            _ => None,
        }
    }
}

/// A parsed pattern (light → eye), before anchoring.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Pattern {
    /// The tree.
    pub root: Node,
}
