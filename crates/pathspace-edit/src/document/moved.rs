//! Which vertex a retarget moves, read from its filter's syntax tree: a light-side retarget
//! moves the last vertex of its filter (the implicit `X* E` tail follows it), an eye-side one
//! the first (the implicit `L X*` head precedes it). A filter whose moved vertex can be the
//! light or the eye can never be applied, and is rejected when the document is loaded.

use super::model::Side;
use pathspace_paths::{Kind, KindSet, Node, VertexPred};

/// The vertices a match of `node` can start (`last` false) or end (`last` true) with, pushed
/// onto `out`; returns whether `node` matches the empty sequence.
fn ends<'a>(node: &'a Node, last: bool, out: &mut Vec<&'a VertexPred>) -> bool {
    match node {
        Node::Vertex(v) => {
            out.push(v);
            false
        }
        Node::Seq(items) => {
            let mut step = |n: &'a Node| ends(n, last, out);
            if last {
                items.iter().rev().all(&mut step)
            } else {
                items.iter().all(&mut step)
            }
        }
        Node::Alt(items) => items
            .iter()
            .fold(false, |empty, n| ends(n, last, out) | empty),
        Node::Repeat { node, min, max } => {
            if *max == Some(0) {
                return true;
            }
            ends(node, last, out) || *min == 0
        }
    }
}

/// `Err(reason)` when the vertex a retarget on `side` moves can be a light or the eye
/// (a vertex that can only be `L` or `E`). Events and kinds on the moved vertex are allowed.
pub(crate) fn check(root: &Node, side: Side) -> Result<(), String> {
    let last = side == Side::Light;
    let mut vertices = vec![];
    ends(root, last, &mut vertices);
    let ends_kinds = vertices
        .iter()
        .map(|v| v.kinds)
        // An empty kind set matches nothing (LPE `s`): no vertex to move there.
        .filter(|k| k.0 != 0 && k.0 & KindSet::X.0 == 0)
        .fold(KindSet(0), |a, k| KindSet(a.0 | k.0));
    if ends_kinds.0 == 0 {
        return Ok(());
    }
    let what = match (ends_kinds.contains(Kind::L), ends_kinds.contains(Kind::E)) {
        (true, true) => "a light (L) or the eye (E)",
        (true, false) => "a light (L)",
        _ => "the eye (E)",
    };
    Err(if last {
        format!(
            "a light-side retarget moves the last vertex of its filter (before the implicit \
             'X* E'), and this filter can end with {what}, which cannot be moved: end it with \
             the vertex to move, e.g. 'L S+ X@P'"
        )
    } else {
        format!(
            "an eye-side retarget moves the first vertex of its filter (after the implicit \
             'L X*'), and this filter can start with {what}, which cannot be moved: start it \
             with the vertex to move, e.g. 'X@P S^R E'"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_paths::{Names, parse};

    fn check_text(text: &str, side: Side) -> Result<(), String> {
        let names = Names::permissive();
        check(&parse(text, &names).unwrap().root, side)
    }

    #[test]
    fn the_moved_vertex_is_the_filters_last_or_first() {
        for ok in [
            "L S+ X@P",
            "L S^T_glass D",
            "L (S|D) X@P",
            "L S+ X^R",
            "S X",
        ] {
            assert_eq!(check_text(ok, Side::Light), Ok(()), "{ok}");
        }
        for bad in ["L S E", "L", "L S*", "L (S|E)", "L S (D E)?"] {
            assert!(check_text(bad, Side::Light).is_err(), "{bad}");
        }
        for ok in ["X@P S^R_mirror E", "D^R E", "(S|D) E"] {
            assert_eq!(check_text(ok, Side::Eye), Ok(()), "{ok}");
        }
        for bad in ["L S E", "E", "S* E", "(L|S) E"] {
            assert!(check_text(bad, Side::Eye).is_err(), "{bad}");
        }
    }
}
