//! `pathspace render`: load, render with progress, write the image (also on Ctrl-C).

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use pathspace_render::{
    Estimator, Layers, MAX_LAYERS, PathSettings, PerspectiveCamera, RenderScene, Session,
    SessionSettings, write_image,
};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Arguments of `pathspace render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// Scene, size, seed, threads, parameters.
    #[command(flatten)]
    pub view: crate::view::ViewArgs,
    /// Samples per pixel (default: the scene's sampler); for light tracing, light paths per
    /// pixel; for SPPM, iterations. Each iteration adds one of them.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: Option<u32>,
    /// Longest path in segments, -1 = unlimited (default: the scene's integrator).
    #[arg(long, allow_hyphen_values = true, value_parser = clap::value_parser!(i32).range(-1..))]
    pub max_depth: Option<i32>,
    /// Estimator: `pt` path tracing, `lt` light tracing (then --spp counts light paths per pixel).
    #[arg(long, value_enum, default_value_t = Integrator::Pt)]
    pub integrator: Integrator,
    /// An extra EXR layer NAME.R/G/B holding the light of paths matching EXPR, in Heckbert
    /// notation, or in OSL syntax as NAME=lpe:EXPR (repeatable, up to 16).
    #[arg(long = "layer", value_parser = parse_param)]
    pub layers: Vec<(String, String)>,
    /// Iterations (default: --spp): samples per pixel for path tracing, batches of --photons
    /// light paths for light tracing, eye + photon passes for SPPM.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub iterations: Option<u32>,
    /// Light paths (light tracing) or photons (SPPM) per iteration (default: one per pixel).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub photons: Option<u64>,
    /// SPPM initial radius in world units (default: two pixel footprints).
    #[arg(long)]
    pub radius: Option<f32>,
    /// SPPM: estimate direct light by next-event estimation in the eye pass.
    #[arg(long)]
    pub nee: bool,
    /// An edit document (`*.edits.json`) to render with (SPPM applies light-side retargets).
    #[arg(long)]
    pub edits: Option<PathBuf>,
    /// Frame time in seconds at which the edits' keyframes are evaluated.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub time: f32,
    /// SPPM: memory for the path records of recent photon passes, in MiB (0 = none).
    #[arg(long, default_value_t = 256)]
    pub records_mib: u32,
    /// Rewrite this PNG with the current image at most once a second while rendering.
    #[arg(long)]
    pub preview: Option<PathBuf>,
    /// Stop after this many seconds of rendering and write the image so far (exit code 0).
    #[arg(long, value_parser = parse_seconds)]
    pub time_limit: Option<f64>,
    /// Output image: .exr (linear float RGB) or .png (sRGB).
    #[arg(short, long)]
    pub output: PathBuf,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Which estimator renders the image.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Path tracing with next-event estimation and MIS.
    Pt,
    /// Light tracing: paths from the lights, splatted to the camera.
    Lt,
    /// Stochastic progressive photon mapping.
    Sppm,
}

/// Compile `--layer` arguments against the scene's names.
fn compile_layers(
    args: &[(String, String)],
    scene: &pathspace_scene::Scene,
) -> Result<Option<Layers>> {
    if args.is_empty() {
        return Ok(None);
    }
    if args.len() > MAX_LAYERS {
        bail!("at most {MAX_LAYERS} layers, got {}", args.len());
    }
    let names = crate::expr::scene_names(scene);
    let mut patterns = vec![];
    let mut layer_names: Vec<String> = vec![];
    for (name, expr) in args {
        if !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            bail!("--layer {name}: layer names use letters, digits, '_' and '-'");
        }
        if layer_names.contains(name) || name == "R" || name == "G" || name == "B" {
            bail!("--layer {name}: the name is already taken");
        }
        let parsed = match expr.strip_prefix("lpe:") {
            Some(lpe) => pathspace_paths::parse_lpe(lpe, &names),
            None => pathspace_paths::parse(expr, &names),
        };
        patterns.push(parsed.map_err(|e| anyhow::anyhow!("--layer {name}={expr}: {e}"))?);
        layer_names.push(name.clone());
    }
    Ok(Some(
        Layers::new(layer_names, patterns).map_err(|e| anyhow::anyhow!("--layer: {e}"))?,
    ))
}

/// Parse a positive number of seconds.
fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!(
            "expected a positive number of seconds, found '{s}'"
        )),
    }
}

/// Parse `NAME=VALUE`.
pub fn parse_param(s: &str) -> Result<(String, String), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("expected NAME=VALUE, found '{s}'"))?;
    if k.is_empty() {
        return Err(format!("expected NAME=VALUE, found '{s}'"));
    }
    Ok((k.to_string(), v.to_string()))
}

/// Render as the arguments say.
pub fn run(a: RenderArgs) -> Result<()> {
    match a
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("exr" | "png") => {}
        _ => bail!(
            "{}: unsupported output format (expected a .exr or .png file name)",
            a.output.display()
        ),
    }
    if let Some(dir) = a.output.parent().filter(|d| !d.as_os_str().is_empty())
        && !dir.is_dir()
    {
        bail!("{}: the output folder does not exist", dir.display());
    }
    let scene = a.view.load()?;
    let film_settings = scene.settings.film;
    let (width, height) = a.view.size(&scene);
    let spp = a.spp.unwrap_or(scene.settings.spp);
    let max_depth = a.max_depth.unwrap_or(scene.settings.integrator.max_depth);
    let settings = PathSettings::from_mitsuba(max_depth, scene.settings.integrator.rr_depth);

    if a.radius.is_some_and(|r| r.is_nan() || r <= 0.0) {
        bail!("--radius must be positive");
    }
    if let Some(p) = &a.preview
        && !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        bail!(
            "{}: --preview writes PNG files (expected a .png file name)",
            p.display()
        );
    }
    let pool = a.view.pool()?;
    let t0 = Instant::now();
    let layers = compile_layers(&a.layers, &scene)?.map(Arc::new);
    let n_layers = layers.as_ref().map_or(0, |l| l.len());
    let rscene = Arc::new(pool.install(|| RenderScene::new(scene)));
    let build_s = t0.elapsed().as_secs_f64();
    let camera = PerspectiveCamera::new(&rscene.scene.camera, width, height, 0.0);
    let npix = width as u64 * height as u64;
    let estimator = match a.integrator {
        Integrator::Pt => Estimator::Path,
        Integrator::Lt => Estimator::Light,
        Integrator::Sppm => Estimator::Sppm,
    };
    let iterations = a.iterations.unwrap_or(spp);
    let settings = SessionSettings {
        path: settings,
        seed: a.view.seed,
        filter: film_settings.filter.into(),
        photons: a.photons.unwrap_or(npix),
        radius: a.radius,
        direct_nee: a.nee,
        records: (a.records_mib as usize) << 20,
        ..SessionSettings::new(estimator)
    };
    let edits = match &a.edits {
        None => None,
        Some(file) => {
            let objects: Vec<String> = rscene
                .scene
                .objects
                .iter()
                .map(|o| o.name.clone())
                .collect();
            let doc = pathspace_edit::EditDocument::load(file, &objects)?;
            let origin = |name: &str| {
                rscene
                    .scene
                    .find_object(name)
                    .and_then(|id| rscene.scene.object_center(id))
            };
            let frame =
                pathspace_edit::FrameEdits::compile(&doc, a.time, &origin).map_err(|mut e| {
                    e.file = Some(file.clone());
                    e
                })?;
            let moves = frame
                .edits
                .iter()
                .any(|(_, e)| !matches!(e, pathspace_edit::FrameEdit::Color(_)));
            if moves && estimator != Estimator::Sppm {
                bail!(
                    "--edits: retarget and proxy edits are rendered by --integrator sppm for now"
                );
            }
            let colors = frame
                .edits
                .iter()
                .filter(|(_, e)| matches!(e, pathspace_edit::FrameEdit::Color(_)))
                .count();
            if colors + n_layers > MAX_LAYERS {
                bail!(
                    "--edits: at most {MAX_LAYERS} layers and colour edits together, got {}",
                    colors + n_layers
                );
            }
            Some(Arc::new(frame))
        }
    };
    let mut session = Session::new(rscene, camera, layers.clone(), settings);
    if edits.is_some() {
        session
            .set_edits(edits)
            .map_err(|e| anyhow::anyhow!("--edits: {e}"))?;
    }

    let cancel = session.cancel_flag();
    // --time-limit: a watcher stops the render like Ctrl-C, but the run counts as complete.
    let interrupted = Arc::new(AtomicBool::new(false));
    if let Some(limit) = a.time_limit {
        let (c, i) = (cancel.clone(), interrupted.clone());
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_secs_f64(limit));
            if !c.load(Ordering::SeqCst) {
                i.store(false, Ordering::SeqCst);
                c.store(true, Ordering::SeqCst);
            }
        });
    }
    {
        let (c, i) = (cancel.clone(), interrupted.clone());
        let _ = ctrlc::set_handler(move || {
            i.store(true, Ordering::SeqCst);
            if c.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    }
    // Work per iteration, in the units the progress bar counts.
    let per_iteration = match estimator {
        Estimator::Path => npix,
        Estimator::Light | Estimator::Sppm => settings.photons,
    };
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(per_iteration * iterations as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {percent}% ({eta} left) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let t1 = Instant::now();
    let mut last_preview: Option<Instant> = None;
    while session.stats().iterations < iterations && !session.is_cancelled() {
        let base = session.stats().iterations as u64 * per_iteration;
        pool.install(|| session.iterate_with(&|d| bar.set_position(base + d.min(per_iteration))));
        let st = session.stats();
        bar.set_message(format!(
            "{} it, {:.0} ms/it",
            st.iterations,
            st.last_iteration.as_secs_f64() * 1e3
        ));
        if let Some(p) = &a.preview
            && last_preview.is_none_or(|t| t.elapsed().as_secs_f64() >= 1.0)
        {
            write_image(p, &session.image(), &[]).context("cannot write the preview")?;
            last_preview = Some(Instant::now());
        }
    }
    let render_s = t1.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let stats = session.stats();
    let cancelled = stats.iterations < iterations;
    let (image, named) = session.images();
    if !named.is_empty()
        && !a
            .output
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
    {
        tracing::warn!(
            "layers are written only to EXR files; {} gets the beauty pass",
            a.output.display()
        );
    }
    if let Some(p) = &a.preview {
        write_image(p, &image, &[]).context("cannot write the preview")?;
    }
    write_image(&a.output, &image, &named).with_context(|| "cannot write the image".to_string())?;
    let per_pixel = session.per_pixel();
    let unit = match estimator {
        Estimator::Path => "samples",
        Estimator::Light => "light paths",
        Estimator::Sppm => "photons",
    };
    let records = session.records().map_or(String::new(), |r| {
        format!(
            ", {} path records ({:.1} MiB, {:.1} bytes each)",
            r.len(),
            r.bytes() as f64 / (1 << 20) as f64,
            r.bytes_per_record()
        )
    });
    eprintln!(
        "{}: {}x{} at {:.1} {}{} in {:.2} s (scene setup {:.2} s), {:.3} M {unit}/s, {:.1} ms per iteration{}{}",
        a.output.display(),
        width,
        height,
        per_pixel,
        match estimator {
            Estimator::Path => "samples per pixel",
            Estimator::Light => "light paths per pixel",
            Estimator::Sppm => "iterations",
        },
        match (cancelled, interrupted.load(Ordering::SeqCst)) {
            (false, _) => "",
            (true, true) => " (interrupted)",
            (true, false) => " (time limit reached)",
        },
        render_s,
        build_s,
        stats.samples as f64 / render_s.max(1e-9) / 1e6,
        stats.mean_iteration().as_secs_f64() * 1e3,
        records,
        if stats.invalid > 0 {
            format!(", {} invalid samples dropped", stats.invalid)
        } else {
            String::new()
        }
    );
    if cancelled && interrupted.load(Ordering::SeqCst) {
        bail!(
            "interrupted; wrote the image rendered so far ({per_pixel:.1} per pixel or iterations)"
        );
    }
    Ok(())
}
