//! `pathspace expr`: parse a path expression, print its canonical form, description and
//! automaton size, and optionally test a concrete path against it.

use anyhow::{Result, bail};
use pathspace_paths::ast::{KindSet, Node};
use pathspace_paths::{
    Direction, Event, FilterSet, Kind, NO_OBJECT, Names, Status, Token, describe, parse, parse_lpe,
    print,
};
use std::path::PathBuf;

/// Which syntax an expression is written in.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Syntax {
    /// Extended Heckbert notation, light → eye (`L S+ D E`).
    Heckbert,
    /// OSL light path expressions, eye → light (`C D S+ L`).
    Lpe,
}

/// Arguments of `pathspace expr`.
#[derive(clap::Args, Debug)]
pub struct ExprArgs {
    /// The expression.
    pub expr: String,
    /// Its syntax.
    #[arg(long, value_enum, default_value_t = Syntax::Heckbert)]
    pub syntax: Syntax,
    /// Resolve object names against this scene (Mitsuba 3 XML); without it any name is accepted.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Test a concrete path, light first, in Heckbert notation: 'L_3 D^R_1 E' (`@R` marks a
    /// vertex inside region R).
    #[arg(long)]
    pub path: Option<String>,
    /// Print one JSON object: canonical, description, states, and matches (with --path).
    #[arg(long)]
    pub json: bool,
}

fn names_for(scene: &Option<PathBuf>) -> Result<Names> {
    let Some(path) = scene else {
        return Ok(Names::permissive());
    };
    // Emissive surfaces and environment lights for OSL's `O` and `B`; any region name.
    let scene = pathspace_scene::io::load_scene(path, &[], &Default::default())?.scene;
    Ok(pathspace_scene::scene_names(&scene, &[]))
}

/// A concrete path: tokens and, per vertex, the regions it lies in.
fn concrete_path(text: &str, names: &Names) -> Result<Vec<(Token, Option<u32>)>> {
    let p = parse(text, names).map_err(|e| anyhow::anyhow!("--path: {e}"))?;
    let items = match p.root {
        Node::Seq(v) => v,
        n @ Node::Vertex(_) => vec![n],
        _ => bail!("--path must be a sequence of vertices like 'L_3 D^R_1 E'"),
    };
    items
        .into_iter()
        .map(|n| {
            let Node::Vertex(v) = n else { bail!("--path must be a sequence of plain vertices, without repetition or alternatives") };
            let kind = Kind::ALL.into_iter().find(|k| v.kinds == KindSet::of(*k));
            let Some(kind) = kind else { bail!("--path vertices need one kind (L, E, D, G or S), not X or a class") };
            let object = match &v.object {
                None => NO_OBJECT,
                Some(o) if !o.negated && o.ids.len() == 1 => o.ids[0],
                Some(_) => bail!("--path vertices name one object (no '!')"),
            };
            let event = v.event.unwrap_or(if matches!(kind, Kind::L | Kind::E) { Event::None } else { Event::R });
            Ok((Token::new(kind, event, object), v.region))
        })
        .collect()
}

fn json_string(s: &str) -> String {
    serde_json::Value::String(s.to_string()).to_string()
}

/// Print the analysis.
pub fn run(a: ExprArgs) -> Result<()> {
    let names = names_for(&a.scene)?;
    let pattern = match a.syntax {
        Syntax::Heckbert => parse(&a.expr, &names),
        Syntax::Lpe => parse_lpe(&a.expr, &names),
    }?;
    let set = FilterSet::compile(std::slice::from_ref(&pattern))?;
    let canonical = print(&pattern, &names);
    let description = describe(&pattern, &names);
    let matches = match &a.path {
        None => None,
        Some(text) => {
            let path = concrete_path(text, &names)?;
            let s = path
                .iter()
                .fold(set.start(Direction::FromLight), |s, (t, region)| {
                    set.step_with(Direction::FromLight, s, *t, |r| Some(r) == *region)
                });
            Some(set.status(Direction::FromLight, s, 0) == Status::Matched)
        }
    };
    if a.json {
        let mut out = format!(
            "{{\"canonical\": {}, \"description\": {}, \"states\": {}",
            json_string(&canonical),
            json_string(&description),
            set.state_count()
        );
        if let Some(m) = matches {
            out += &format!(", \"matches\": {m}");
        }
        println!("{out}}}");
    } else {
        println!("canonical:   {canonical}");
        println!("description: {description}");
        println!(
            "states:      {} (light-side and eye-side automata)",
            set.state_count()
        );
        if let Some(m) = matches {
            println!("matches:     {}", if m { "yes" } else { "no" });
        }
    }
    Ok(())
}
