//! `pathspace inspect`: where does the light in a region come from? Runs SPPM with path
//! records (or traces importons), bins what lands in the region by path class, ranks the
//! classes, and prints them (text or JSON), optionally with a highlight image of one class.

use anyhow::{Context, Result, bail};
use pathspace_math::{Vec2, Vec3};
use pathspace_render::{
    Estimator, PathSettings, PerspectiveCamera, RenderScene, Session, SessionSettings, write_image,
};
use pathspace_select::{
    BundleOptions, Entry, Grouping, Histogram, RankOptions, Ranking, Region, Selector, Side,
    StrokeRadius, highlight, rank, selected_paths, stroke_region, trace_importons,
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

fn numbers(s: &str, what: &str) -> Result<Vec<f32>> {
    s.split(',')
        .map(|v| {
            v.trim()
                .parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .with_context(|| format!("{what}: expected a number, found '{}'", v.trim()))
        })
        .collect()
}

/// Parse a region spec; strokes are traced into the scene.
fn parse_region(spec: &str, scene: &RenderScene, camera: &PerspectiveCamera) -> Result<Region> {
    let (kind, rest) = spec
        .split_once(':')
        .with_context(|| format!("--region '{spec}': expected sphere:…, box:… or stroke:…"))?;
    match kind {
        "sphere" => {
            let v = numbers(rest, "--region sphere")?;
            let [x, y, z, r] = v[..] else {
                bail!("--region sphere:X,Y,Z,R takes 4 numbers, found {}", v.len());
            };
            if r <= 0.0 {
                bail!("--region sphere: the radius must be positive");
            }
            Ok(Region::Sphere {
                center: Vec3::new(x, y, z),
                radius: r,
            })
        }
        "box" => {
            let v = numbers(rest, "--region box")?;
            if v.len() != 6 && v.len() != 9 {
                bail!(
                    "--region box:CX,CY,CZ,HX,HY,HZ[,RX,RY,RZ] takes 6 or 9 numbers, found {}",
                    v.len()
                );
            }
            let rot = if v.len() == 9 {
                Vec3::new(v[6], v[7], v[8])
            } else {
                Vec3::ZERO
            };
            if v[3] <= 0.0 || v[4] <= 0.0 || v[5] <= 0.0 {
                bail!("--region box: half extents must be positive");
            }
            Ok(Region::oriented_box(
                Vec3::new(v[0], v[1], v[2]),
                Vec3::new(v[3], v[4], v[5]),
                rot,
            ))
        }
        "stroke" => {
            let (pts, radius) = rest.split_once(';').with_context(|| {
                "--region stroke:U1,V1,U2,V2,...;RADIUS[;WxH] needs ';' and a radius".to_string()
            })?;
            // The picture the stroke was drawn on: its pixel coordinates are scaled to the
            // render's size, so the stroke selects the same geometry at any --width/--height.
            let (radius, scale) = match radius.split_once(';') {
                None => (radius, Vec2::ONE),
                Some((r, size)) => {
                    let (w, h) = size
                        .trim()
                        .split_once('x')
                        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
                        .filter(|&(w, h)| w > 0 && h > 0)
                        .with_context(|| {
                            format!("--region stroke: expected the picture's size as WxH (e.g. 640x480), found '{size}'")
                        })?;
                    let sx = camera.width() as f32 / w as f32;
                    let sy = camera.height() as f32 / h as f32;
                    if (sx - sy).abs() > 1e-3 * sx.max(sy) {
                        bail!(
                            "--region stroke: the picture ({w}x{h}) and the render ({}x{}) have different aspect ratios",
                            camera.width(),
                            camera.height()
                        );
                    }
                    (r, Vec2::new(sx, sy))
                }
            };
            let v = numbers(pts, "--region stroke")?;
            if v.is_empty() || v.len() % 2 != 0 {
                bail!(
                    "--region stroke: expected pixel coordinate pairs U,V, found {} numbers",
                    v.len()
                );
            }
            let radius = match radius.trim().strip_suffix('w') {
                Some(w) => StrokeRadius::World(numbers(w, "--region stroke radius")?[0]),
                None => {
                    StrokeRadius::Pixels(numbers(radius, "--region stroke radius")?[0] * scale.x)
                }
            };
            if matches!(radius, StrokeRadius::World(r) | StrokeRadius::Pixels(r) if r <= 0.0) {
                bail!("--region stroke: the radius must be positive");
            }
            let points: Vec<Vec2> = v.chunks(2).map(|c| Vec2::new(c[0], c[1]) * scale).collect();
            stroke_region(scene, camera, &points, radius).with_context(|| {
                format!(
                    "--region stroke: no eye ray along the stroke hits the scene (image is {}x{} pixels)",
                    camera.width(),
                    camera.height()
                )
            })
        }
        other => bail!("--region '{other}:…': expected sphere, box or stroke"),
    }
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
        (Some(spec), _) => Selector::region(parse_region(spec, &rscene, &camera)?, a.enlarge),
        (None, Some(objects)) => Selector::Objects(objects),
        (None, None) => bail!("give --region or --objects"),
    };
    let side = match a.side {
        SideArg::Light => Side::Light,
        SideArg::Eye => Side::Eye,
    };
    let mut histogram = Histogram::new(side, selector);
    let mut importons = vec![];
    // SPPM gives the photons (with records) and the beauty image for highlights.
    let need_session = side == Side::Light || a.highlight.is_some() || a.bundles.is_some();
    let settings = SessionSettings {
        path,
        seed: a.view.seed,
        photons: a.photons.unwrap_or(0),
        records: if side == Side::Light { 256 << 20 } else { 0 },
        ..SessionSettings::new(Estimator::Sppm)
    };
    let mut session = Session::new(rscene.clone(), camera.clone(), None, settings);
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(a.iterations as u64)
    };
    for it in 0..a.iterations {
        bar.set_position(it as u64);
        if need_session {
            pool.install(|| session.iterate());
        }
        match side {
            Side::Light => {
                let records = session.records().into_iter().flat_map(|r| r.blocks());
                pool.install(|| histogram.add_blocks(records.filter(|b| b.iteration == it)));
            }
            Side::Eye => {
                let block =
                    pool.install(|| trace_importons(&rscene, &camera, 1, 8, a.view.seed, it));
                histogram.add_block(&block);
                if a.highlight.is_some() || a.bundles.is_some() {
                    importons.push(block);
                }
            }
        }
    }
    bar.finish_and_clear();
    if histogram.photons() == 0 {
        let what = if side == Side::Light {
            "photon"
        } else {
            "importon"
        };
        match &a.objects {
            Some(objects) => bail!(
                "nothing visits {} in that order: no {what} of {} traced does; list the objects \
                 in the order {} meets them, or run more --iterations",
                objects.join(", "),
                histogram.emitted(),
                if side == Side::Light {
                    "light"
                } else {
                    "the eye"
                },
            ),
            None => bail!(
                "nothing lands in the selection: no {what} of {} traced reaches it; enlarge the \
                 region, move it onto lit geometry, or run more --iterations",
                histogram.emitted()
            ),
        }
    }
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
