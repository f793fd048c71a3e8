//! The `pathspace` command line: a thin layer over the library crates.

mod bundles;
mod compare;
mod display;
mod edit;
mod expr;
mod frames;
mod info;
mod inspect;
mod merge;
mod output;
mod pipeline;
mod progress;
mod render;
mod view;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Physically based rendering with light transport you can inspect and edit in path space.
#[derive(Parser, Debug)]
#[command(name = "pathspace", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a scene to an EXR (linear) or PNG (sRGB) image.
    Render(render::RenderArgs),
    /// List a scene's objects, materials, lights and camera.
    Info(info::InfoArgs),
    /// Compare an EXR against a reference (relMSE, mean luminance).
    Compare(compare::CompareArgs),
    /// Parse a path expression: canonical form, description, automaton size, path test.
    Expr(expr::ExprArgs),
    /// Where does the light in a region come from? Rank its path classes.
    Inspect(inspect::InspectArgs),
    /// Split a frame list into farm chunks: print a chunk's frames, or the chunk count.
    Frames(frames::FramesArgs),
    /// Join `render --pixel-bounds` tiles into the full frame (bit for bit a full render).
    Merge(merge::MergeArgs),
    /// The interactive editor: a local web page with a progressive preview and the edit stack.
    Edit(edit::EditArgs),
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("PATHSPACE_LOG")
                .unwrap_or_else(|_| "warn".into()),
        )
        .with_writer(std::io::stderr)
        .with_target(false)
        .without_time()
        .init();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // One line: clap's first line names the argument and what was expected.
            let text = e.render().to_string();
            eprintln!("{}", text.lines().next().unwrap_or("error: bad arguments"));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Render(a) => render::run(a),
        Command::Info(a) => info::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Expr(a) => expr::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Edit(a) => edit::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Frames(a) => frames::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!(
                "error: {}",
                e.chain()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(": ")
            );
            ExitCode::FAILURE
        }
    }
}
