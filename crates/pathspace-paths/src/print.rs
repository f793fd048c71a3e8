//! The canonical printer: one spelling per syntax tree, such that parsing it gives the tree
//! back (`parse(print(p)) == p` for every pattern the Heckbert parser produces). Vertices that
//! only OSL expressions can produce (any kind at all, several objects) print as equivalent
//! alternations.

use crate::ast::{KindSet, Node, ObjectSet, Pattern, VertexPred};
use crate::names::Names;
use crate::parse::is_name_char;
use crate::token::{Event, Kind};

/// Canonical Heckbert spelling of a pattern.
pub fn print(p: &Pattern, names: &Names) -> String {
    let mut out = String::new();
    node(&p.root, names, &mut out, false);
    out
}

fn node(n: &Node, names: &Names, out: &mut String, nested: bool) {
    match n {
        Node::Vertex(v) => vertex(v, names, out),
        Node::Seq(items) => {
            if nested {
                out.push('(');
            }
            for (i, it) in items.iter().enumerate() {
                if i > 0 {
                    out.push(' ');
                }
                node(it, names, out, matches!(it, Node::Seq(_) | Node::Alt(_)));
            }
            if nested {
                out.push(')');
            }
        }
        Node::Alt(items) => {
            if nested {
                out.push('(');
            }
            for (i, it) in items.iter().enumerate() {
                if i > 0 {
                    out.push_str(" | ");
                }
                node(it, names, out, matches!(it, Node::Alt(_)));
            }
            if nested {
                out.push(')');
            }
        }
        Node::Repeat {
            node: inner,
            min,
            max,
        } => {
            let wrap = match inner.as_ref() {
                Node::Seq(_) | Node::Alt(_) => true,
                // Unrepresentable vertices print as their own parenthesised alternation.
                Node::Vertex(_) => false,
                Node::Repeat { .. } => false,
            };
            if wrap {
                out.push('(');
            }
            node(inner, names, out, false);
            if wrap {
                out.push(')');
            }
            match (min, max) {
                (0, None) => out.push('*'),
                (1, None) => out.push('+'),
                (0, Some(1)) => out.push('?'),
                (n, None) => out.push_str(&format!("{{{n},}}")),
                (n, Some(m)) if n == m => out.push_str(&format!("{{{n}}}")),
                (n, Some(m)) => out.push_str(&format!("{{{n},{m}}}")),
            }
        }
    }
}

/// Whether the vertex has a direct spelling (one kind letter or a D/G/S class, one object).
fn representable(v: &VertexPred) -> bool {
    let kinds_ok =
        v.kinds.0.count_ones() == 1 || (v.kinds.0 & !KindSet::X.0 == 0 && v.kinds.0 != 0);
    kinds_ok && v.object.as_ref().is_none_or(|o| o.ids.len() == 1)
}

fn vertex(v: &VertexPred, names: &Names, out: &mut String) {
    if !representable(v) {
        // Spell as an alternation over kinds and objects.
        let kinds: Vec<KindSet> = if v.kinds.0 & KindSet::X.0 == KindSet::X.0 {
            let mut k: Vec<KindSet> = v
                .kinds
                .kinds()
                .filter(|k| matches!(k, Kind::L | Kind::E))
                .map(KindSet::of)
                .collect();
            k.push(KindSet::X);
            k
        } else {
            v.kinds.kinds().map(KindSet::of).collect()
        };
        let objects: Vec<Option<ObjectSet>> = match &v.object {
            Some(o) if !o.negated && o.ids.len() != 1 => o
                .ids
                .iter()
                .map(|&i| {
                    Some(ObjectSet {
                        ids: vec![i],
                        negated: false,
                    })
                })
                .collect(),
            o => vec![o.clone()],
        };
        let mut parts = vec![];
        for k in &kinds {
            for o in &objects {
                let mut s = String::new();
                vertex(
                    &VertexPred {
                        kinds: *k,
                        event: v.event,
                        object: o.clone(),
                        region: v.region,
                    },
                    names,
                    &mut s,
                );
                parts.push(s);
            }
        }
        if parts.is_empty() {
            // An empty object set matches nothing; `E_!E`-style spellings are not available, so
            // use a vertex that needs two different events.
            parts.push("(L^R)".into());
        }
        out.push('(');
        out.push_str(&parts.join(" | "));
        out.push(')');
        return;
    }
    let k = v.kinds;
    if k.0.count_ones() == 1 {
        out.push(k.kinds().next().unwrap().letter());
    } else if k == KindSet::X {
        out.push('X');
    } else {
        out.push('[');
        for kind in k.kinds() {
            out.push(kind.letter());
        }
        out.push(']');
    }
    match v.event {
        Some(Event::R) => out.push_str("^R"),
        Some(Event::T) => out.push_str("^T"),
        _ => {}
    }
    if let Some(o) = &v.object {
        out.push('_');
        if o.negated {
            out.push('!');
        }
        let id = o.ids[0];
        match names.object_name(id) {
            Some(n)
                if names.object(&n) == Some(id) && n.bytes().all(is_name_char) && !n.is_empty() =>
            {
                out.push_str(&n)
            }
            Some(n) if !n.contains('}') && !n.is_empty() && names.object(&n) == Some(id) => {
                out.push('{');
                out.push_str(&n);
                out.push('}');
            }
            _ => out.push_str(&id.to_string()),
        }
    }
    if let Some(r) = v.region {
        out.push('@');
        match names.region_name(r) {
            Some(n) if n.bytes().all(is_name_char) && !n.is_empty() => out.push_str(&n),
            _ => out.push_str(&r.to_string()),
        }
    }
}
