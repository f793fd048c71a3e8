//! `pathspace inspect`: where does the light in a region come from? Runs SPPM with path
//! records (or traces importons), bins what lands in the region by path class, ranks the
//! classes, and prints them (text or JSON), optionally with a highlight image of one class.

use anyhow::{Context, Result, bail};
use pathspace_render::{PathSettings, PerspectiveCamera, RenderScene, write_image};
use pathspace_select::{
    BundleOptions, Entry, Grouping, InspectOptions, Inspection, RankOptions, Ranking, Selector,
    Side, highlight, inspect, parse_region, rank, selected_paths,
};
use serde_json::json;
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `pathspace inspect`.
#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// Scene, size, seed, threads, parameters.
    #[command(flatten)]
    pub view: crate::view::ViewArgs,
    /// The region: `sphere:X,Y,Z,R`, `box:CX,CY,CZ,HX,HY,HZ[,RXdeg,RYdeg,RZdeg]` or
    /// `stroke:U1,V1,U2,V2,...;RADIUS[;WxH]` (pixel coordinates of a W × H picture, the render's
    /// size by default; RADIUS in pixels, or world units with a `w` suffix).
    #[arg(long, required_unless_present = "objects", conflicts_with = "objects")]
    pub region: Option<String>,
    /// Objects in the order light meets them (names or ids, comma-separated): ranks the classes
    /// that visit them in that order, without a region.
    #[arg(long, value_delimiter = ',')]
    pub objects: Option<Vec<String>>,
    /// Bin photons (light sub-paths) or importons (eye sub-paths).
    #[arg(long, value_enum, default_value_t = SideArg::Light)]
    pub side: SideArg,
    /// Rank by flux, or by flux in the region over flux in the enlarged region.
    #[arg(long, value_enum, default_value_t = RankArg::Contribution)]
    pub rank: RankArg,
    /// How finely classes are told apart.
    #[arg(long, value_enum, default_value_t = GroupArg::Exact)]
    pub group: GroupArg,
    /// Entries to print.
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    /// SPPM iterations (or importon passes).
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..))]
    pub iterations: u32,
    /// Photons per iteration (default: one per pixel).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub photons: Option<u64>,
    /// Enlargement of the region for discrimination ranking.
    #[arg(long, default_value_t = 1.5)]
    pub enlarge: f32,
    /// Fewest photons for a class to be ranked as reliable.
    #[arg(long, default_value_t = 16)]
    pub min_photons: u64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write a highlight image of the entry ranked N (from 1) to -o.
    #[arg(long, requires = "output", value_parser = clap::value_parser!(u32).range(1..))]
    pub highlight: Option<u32>,
    /// Highlight image (.png or .exr).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Bundled light paths of the classes printed (--top) (paper §4.3): drawn over the
    /// rendered image (.png, .exr) or exported as curves (.json).
    #[arg(long)]
    pub bundles: Option<PathBuf>,
    /// Path segments drawn in the bundles (sampled in proportion to flux).
    #[arg(long, default_value_t = 2000, requires = "bundles")]
    pub bundle_count: usize,
    /// Pull of bundled curves towards their bundle's axis, 0 (straight) to 1.
    #[arg(long, default_value_t = 0.6, requires = "bundles")]
    pub contraction: f32,
    /// Bundle segments that differ only in interaction type (contract across types).
    #[arg(long, requires = "bundles")]
    pub across_types: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Which sub-paths are binned.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SideArg {
    /// Photons.
    Light,
    /// Importons.
    Eye,
}

/// Ranking order.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum RankArg {
    /// By flux.
    Contribution,
    /// By flux ratio to the enlarged region.
    Discrimination,
}

/// Class granularity.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum GroupArg {
    /// Every token sequence.
    Exact,
    /// Runs of the same token collapsed (each step one or more vertices).
    Runs,
    /// Objects only.
    Objects,
    /// Kinds and events only.
    Kinds,
}

fn entry_json(i: usize, e: &Entry) -> serde_json::Value {
    json!({
        "rank": i + 1,
        "expression": e.expression,
        "description": e.description,
        "flux": e.flux,
        "flux_rgb": e.flux_rgb.to_array(),
        "std_error": e.std_error,
        "share": e.share,
        "photons": e.photons,
        "reliable": e.reliable,
        "discrimination": e.discrimination,
        "discrimination_score": e.discrimination_score,
        "centroid": e.centroid.to_array(),
    })
}

/// Run the inspection.
pub fn run(a: InspectArgs) -> Result<()> {
    if let Some(o) = &a.output {
        let ext = o
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("png" | "exr")) {
            bail!(
                "{}: the highlight image must be a .png or .exr file",
                o.display()
            );
        }
    }
    if let Some(b) = &a.bundles {
        crate::bundles::check_output(b)?;
    }
    if !(0.0..=1.0).contains(&a.contraction) {
        bail!("--contraction must be a number from 0 to 1");
    }
    if !(a.enlarge > 1.0 && a.enlarge.is_finite()) {
        bail!("--enlarge must be a number above 1");
    }
    let scene = a.view.load()?;
    let names = pathspace_scene::scene_names(&scene, &["P"]);
    let objects: Option<Vec<u32>> = a
        .objects
        .as_ref()
        .map(|list| {
            list.iter()
                .map(|n| {
                    let n = n.trim();
                    scene
                        .objects
                        .iter()
                        .find(|o| o.name == n || o.id.0.to_string() == n)
                        .map(|o| o.id.0)
                        .with_context(|| {
                            format!(
                                "--objects: unknown object '{n}' (the scene has: {})",
                                scene
                                    .objects
                                    .iter()
                                    .map(|o| o.name.as_str())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            )
                        })
                })
                .collect::<Result<Vec<u32>>>()
        })
        .transpose()?;
    let (width, height) = a.view.size(&scene);
    crate::view::check_memory(pathspace_render::Estimator::Sppm, (width, height), 0)?;
    let path = PathSettings::from_mitsuba(
        scene.settings.integrator.max_depth,
        scene.settings.integrator.rr_depth,
    );
    let pool = a.view.pool()?;
    let rscene = Arc::new(pool.install(|| RenderScene::new(scene)));
    let camera = PerspectiveCamera::new(&rscene.scene.camera, width, height, 0.0);
    let selector = match (&a.region, objects) {
        (Some(spec), _) => Selector::region(
            parse_region(spec, &rscene, &camera).map_err(|e| anyhow::anyhow!("--region {e}"))?,
            a.enlarge,
        ),
        (None, Some(objects)) => Selector::Objects(objects),
        (None, None) => bail!("give --region or --objects"),
    };
    let side = match a.side {
        SideArg::Light => Side::Light,
        SideArg::Eye => Side::Eye,
    };
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(a.iterations as u64)
    };
    let traced = InspectOptions {
        side,
        iterations: a.iterations,
        photons: a.photons.unwrap_or(0),
        seed: a.view.seed,
        path,
        render: a.highlight.is_some() || a.bundles.is_some(),
    };
    let inspection = pool.install(|| {
        inspect(&rscene, &camera, selector, &traced, &|it| {
            bar.set_position(it as u64)
        })
    });
    bar.finish_and_clear();
    inspection
        .check_selected(a.objects.as_deref())
        .map_err(anyhow::Error::msg)?;
    let Inspection {
        histogram,
        session,
        importons,
    } = inspection;
    let options = RankOptions {
        ranking: match a.rank {
            RankArg::Contribution => Ranking::Contribution,
            RankArg::Discrimination => Ranking::Discrimination,
        },
        grouping: match a.group {
            GroupArg::Exact => Grouping::Exact,
            GroupArg::Runs => Grouping::Runs,
            GroupArg::Objects => Grouping::Objects,
            GroupArg::Kinds => Grouping::Kinds,
        },
        min_photons: a.min_photons,
    };
    let entries = rank(&histogram, &options, &names, Some(0));
    let shown = &entries[..entries.len().min(a.top)];
    if a.json {
        let doc = json!({
            "scene": a.view.scene.display().to_string(),
            "side": if side == Side::Light { "light" } else { "eye" },
            "ranking": if options.ranking == Ranking::Contribution { "contribution" } else { "discrimination" },
            "region": a.region,
            "objects": a.objects,
            "iterations": a.iterations,
            "emitted": histogram.emitted(),
            "photons": histogram.photons(),
            "flux": pathspace_math::luminance(histogram.flux()),
            "classes": entries.len(),
            "entries": shown.iter().enumerate().map(|(i, e)| entry_json(i, e)).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        for e in shown {
            println!(
                "{}\t# {}; flux {:.4e} ({:.1}%), {} {}{}{}",
                e.expression,
                e.description,
                e.flux,
                100.0 * e.share,
                e.photons,
                if side == Side::Light {
                    "photons"
                } else {
                    "importons"
                },
                match (options.ranking, e.discrimination) {
                    // The sort key: the ratio shrunk by its uncertainty.
                    (Ranking::Discrimination, Some(d)) => format!(
                        ", discrimination score {:.3} (ratio {d:.3})",
                        e.discrimination_score
                    ),
                    (_, Some(d)) => format!(", discrimination {d:.3}"),
                    _ => String::new(),
                },
                if e.reliable { "" } else { ", unreliable" }
            );
        }
    }
    if let (Some(n), Some(out)) = (a.highlight, &a.output) {
        let Some(e) = entries.get(n as usize - 1) else {
            bail!("--highlight {n}: only {} classes were found", entries.len());
        };
        let beauty = session.image();
        let img = match side {
            Side::Light => {
                let records = session.records().expect("records were kept");
                highlight(
                    &rscene,
                    &camera,
                    &beauty,
                    &histogram,
                    records.iter(),
                    &e.class,
                    options.grouping,
                )
            }
            Side::Eye => highlight(
                &rscene,
                &camera,
                &beauty,
                &histogram,
                importons.iter().flat_map(|b| b.iter()),
                &e.class,
                options.grouping,
            ),
        };
        write_image(out, &img, &[]).context("cannot write the highlight image")?;
        eprintln!("{}: where '{}' lands", out.display(), e.expression);
    }
    if let Some(path) = &a.bundles {
        let bundle_options = BundleOptions {
            count: a.bundle_count,
            contraction: a.contraction,
            across_types: a.across_types,
            seed: a.view.seed,
            ..BundleOptions::default()
        };
        let classes: Vec<_> = shown.iter().map(|e| e.class.clone()).collect();
        let paths = match side {
            Side::Light => {
                let records = session.records().expect("records were kept");
                selected_paths(&histogram, records.iter(), &classes, options.grouping)
            }
            Side::Eye => selected_paths(
                &histogram,
                importons.iter().flat_map(|b| b.iter()),
                &classes,
                options.grouping,
            ),
        };
        // The paths of the classes shown (--top): what the ranking lets one pick.
        let paths: Vec<_> = paths.into_iter().filter(|p| p.class.is_some()).collect();
        let bundles = pathspace_select::bundle(&paths, &bundle_options);
        crate::bundles::write(
            path,
            &rscene,
            &camera,
            &session.image(),
            &bundles,
            &paths,
            shown,
        )?;
        eprintln!(
            "{}: {} curves in {} bundles from {} segments",
            path.display(),
            bundles.curves.len(),
            bundles.bundles.len(),
            bundles.segments.len()
        );
    }
    Ok(())
}
