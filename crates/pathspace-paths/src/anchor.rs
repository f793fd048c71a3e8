//! Anchoring (DESIGN.md, "The path notation"): a pattern that does not begin with `L` gets
//! `L X*` in front, one that does not end with `E` gets `X* E` behind, so that every pattern
//! matches whole paths.
//!
//! The rule is applied to each match, not to the spelling: a match of an alternative that
//! begins with an L vertex needs no head, a match that begins with anything else (or is empty)
//! gets one; likewise at the eye end. For the usual patterns, whose first vertex is `L` or
//! cannot be a light at all, this is the same as looking at the first vertex. It matters for
//! vertices that may or may not be the light: the bare label that ends an OSL expression
//! (`C D <T S 'glass'>{2} 'key'`, where `'key'` is `(L|E|X)_key`) is the light `L_key` when it
//! is the path's first vertex, or a scattering vertex on `key` after an implicit `L X*`; `.`
//! at the light end likewise. Such an alternative is split into its matches that begin with L
//! and those that do not, and each part is anchored as the rule says.

use crate::ast::{KindSet, Node};
use crate::token::Kind;

const L: u8 = 1 << Kind::L as u8;
const E: u8 = 1 << Kind::E as u8;

/// One way of anchoring (part of) an alternative.
pub(crate) struct Anchored {
    /// Whether `L X*` goes in front.
    pub head: bool,
    /// The matches of the alternative this way covers.
    pub body: Node,
    /// Whether `X* E` goes behind.
    pub tail: bool,
}

/// The anchorings of one top-level alternative: together they match what the rule says.
pub(crate) fn anchored(alt: &Node) -> Vec<Anchored> {
    let mut out = vec![];
    for (head, front) in split(alt, L) {
        let reversed = front.reversed();
        for (tail, back) in split(&reversed, E) {
            out.push(Anchored {
                head,
                body: back.reversed(),
                tail,
            });
        }
    }
    out
}

/// `n` restricted to its matches that begin with a vertex of kind `end`, when it has both
/// such matches and others; otherwise `n` unchanged.
pub(crate) fn begin_with(n: &Node, end: Kind) -> Node {
    let end = 1 << end as u8;
    match split(n, end).as_slice() {
        [(false, with), (true, _)] => with.clone(),
        _ => n.clone(),
    }
}

/// `n` restricted to its matches that end with a vertex of kind `end`, when it has both such
/// matches and others; otherwise `n` unchanged.
pub(crate) fn end_with(n: &Node, end: Kind) -> Node {
    begin_with(&n.reversed(), end).reversed()
}

/// Split `n` by whether its matches begin with a vertex of kind `end` (`L`; `E` on a reversed
/// node): `(needs the implicit part, the matches that need it or not)`.
fn split(n: &Node, end: u8) -> Vec<(bool, Node)> {
    let (first, nullable) = first_kinds(n);
    let may_begin_with_end = first & end != 0;
    let may_begin_otherwise = first & !end & KindSet::ANY.0 != 0 || nullable;
    match (may_begin_with_end, may_begin_otherwise) {
        (true, false) => vec![(false, n.clone())],
        (false, _) => vec![(true, n.clone())],
        (true, true) => {
            let mut v = vec![];
            if let Some(with) = restrict_first(n, end, false) {
                v.push((false, with));
            }
            if let Some(without) = restrict_first(n, KindSet::ANY.0 & !end, true) {
                v.push((true, without));
            }
            v
        }
    }
}

/// The kinds a match of `n` can begin with, and whether `n` matches the empty sequence.
fn first_kinds(n: &Node) -> (u8, bool) {
    match n {
        Node::Vertex(v) => (v.kinds.0, false),
        Node::Seq(items) => {
            let mut kinds = 0;
            for it in items {
                let (k, nullable) = first_kinds(it);
                kinds |= k;
                if !nullable {
                    return (kinds, false);
                }
            }
            (kinds, true)
        }
        Node::Alt(items) => items.iter().fold((0, false), |(k, n), it| {
            let (k2, n2) = first_kinds(it);
            (k | k2, n || n2)
        }),
        Node::Repeat { node, min, max } => {
            if *max == Some(0) {
                (0, true)
            } else {
                let (k, nullable) = first_kinds(node);
                (k, *min == 0 || nullable)
            }
        }
    }
}

fn nullable(n: &Node) -> bool {
    first_kinds(n).1
}

/// The empty sequence.
fn empty() -> Node {
    Node::Seq(vec![])
}

fn alt_of(mut v: Vec<Node>) -> Option<Node> {
    match v.len() {
        0 => None,
        1 => v.pop(),
        _ => Some(Node::Alt(v)),
    }
}

fn seq_of(first: Node, rest: &[Node]) -> Node {
    if rest.is_empty() {
        return first;
    }
    let mut v = Vec::with_capacity(rest.len() + 1);
    v.push(first);
    v.extend(rest.iter().cloned());
    Node::Seq(v)
}

/// The matches of `n` whose first vertex has a kind in `mask`, and the empty match too when
/// `keep_empty` (and `n` has it); `None` when there are none.
fn restrict_first(n: &Node, mask: u8, keep_empty: bool) -> Option<Node> {
    match n {
        Node::Vertex(v) => {
            let kinds = v.kinds.0 & mask;
            (kinds != 0).then(|| {
                let mut v = v.clone();
                v.kinds = KindSet(kinds);
                Node::Vertex(v)
            })
        }
        Node::Seq(items) => restrict_seq(items, mask, keep_empty),
        Node::Alt(items) => alt_of(
            items
                .iter()
                .filter_map(|it| restrict_first(it, mask, keep_empty))
                .collect(),
        ),
        Node::Repeat { node, min, max } => {
            let mut opts = vec![];
            if keep_empty && nullable(n) {
                opts.push(empty());
            }
            if *max != Some(0)
                && let Some(first) = restrict_first(node, mask, false)
            {
                // The first non-empty repetition, then what may follow it. Empty repetitions
                // before it are free when the node matches the empty sequence, and then so
                // is the minimum.
                let rest_max = max.map(|m| m - 1);
                if rest_max == Some(0) {
                    opts.push(first);
                } else {
                    let rest = Node::Repeat {
                        node: node.clone(),
                        min: if nullable(node) {
                            0
                        } else {
                            min.saturating_sub(1)
                        },
                        max: rest_max,
                    };
                    opts.push(Node::Seq(vec![first, rest]));
                }
            }
            alt_of(opts)
        }
    }
}

fn restrict_seq(items: &[Node], mask: u8, keep_empty: bool) -> Option<Node> {
    let Some((head, rest)) = items.split_first() else {
        return keep_empty.then(empty);
    };
    let mut opts = vec![];
    if let Some(first) = restrict_first(head, mask, false) {
        opts.push(seq_of(first, rest));
    }
    if nullable(head)
        && let Some(r) = restrict_seq(rest, mask, keep_empty)
    {
        opts.push(r);
    }
    alt_of(opts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ast::VertexPred;

    fn v(kinds: u8) -> Node {
        Node::Vertex(VertexPred::kinds(KindSet(kinds)))
    }

    #[test]
    fn plain_patterns_are_not_split() {
        let d = 1 << Kind::D as u8;
        let lde = Node::Seq(vec![v(L), v(d), v(E)]);
        let a = anchored(&lde);
        assert_eq!(a.len(), 1);
        assert!(!a[0].head && !a[0].tail);
        assert_eq!(a[0].body, lde);
        let a = anchored(&v(d));
        assert_eq!(a.len(), 1);
        assert!(a[0].head && a[0].tail);
    }

    #[test]
    fn a_vertex_that_may_be_the_light_is_split() {
        // `.` alone: the light (then the tail), or a non-light (head and tail).
        let a = anchored(&v(KindSet::ANY.0));
        let parts: Vec<_> = a
            .iter()
            .map(|a| {
                let Node::Vertex(v) = &a.body else { panic!() };
                (a.head, v.kinds.0, a.tail)
            })
            .collect();
        // L first: no head, and L is not E: tail. Not L: head; E or not E at the end.
        assert!(parts.contains(&(false, L, true)));
        assert!(parts.contains(&(true, E, false)));
        assert!(parts.contains(&(true, KindSet::X.0, true)));
        assert_eq!(parts.len(), 3);
    }
}
