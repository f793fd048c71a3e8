//! `pathspace render`: load, render with progress, write the image (also on Ctrl-C).

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use pathspace_edit::FrameEdits;
use pathspace_render::{
    Estimator, PathSettings, PerspectiveCamera, RenderScene, Session, SessionSettings, write_image,
};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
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
    #[arg(long, allow_hyphen_values = true, value_parser = parse_max_depth)]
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
    /// SPPM initial radius in world units (default: two pixel footprints; from 1e-6 to 1
    /// times the scene's bounding box diagonal).
    #[arg(long, value_parser = parse_radius)]
    pub radius: Option<f32>,
    /// SPPM: estimate direct light by next-event estimation in the eye pass.
    #[arg(long)]
    pub nee: bool,
    /// An edit document (`*.edits.json`) to render with.
    #[arg(long)]
    pub edits: Option<PathBuf>,
    /// Frame time in seconds at which the edits' keyframes are evaluated.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_time, conflicts_with_all = ["frame", "frames"])]
    pub time: f32,
    /// Render frame N of the sequence: time N / --fps, and frame N's own seed stream.
    #[arg(long, conflicts_with = "frames", requires = "edits")]
    pub frame: Option<u32>,
    /// Render frames A through B (inclusive) to the output name, whose run of '#' becomes
    /// the zero-padded frame number (e.g. -o out_####.exr).
    #[arg(long, value_parser = parse_frames, requires = "edits")]
    pub frames: Option<(u32, u32)>,
    /// Frames per second of --frame and --frames.
    #[arg(long, default_value_t = 24.0, value_parser = parse_fps)]
    pub fps: f64,
    /// Path tracing with proxy edits: shadow rays trace the representation their path owns
    /// (`owned`, lower variance) or pick one at random like every other ray (`random`).
    #[arg(long, value_enum, default_value_t = ProxyShadows::Owned)]
    pub proxy_shadows: ProxyShadows,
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

/// How shadow rays meet proxies.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProxyShadows {
    /// Trace the representation the path owns.
    Owned,
    /// Pick one uniformly, weighted by N + 1.
    Random,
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
    /// Bidirectional path tracing (renders caustics of small and point lights).
    Bdpt,
}

/// Longest `--time-limit`, in seconds (about 31 years).
const MAX_TIME_LIMIT: f64 = 1e9;

/// Parse a positive number of seconds, at most [`MAX_TIME_LIMIT`].
fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= MAX_TIME_LIMIT => Ok(v),
        _ => Err(format!(
            "expected a positive number of seconds up to {MAX_TIME_LIMIT:e}, found '{s}'"
        )),
    }
}

/// Parse `--max-depth`: -1 (unlimited) or a positive number of segments.
fn parse_max_depth(s: &str) -> Result<i32, String> {
    match s.parse::<i32>() {
        Ok(v) if v == -1 || v > 0 => Ok(v),
        _ => Err(format!(
            "expected -1 (unlimited) or a positive number of segments, found '{s}'"
        )),
    }
}

/// Parse `--radius`: a positive finite length (the scene decides the range later).
fn parse_radius(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a positive finite length, found '{s}'")),
    }
}

/// Refuse outputs that would overwrite an input (the scene, its meshes and textures, the edit
/// document) or that cannot be written: each output folder must exist and take a new file.
fn check_outputs(outputs: &[&std::path::Path], inputs: &[PathBuf]) -> Result<()> {
    let inputs: Vec<PathBuf> = inputs
        .iter()
        .filter_map(|p| p.canonicalize().ok())
        .collect();
    for out in outputs {
        if let Ok(c) = out.canonicalize()
            && inputs.contains(&c)
        {
            bail!(
                "{}: the output is an input of this render (it would be overwritten)",
                out.display()
            );
        }
        let dir = match out.parent().filter(|d| !d.as_os_str().is_empty()) {
            Some(d) => d,
            None => std::path::Path::new("."),
        };
        if !dir.is_dir() {
            bail!("{}: the output folder does not exist", dir.display());
        }
        // Write a probe beside the output now rather than find out after rendering.
        let probe = dir.join(format!(".pathspace-probe.{}.tmp", std::process::id()));
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&probe)
            .and_then(|_| std::fs::remove_file(&probe))
            .with_context(|| format!("{}: the output folder is not writable", dir.display()))?;
    }
    Ok(())
}

/// Parse a frame range `A..B` (inclusive).
fn parse_frames(s: &str) -> Result<(u32, u32), String> {
    let err = || format!("expected a frame range A..B (inclusive), found '{s}'");
    let (a, b) = s.split_once("..").ok_or_else(err)?;
    let (a, b): (u32, u32) = (a.parse().map_err(|_| err())?, b.parse().map_err(|_| err())?);
    if a > b {
        return Err(format!(
            "the frame range {s} is empty (A must not exceed B)"
        ));
    }
    Ok((a, b))
}

/// Parse frames per second.
fn parse_time(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("expected a finite time in seconds, found '{s}'")),
    }
}

fn parse_fps(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a positive frame rate, found '{s}'")),
    }
}

/// The output name of `frame`: the last run of '#' in `pattern` replaced by the frame number,
/// zero-padded to the run's length.
fn frame_path(pattern: &std::path::Path, frame: u32) -> Option<PathBuf> {
    let name = pattern.file_name()?.to_str()?;
    let end = name.rfind('#')? + 1;
    let start = name[..end].trim_end_matches('#').len();
    let numbered = format!(
        "{}{:0width$}{}",
        &name[..start],
        frame,
        &name[end..],
        width = end - start
    );
    Some(pattern.with_file_name(numbered))
}

/// Seed of frame `n`'s random streams: every frame gets its own, and the same one whichever
/// frames are rendered together (SplitMix64 of seed and frame).
fn frame_seed(seed: u64, n: u32) -> u64 {
    let mut z = seed ^ (n as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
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
    let frames = frames(&a)?;
    let mut inputs = scene.files.clone();
    inputs.extend(a.edits.clone());
    let mut outputs: Vec<&std::path::Path> = frames.iter().map(|f| f.output.as_path()).collect();
    outputs.extend(a.preview.as_deref());
    check_outputs(&outputs, &inputs)?;
    if let Some(p) = &a.preview
        && frames.iter().any(|f| f.output == *p)
    {
        bail!("{}: --preview and -o name the same file", p.display());
    }
    let (width, height) = a.view.size(&scene);
    let spp = a.spp.unwrap_or(scene.settings.spp);
    let max_depth = a.max_depth.unwrap_or(scene.settings.integrator.max_depth);
    let settings = PathSettings::from_mitsuba(max_depth, scene.settings.integrator.rr_depth);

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
    let layers = pathspace_render::compile_layers(&a.layers, &scene)
        .map_err(|e| anyhow::anyhow!("--layer {e}"))?
        .map(Arc::new);
    let n_layers = layers.as_ref().map_or(0, |l| l.len());
    let estimator = match a.integrator {
        Integrator::Pt => Estimator::Path,
        Integrator::Lt => Estimator::Light,
        Integrator::Sppm => Estimator::Sppm,
        Integrator::Bdpt => Estimator::Bdpt,
    };
    crate::view::check_memory(estimator, (width, height), n_layers)?;
    let rscene = Arc::new(pool.install(|| RenderScene::new(scene)));
    if let Some(r) = a.radius {
        let (lo, hi) = pathspace_render::sppm_radius_range(&rscene);
        if !(lo..=hi).contains(&r) {
            bail!(
                "--radius {r:e} is outside {lo:e} to {hi:e} for this scene (1e-6 to 1 times its bounding box diagonal)"
            );
        }
    }
    let build_s = t0.elapsed().as_secs_f64();
    let camera = PerspectiveCamera::new(&rscene.scene.camera, width, height, 0.0);
    let npix = width as u64 * height as u64;
    let iterations = a.iterations.unwrap_or(spp);
    let settings = SessionSettings {
        path: settings,
        seed: a.view.seed,
        photons: a.photons.unwrap_or(npix),
        radius: a.radius,
        direct_nee: a.nee,
        records: (a.records_mib as usize) << 20,
        random_proxy_shadows: a.proxy_shadows == ProxyShadows::Random,
        ..SessionSettings::for_scene(&rscene.scene.settings, estimator)
    };
    let doc = (a.edits.as_deref())
        .map(|file| pathspace_render::load_edits(&rscene.scene, file))
        .transpose()?;
    let compile = |time: f32| -> Result<Option<Arc<FrameEdits>>> {
        let (Some(doc), Some(file)) = (&doc, &a.edits) else {
            return Ok(None);
        };
        let frame = pathspace_render::compile_edits(&rscene, doc, time).map_err(|mut e| {
            e.file = Some(file.clone());
            e
        })?;
        pathspace_render::check_edits(&frame, estimator, n_layers)
            .map_err(|e| anyhow::anyhow!("--edits: {e}"))?;
        Ok(Some(Arc::new(frame)))
    };
    // Every frame's edits compile before anything renders.
    let mut edits = Vec::with_capacity(frames.len());
    let mut warnings = std::collections::BTreeSet::new();
    for f in &frames {
        let e = compile(f.time)?;
        if let Some(e) = &e {
            warnings.extend(pathspace_render::coverage::unreachable_edits(
                &rscene, e, estimator,
            ));
        }
        edits.push(e);
    }
    for w in warnings {
        eprintln!("warning: {w}");
    }
    let mut session = Session::new(
        rscene,
        camera,
        layers.clone(),
        SessionSettings {
            seed: frames[0].seed,
            ..settings
        },
    );

    let cancel = session.cancel_flag();
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let (c, i) = (cancel.clone(), interrupted.clone());
        // SIGINT, SIGTERM and SIGHUP (ctrlc's `termination` feature) stop the render; the
        // image so far is then written (atomically) and the process exits. A later signal
        // changes nothing: exiting from here could leave a half-written temporary file, and
        // the write that follows a cancel takes well under a second.
        let _ = ctrlc::set_handler(move || {
            if i.swap(true, Ordering::SeqCst) {
                eprintln!("\nstopping: writing the image rendered so far");
            }
            c.store(true, Ordering::SeqCst);
        });
    }
    // --time-limit: a watcher stops the frame like Ctrl-C, but the frame counts as complete.
    let current = Arc::new(AtomicU64::new(0));
    for (k, (frame, edits)) in frames.iter().zip(edits).enumerate() {
        session.set_settings(SessionSettings {
            seed: frame.seed,
            ..settings
        });
        if edits.is_some() || a.edits.is_some() {
            session
                .set_edits(edits)
                .map_err(|e| anyhow::anyhow!("--edits: {e}"))?;
        }
        current.store(k as u64, Ordering::SeqCst);
        if let Some(limit) = a.time_limit {
            let (c, now) = (cancel.clone(), current.clone());
            std::thread::spawn(move || {
                std::thread::sleep(std::time::Duration::from_secs_f64(limit));
                if now.load(Ordering::SeqCst) == k as u64 {
                    c.store(true, Ordering::SeqCst);
                }
            });
        }
        let label = frame.number.map(|n| format!("frame {n}: "));
        render_frame(
            &a,
            &mut session,
            &pool,
            frame,
            label.as_deref().unwrap_or(""),
            iterations,
            build_s,
            &interrupted,
        )?;
        current.store(u64::MAX, Ordering::SeqCst);
        if interrupted.load(Ordering::SeqCst) {
            bail!(
                "interrupted; wrote the image rendered so far ({:.1} per pixel or iterations)",
                session.per_pixel()
            );
        }
        session.resume();
    }
    Ok(())
}

/// One image of a render: its number in the sequence, edit time, seed and output file.
struct Frame {
    number: Option<u32>,
    time: f32,
    seed: u64,
    output: PathBuf,
}

/// The frames the arguments ask for.
fn frames(a: &RenderArgs) -> Result<Vec<Frame>> {
    let one = |n: u32, output: PathBuf| Frame {
        number: Some(n),
        time: (n as f64 / a.fps) as f32,
        seed: frame_seed(a.view.seed, n),
        output,
    };
    Ok(match (a.frames, a.frame) {
        (Some((first, last)), _) => (first..=last)
            .map(|n| frame_path(&a.output, n).map(|o| one(n, o)))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: with --frames the output name needs a run of '#' for the frame number (e.g. out_####.exr)",
                    a.output.display()
                )
            })?,
        (None, Some(n)) => vec![one(n, frame_path(&a.output, n).unwrap_or(a.output.clone()))],
        (None, None) => vec![Frame {
            number: None,
            time: a.time,
            seed: a.view.seed,
            output: a.output.clone(),
        }],
    })
}

/// Render one frame with progress, and write it (also when stopped early).
#[allow(clippy::too_many_arguments)]
fn render_frame(
    a: &RenderArgs,
    session: &mut Session,
    pool: &rayon::ThreadPool,
    frame: &Frame,
    label: &str,
    iterations: u32,
    build_s: f64,
    interrupted: &AtomicBool,
) -> Result<()> {
    let estimator = session.settings().estimator;
    let camera = session.camera();
    let (width, height) = (camera.width(), camera.height());
    // Work per iteration, in the units the progress bar counts.
    let per_iteration = match estimator {
        Estimator::Path | Estimator::Bdpt => width as u64 * height as u64,
        Estimator::Light | Estimator::Sppm => session.settings().photons,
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
            "{label}{} it, {:.0} ms/it",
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
    let output = &frame.output;
    if !named.is_empty()
        && !output
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
    {
        tracing::warn!(
            "layers are written only to EXR files; {} gets the beauty pass",
            output.display()
        );
    }
    if let Some(p) = &a.preview {
        write_image(p, &image, &[]).context("cannot write the preview")?;
    }
    write_image(output, &image, &named).with_context(|| "cannot write the image".to_string())?;
    let per_pixel = session.per_pixel();
    let unit = match estimator {
        Estimator::Path | Estimator::Bdpt => "samples",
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
        "{label}{}: {}x{} at {:.1} {}{} in {:.2} s (scene setup {:.2} s), {:.3} M {unit}/s, {:.1} ms per iteration{}{}",
        output.display(),
        width,
        height,
        per_pixel,
        match estimator {
            Estimator::Path | Estimator::Bdpt => "samples per pixel",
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
    Ok(())
}
