//! Short English descriptions of path classes and patterns, using object names:
//! "caustic through Glass Bunny onto Floor", "direct light from Key Spot on Floor",
//! "indirect diffuse light via Red Wall", "reflection in Mirror".

use crate::ast::{KindSet, Node, ObjectSet, Pattern, VertexPred};
use crate::names::Names;
use crate::print::print;
use crate::token::{Event, Kind};

/// Describe a pattern (light → eye) in words.
pub fn describe(p: &Pattern, names: &Names) -> String {
    let alts = p.root.alternatives();
    if alts.len() > 1 {
        return alts
            .iter()
            .map(|a| describe(&Pattern { root: (*a).clone() }, names))
            .collect::<Vec<_>>()
            .join(", or ");
    }
    describe_seq(alts[0], names).unwrap_or_else(|| format!("paths matching {}", print(p, names)))
}

/// An element of a flattened sequence: a vertex, repeated between min and max times.
struct Item<'a> {
    v: &'a VertexPred,
    min: u32,
    max: Option<u32>,
}

fn flatten<'a>(n: &'a Node, out: &mut Vec<Item<'a>>) -> bool {
    match n {
        Node::Vertex(v) => {
            out.push(Item {
                v,
                min: 1,
                max: Some(1),
            });
            true
        }
        Node::Seq(items) => items.iter().all(|i| flatten(i, out)),
        Node::Repeat { node, min, max } => match node.as_ref() {
            Node::Vertex(v) => {
                out.push(Item {
                    v,
                    min: *min,
                    max: *max,
                });
                true
            }
            _ => false,
        },
        Node::Alt(_) => false,
    }
}

/// "Glass Bunny" from "glass_bunny".
pub fn pretty_name(name: &str) -> String {
    name.split(['_', '-', ' '])
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
                .unwrap_or_default()
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn objects(o: &Option<ObjectSet>, names: &Names) -> Option<String> {
    let o = o.as_ref()?;
    let list: Vec<String> = o
        .ids
        .iter()
        .map(|&i| {
            names
                .object_name(i)
                .map(|n| pretty_name(&n))
                .unwrap_or_else(|| format!("object {i}"))
        })
        .collect();
    Some(if o.negated {
        format!("anything but {}", list.join(" or "))
    } else {
        list.join(" or ")
    })
}

fn is(v: &VertexPred, k: Kind) -> bool {
    v.kinds == KindSet::of(k)
}

fn describe_seq(n: &Node, names: &Names) -> Option<String> {
    let mut items = vec![];
    if !flatten(n, &mut items) {
        return None;
    }
    // Strip the light and the eye; remember the light's name.
    let light = match items.first() {
        Some(i) if is(i.v, Kind::L) && i.min == 1 && i.max == Some(1) => Some(items.remove(0)),
        _ => None,
    };
    let eye = matches!(items.last(), Some(i) if is(i.v, Kind::E) && i.min == 1 && i.max == Some(1));
    if eye {
        items.pop();
    }
    let from = light
        .as_ref()
        .and_then(|l| objects(&l.v.object, names))
        .map(|n| format!(" from {n}"))
        .unwrap_or_default();
    let region = items
        .iter()
        .find_map(|i| i.v.region)
        .and_then(|r| names.region_name(r))
        .map(|r| format!(" in region {r}"))
        .unwrap_or_default();
    let single = |i: &Item| i.min == 1 && i.max == Some(1);
    let on = |i: &Item| objects(&i.v.object, names);

    // Reflections and refractions seen by the eye: ... S^R_obj E.
    if eye
        && let Some(last) = items.last()
        && single(last)
        && is(last.v, Kind::S)
    {
        let what = match last.v.event {
            Some(Event::T) => "refraction through",
            _ => "reflection in",
        };
        let obj = on(last).unwrap_or_else(|| "a specular surface".into());
        return Some(format!("{what} {obj}{region}"));
    }
    if eye
        && let Some(last) = items.last()
        && single(last)
        && is(last.v, Kind::G)
    {
        let obj = on(last).unwrap_or_else(|| "a glossy surface".into());
        return Some(format!("glossy reflection in {obj}{region}"));
    }
    // Receivers: the last item when diffuse (or any scattering kind).
    let (receiver, chain) = match items.split_last() {
        Some((r, rest)) if r.v.kinds == KindSet::of(Kind::D) || r.v.kinds == KindSet::X => {
            (Some(r), rest)
        }
        _ => (None, &items[..]),
    };
    let onto = receiver
        .and_then(on)
        .map(|n| format!(" onto {n}"))
        .unwrap_or_default();
    if let (true, Some(r)) = (chain.is_empty(), receiver) {
        let on_txt = on(r).map(|n| format!(" on {n}")).unwrap_or_default();
        let kind = if r.v.kinds == KindSet::of(Kind::D) {
            "direct diffuse light"
        } else {
            "direct light"
        };
        let kind = if from.is_empty() && on_txt.is_empty() {
            kind
        } else {
            "direct light"
        };
        return Some(format!("{kind}{from}{on_txt}{region}"));
    }
    if !chain.is_empty()
        && chain
            .iter()
            .all(|i| is(i.v, Kind::S) || i.v.kinds == KindSet(KindSet::of(Kind::S).0))
    {
        let through: Vec<String> = dedup(chain.iter().filter_map(on).collect());
        let through = if through.is_empty() {
            String::new()
        } else {
            format!(" through {}", through.join(" and "))
        };
        let plural =
            chain.iter().any(|i| i.max != Some(1)) && through.is_empty() && onto.is_empty();
        return Some(format!(
            "{}{through}{from}{onto}{region}",
            if plural { "caustics" } else { "caustic" }
        ));
    }
    if !chain.is_empty() && chain.iter().all(|i| is(i.v, Kind::D)) {
        let via: Vec<String> = dedup(chain.iter().filter_map(on).collect());
        let via = if via.is_empty() {
            String::new()
        } else {
            format!(" via {}", via.join(" and "))
        };
        return Some(format!("indirect diffuse light{from}{via}{onto}{region}"));
    }
    if !chain.is_empty() && receiver.is_some() {
        let n = chain.iter().map(|i| i.min).sum::<u32>();
        let bounces = if n == 1 { "bounce" } else { "bounces" };
        return Some(format!(
            "indirect light{from} after {}{n} {bounces}{onto}{region}",
            if chain.iter().any(|i| i.max != Some(i.min)) {
                "at least "
            } else {
                ""
            }
        ));
    }
    None
}

fn dedup(mut v: Vec<String>) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    v.retain(|s| seen.insert(s.clone()));
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse::parse;

    fn names() -> Names {
        Names::new(
            vec![
                "key_spot".into(),
                "glass_bunny".into(),
                "floor".into(),
                "red_wall".into(),
                "mirror".into(),
            ],
            vec!["P".into()],
        )
    }

    fn d(s: &str) -> String {
        let n = names();
        describe(&parse(s, &n).unwrap(), &n)
    }

    #[test]
    fn describes_the_common_classes() {
        assert_eq!(
            d("L_key_spot S^T_glass_bunny S^T_glass_bunny D_floor E"),
            "caustic through Glass Bunny from Key Spot onto Floor"
        );
        assert_eq!(
            d("L_key_spot D_floor E"),
            "direct light from Key Spot on Floor"
        );
        assert_eq!(
            d("L D_red_wall D_floor E"),
            "indirect diffuse light via Red Wall onto Floor"
        );
        assert_eq!(d("X S^R_mirror E"), "reflection in Mirror");
        assert_eq!(d("L S+ X E"), "caustics");
        assert_eq!(d("L D E"), "direct diffuse light");
        assert!(d("L (D|G)+ E").starts_with("paths matching"));
    }
}
