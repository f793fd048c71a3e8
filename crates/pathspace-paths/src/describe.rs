//! Short English descriptions of path classes and patterns, for lighting artists, using object
//! names: "caustic from Key Spot through Glass Bunny (2 refractions) onto Floor", "direct
//! diffuse light from Key Spot on Floor", "indirect diffuse light via Red Wall onto Floor",
//! "reflection in Mirror".
//!
//! A description follows the light: where it comes *from*, what it passes *through*
//! (transmission), bounces *off* (specular reflection) or goes *via* (other scattering), what
//! it lands *on* (the receiver), and what the eye sees it *in* (a specular vertex just before
//! the eye). Counts are spelt out whenever they are not one ("(2 refractions)", "(1 or more
//! bounces)"), so patterns that select different paths read differently; what cannot be put
//! in a few words falls back to "paths matching …".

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

/// A run of one vertex predicate, repeated between `min` and `max` times.
#[derive(Clone)]
struct Run<'a> {
    v: &'a VertexPred,
    kinds: KindSet,
    min: u32,
    max: Option<u32>,
}

impl Run<'_> {
    fn single(&self) -> bool {
        self.min == 1 && self.max == Some(1)
    }

    /// Any scattering vertex, on anything, anywhere.
    fn unconstrained(&self) -> bool {
        self.kinds == KindSet::X
            && self.v.event.is_none()
            && self.v.object.is_none()
            && self.v.region.is_none()
    }
}

fn flatten<'a>(n: &'a Node, out: &mut Vec<Run<'a>>) -> bool {
    match n {
        Node::Vertex(v) => {
            out.push(Run {
                v,
                kinds: v.kinds,
                min: 1,
                max: Some(1),
            });
            true
        }
        Node::Seq(items) => items.iter().all(|i| flatten(i, out)),
        Node::Repeat { node, min, max } => match node.as_ref() {
            Node::Vertex(v) => {
                out.push(Run {
                    v,
                    kinds: v.kinds,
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

/// Consecutive runs of the same vertex become one.
fn merge(runs: Vec<Run<'_>>) -> Vec<Run<'_>> {
    let mut out: Vec<Run> = vec![];
    for r in runs {
        if let Some(last) = out.last_mut()
            && last.v == r.v
            && last.kinds == r.kinds
        {
            last.min += r.min;
            last.max = last.max.zip(r.max).map(|(a, b)| a + b);
            continue;
        }
        out.push(r);
    }
    out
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

fn object_list(o: &ObjectSet, names: &Names) -> String {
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
    if list.is_empty() {
        "nothing".into()
    } else {
        list.join(" or ")
    }
}

/// The objects a vertex must be on, in words.
fn objects(o: &Option<ObjectSet>, names: &Names) -> Option<String> {
    let o = o.as_ref()?;
    Some(if o.negated {
        if o.ids.is_empty() {
            "anything".into()
        } else {
            format!("anything but {}", object_list(o, names))
        }
    } else {
        object_list(o, names)
    })
}

fn region(v: &VertexPred, names: &Names) -> String {
    v.region
        .map(|r| {
            format!(
                " in region {}",
                names.region_name(r).unwrap_or_else(|| r.to_string())
            )
        })
        .unwrap_or_default()
}

const D: u8 = 1 << Kind::D as u8;
const G: u8 = 1 << Kind::G as u8;
const S: u8 = 1 << Kind::S as u8;

/// "diffuse", "glossy or specular", or "" for any scattering.
fn adjective(k: KindSet) -> &'static str {
    match k.0 & KindSet::X.0 {
        x if x == KindSet::X.0 => "",
        D => "diffuse",
        G => "glossy",
        S => "specular",
        x if x == D | G => "diffuse or glossy",
        x if x == G | S => "glossy or specular",
        x if x == D | S => "diffuse or specular",
        _ => "",
    }
}

/// What one vertex of a run does, without the kind: "refraction", "reflection", "bounce".
fn base_noun(k: KindSet, e: Option<Event>) -> &'static str {
    match e {
        Some(Event::T) if k == KindSet::of(Kind::S) => "refraction",
        Some(Event::T) => "transmission",
        Some(Event::R) => "reflection",
        _ => "bounce",
    }
}

/// "1", "2", "1 or more", "any number of", "up to 3", "1 to 3".
fn count(min: u32, max: Option<u32>) -> String {
    match (min, max) {
        (0, None) => "any number of".into(),
        (n, None) => format!("{n} or more"),
        (0, Some(m)) => format!("up to {m}"),
        (n, Some(m)) if n == m => n.to_string(),
        (n, Some(m)) => format!("{n} to {m}"),
    }
}

/// "2 refractions", "1 glossy reflection", "1 or more specular bounces"; with `adjective`
/// false the kind is left out (the sentence has said it).
fn counted(r: &Run, with_adjective: bool) -> String {
    let adj = if with_adjective {
        adjective(r.kinds)
    } else {
        ""
    };
    let base = base_noun(r.kinds, r.v.event);
    // "refraction" already says specular.
    let adj = if base == "refraction" { "" } else { adj };
    let plural = if r.max == Some(1) { "" } else { "s" };
    let noun = if adj.is_empty() {
        format!("{base}{plural}")
    } else {
        format!("{adj} {base}{plural}")
    };
    format!("{} {noun}", count(r.min, r.max))
}

/// One chain run in words: "through Glass Bunny (2 refractions)", "off Mirror", "via Red
/// Wall", "via 2 diffuse bounces". `specular_chain`: the sentence has said the chain is
/// specular (a caustic), so named specular vertices need no "(specular)".
fn segment(r: &Run, names: &Names, specular_chain: bool) -> String {
    let here = region(r.v, names);
    let Some(obj) = objects(&r.v.object, names) else {
        return format!("via {}{here}", counted(r, true));
    };
    let s = r.kinds == KindSet::of(Kind::S);
    let prep = match r.v.event {
        Some(Event::T) => "through",
        Some(Event::R) if s => "off",
        _ => "via",
    };
    let detail = if !r.single() {
        format!(
            " ({})",
            counted(r, !(s && (specular_chain || prep != "via")))
        )
    } else {
        let implied = r.kinds == KindSet::X
            || (s && (specular_chain || prep != "via"))
            || (r.kinds == KindSet::of(Kind::D) && prep == "via");
        if implied {
            String::new()
        } else {
            format!(" ({})", adjective(r.kinds))
        }
    };
    format!("{prep} {obj}{here}{detail}")
}

fn segments(chain: &[Run], names: &Names, specular_chain: bool) -> String {
    chain
        .iter()
        .map(|r| segment(r, names, specular_chain))
        .collect::<Vec<_>>()
        .join(" then ")
}

/// The specular run just before the eye: (noun form, "seen …" form).
fn seen(r: &Run, names: &Names) -> (String, String) {
    let here = region(r.v, names);
    let (noun, prep) = match r.v.event {
        Some(Event::R) => ("reflection", "in"),
        Some(Event::T) => ("refraction", "through"),
        _ => ("reflection or refraction", "via"),
    };
    match objects(&r.v.object, names) {
        Some(obj) => {
            let detail = if r.single() {
                String::new()
            } else {
                format!(" ({})", counted(r, false))
            };
            (
                format!("{noun} in {obj}{here}{detail}")
                    .replace("refraction in", "refraction through"),
                format!("{prep} {obj}{here}{detail}"),
            )
        }
        None if r.single() => (
            format!("specular {noun}{here}"),
            format!("via a specular {noun}{here}"),
        ),
        None => (
            format!("{}{here}", counted(r, true)),
            format!("via {}{here}", counted(r, true)),
        ),
    }
}

/// The receiver of light, in words: "Floor", "diffuse Floor", "a diffuse surface".
fn receiver_text(r: &Run, names: &Names, with_kind: bool) -> Option<String> {
    let here = region(r.v, names);
    let adj = adjective(r.kinds);
    match objects(&r.v.object, names) {
        Some(obj) if with_kind && !adj.is_empty() => Some(format!("{adj} {obj}{here}")),
        Some(obj) => Some(format!("{obj}{here}")),
        None if with_kind && !adj.is_empty() => Some(format!("a {adj} surface{here}")),
        None if !here.is_empty() => Some(here.trim_start().replacen("in ", "", 1)),
        None => None,
    }
}

/// " on Floor", " onto Floor", " through Curtain", or "" — and " (transmitted)" for a
/// transmitting receiver without a name.
fn landing(r: &Run, names: &Names, onto: bool, with_kind: bool) -> String {
    let transmitted = r.v.event == Some(Event::T);
    match receiver_text(r, names, with_kind) {
        Some(t) if transmitted => format!(" through {t}"),
        Some(t) => format!(" {} {t}", if onto { "onto" } else { "on" }),
        None if transmitted => " (transmitted)".into(),
        None if r.v.event == Some(Event::R) => " (reflected)".into(),
        None => String::new(),
    }
}

/// What the light part of a path (before the eye's specular view) amounts to.
enum Light {
    /// Anything at all.
    Anything,
    /// Just the light, seen (or seen in something) without scattering.
    Source(String),
    /// A surface, without saying how light reaches it (the pattern leaves that open).
    Surface(String),
    /// Light transport.
    Transport(String),
}

fn describe_seq(n: &Node, names: &Names) -> Option<String> {
    let mut items = vec![];
    if !flatten(n, &mut items) {
        return None;
    }
    let l = KindSet::of(Kind::L);
    let e = KindSet::of(Kind::E);
    let light = match items.first() {
        Some(i) if i.kinds == l && i.single() => Some(items.remove(0)),
        _ => None,
    };
    let eye = matches!(items.last(), Some(i) if i.kinds == e && i.single());
    if eye {
        items.pop();
    }
    // Between the ends only scattering vertices occur on real paths: `.` there is X.
    for i in &mut items {
        if i.kinds.0 & KindSet::X.0 == 0 {
            return None;
        }
        i.kinds = KindSet(i.kinds.0 & KindSet::X.0);
    }
    let mut runs = merge(items);
    let view = match runs.last() {
        Some(r) if eye && r.kinds == KindSet::of(Kind::S) => runs.pop(),
        _ => None,
    };
    let source = light.as_ref().map(|l| {
        let here = region(l.v, names);
        match &l.v.object {
            None => format!("light{here}"),
            Some(o) if o.negated => match objects(&Some(o.clone()), names) {
                Some(t) => format!(
                    "light from {}{here}",
                    t.replacen("anything", "any light", 1)
                ),
                None => format!("light{here}"),
            },
            Some(o) => format!("{}{here}", object_list(o, names)),
        }
    });
    let from = light
        .as_ref()
        .map(|l| {
            let here = region(l.v, names);
            match objects(&l.v.object, names) {
                Some(t) => format!(" from {}{here}", t.replacen("anything", "any light", 1)),
                None if here.is_empty() => String::new(),
                None => format!(" from a light{here}"),
            }
        })
        .unwrap_or_default();

    let what = light_part(&runs, light.is_some(), &from, source, view.is_some(), names);
    Some(match (what, view) {
        (Light::Anything, None) => "all light".into(),
        (Light::Anything, Some(v)) => seen(&v, names).0,
        (Light::Surface(s), Some(v)) => format!("{} of {s}", seen(&v, names).0),
        (Light::Surface(s), None) => s,
        (Light::Source(s), None) if eye => format!("{s} seen directly"),
        (Light::Source(s), None) => {
            if s == "light" {
                "all light".into()
            } else if s.starts_with("light") {
                format!("all {s}")
            } else {
                format!("all light from {s}")
            }
        }
        (Light::Source(s), Some(v)) => format!("{s} seen {}", seen(&v, names).1),
        (Light::Transport(t), None) => t,
        (Light::Transport(t), Some(v)) => format!("{t}, seen {}", seen(&v, names).1),
    })
}

fn light_part(
    runs: &[Run],
    has_light: bool,
    from: &str,
    source: Option<String>,
    viewed: bool,
    names: &Names,
) -> Light {
    if runs.is_empty() {
        return source.map_or(Light::Anything, Light::Source);
    }
    if from.is_empty() && runs.iter().all(|r| r.unconstrained() && r.min == 0) {
        return Light::Anything;
    }
    // One unnamed run: "indirect diffuse light (2 bounces)".
    if let [r] = runs
        && r.v.object.is_none()
    {
        let total = (r.min, r.max);
        let prefix = if !has_light {
            ""
        } else if total == (1, Some(1)) {
            "direct "
        } else if total.0 >= 2 {
            "indirect "
        } else {
            ""
        };
        let adj = adjective(r.kinds);
        let adj = if adj.is_empty() {
            String::new()
        } else {
            format!("{adj} ")
        };
        let here = region(r.v, names);
        let detail = if r.single() {
            match r.v.event {
                Some(Event::T) => " (transmitted)".to_string(),
                Some(Event::R) => " (reflected)".to_string(),
                _ => String::new(),
            }
        } else {
            format!(" ({})", counted(r, false))
        };
        let text = format!("{prefix}{adj}light{from}{here}{detail}");
        // Without a light, a surface seen in a mirror is named, not explained.
        if !has_light && viewed && r.single() {
            return match receiver_text(r, names, true) {
                Some(t) => Light::Surface(t),
                None => Light::Surface("any surface".into()),
            };
        }
        return Light::Transport(text);
    }
    // The receiver: the last vertex, when it is a single non-specular one that says something
    // (or follows other vertices).
    let (receiver, chain) = match runs.split_last() {
        Some((r, rest))
            if r.single()
                && r.kinds != KindSet::of(Kind::S)
                && (!r.unconstrained() || !rest.is_empty()) =>
        {
            (Some(r), rest)
        }
        _ => (None, runs),
    };
    let kw = receiver.map_or("", |r| adjective(r.kinds));
    let kw = if kw.is_empty() {
        String::new()
    } else {
        format!("{kw} ")
    };
    if chain.is_empty() {
        let r = receiver.expect("a single named run is a receiver");
        if !has_light && viewed {
            return Light::Surface(receiver_text(r, names, true).unwrap_or_default());
        }
        let direct = if has_light { "direct " } else { "" };
        return Light::Transport(format!(
            "{direct}{kw}light{from}{}",
            landing(r, names, false, false)
        ));
    }
    let specular = chain.iter().all(|r| r.kinds == KindSet::of(Kind::S));
    if has_light
        && specular
        && let Some(r) = receiver
    {
        return Light::Transport(format!(
            "caustic{from} {}{}",
            segments(chain, names, true),
            landing(r, names, true, true)
        ));
    }
    let (min, max) = chain.iter().fold(
        (receiver.is_some() as u32, Some(receiver.is_some() as u32)),
        |(a, b), r| (a + r.min, b.zip(r.max).map(|(b, m)| b + m)),
    );
    let prefix = if !has_light {
        ""
    } else if (min, max) == (1, Some(1)) {
        "direct "
    } else if min >= 2 {
        "indirect "
    } else {
        ""
    };
    Light::Transport(format!(
        "{prefix}{kw}light{from} {}{}",
        segments(chain, names, false),
        receiver.map_or(String::new(), |r| landing(r, names, true, false))
    ))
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
        for (pattern, words) in [
            (
                "L_key_spot S^T_glass_bunny S^T_glass_bunny D_floor E",
                "caustic from Key Spot through Glass Bunny (2 refractions) onto diffuse Floor",
            ),
            // What selection ranks: a light-side prefix landing on any kind of surface.
            (
                "L_key_spot S^T_glass_bunny S^T_glass_bunny X_floor@P",
                "caustic from Key Spot through Glass Bunny (2 refractions) onto Floor in region P",
            ),
            (
                "L_key_spot S^T_glass_bunny+ X_floor",
                "caustic from Key Spot through Glass Bunny (1 or more refractions) onto Floor",
            ),
            // A mirror caustic bounces off the mirror.
            (
                "L S^R_mirror D_floor E",
                "caustic off Mirror onto diffuse Floor",
            ),
            (
                "L S+ D E",
                "caustic via 1 or more specular bounces onto a diffuse surface",
            ),
            (
                "L_key_spot D_floor E",
                "direct diffuse light from Key Spot on Floor",
            ),
            (
                "L_key_spot X_floor@P",
                "direct light from Key Spot on Floor in region P",
            ),
            ("L D E", "direct diffuse light"),
            ("L X E", "direct light"),
            ("L X+ E", "light (1 or more bounces)"),
            ("L X* E", "all light"),
            ("L D D+ E", "indirect diffuse light (2 or more bounces)"),
            (
                "L D_red_wall D_floor E",
                "indirect diffuse light via Red Wall onto Floor",
            ),
            ("L G D E", "indirect diffuse light via 1 glossy bounce"),
            (
                "L_!key_spot X+ E",
                "light from any light but Key Spot (1 or more bounces)",
            ),
            (
                "L [DG]^R{1,3} E",
                "diffuse or glossy light (1 to 3 reflections)",
            ),
            ("L E", "light seen directly"),
            ("L_key_spot E", "Key Spot seen directly"),
            ("L X* S^R_mirror E", "reflection in Mirror"),
            ("X@P S^R_mirror E", "reflection in Mirror of region P"),
            ("L_key_spot S^R_mirror E", "Key Spot seen in Mirror"),
            (
                "L_key_spot D_floor S^R_mirror E",
                "direct diffuse light from Key Spot on Floor, seen in Mirror",
            ),
        ] {
            assert_eq!(d(pattern), words, "{pattern}");
        }
        assert!(d("L (D|G)+ E").starts_with("paths matching"));
    }

    #[test]
    fn classes_that_select_different_paths_read_differently() {
        let patterns = [
            // Direct, indirect, both.
            "L X E",
            "L X+ E",
            "L X* E",
            "L X{2} E",
            "L D E",
            "L D^R E",
            "L D^T E",
            "L G E",
            "L D D E",
            "L D D+ E",
            "L D? D E",
            // Caustics: how many specular vertices, reflection or transmission.
            "L S D E",
            "L S S D E",
            "L S{3} D E",
            "L S{4} D E",
            "L S^R D E",
            "L S^R S^R D E",
            "L S^T D E",
            "L S+ D E",
            "L S+ X E",
            "L S+ G E",
            "L S^R_mirror D_floor E",
            "L S^T_mirror D_floor E",
            "L S_mirror D_floor E",
            "L S^R_mirror S^R_mirror D_floor E",
            "L_key_spot S^T_glass_bunny D_floor E",
            "L_key_spot S^T_glass_bunny S^T_glass_bunny D_floor E",
            "L_key_spot S^T_glass_bunny S^T_glass_bunny X_floor",
            "L_key_spot S^T_glass_bunny+ X_floor",
            // Receivers and lights.
            "L_key_spot D_floor E",
            "L_key_spot X_floor E",
            "L_key_spot G_floor E",
            "L_key_spot D^T_floor E",
            "L_!key_spot D_floor E",
            "L D_floor E",
            // Via, off, through.
            "L D_red_wall D_floor E",
            "L G_red_wall D_floor E",
            "L D_red_wall D_red_wall D_floor E",
            "L D_red_wall S^R_mirror D_floor E",
            // Seen in a mirror.
            "L E",
            "L_key_spot E",
            "L S^R_mirror E",
            "L_key_spot S^R_mirror E",
            "L S^T_mirror E",
            "X S^R_mirror E",
            "S^R_mirror E",
            "X@P S^R_mirror E",
            "X_floor S^R_mirror E",
        ];
        let mut seen = std::collections::HashMap::new();
        for p in patterns {
            let words = d(p);
            assert!(!words.starts_with("paths matching"), "{p}: {words}");
            if let Some(other) = seen.insert(words.clone(), p) {
                panic!("{other} and {p} both read \"{words}\"");
            }
        }
    }
}
