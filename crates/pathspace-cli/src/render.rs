//! `pathspace render`: load, render with progress, write the image (also on Ctrl-C).

use anyhow::{Context, Result, bail};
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
    /// Frame time in seconds at which the edits' keyframes and the scene's animation (glTF)
    /// are evaluated.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_time, conflicts_with_all = ["frame", "frames"])]
    pub time: f32,
    /// Render frame N of the sequence: time N / --fps, and frame N's own seed stream.
    #[arg(long, conflicts_with = "frames")]
    pub frame: Option<u32>,
    /// Render a frame list to the output name, whose run of '#' becomes the zero-padded frame
    /// number (e.g. -o out_####.exr): A..B, or an Open Job Description range expression such
    /// as 1-10 or 1,3,7-20:2.
    #[arg(long, value_parser = crate::frames::frame_list)]
    pub frames: Option<crate::frames::FrameList>,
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
    /// No progress bar (nor `openjd_progress` lines).
    #[arg(long, short)]
    pub quiet: bool,
    /// EXR compression: zip (16 scanlines, lossless), piz (lossless), dwaa (lossy) or none.
    #[arg(long, value_enum, default_value_t = crate::output::Compression::Zip)]
    pub exr_compression: crate::output::Compression,
    /// Write 16-bit (half) EXR samples instead of 32-bit floats.
    #[arg(long)]
    pub half: bool,
    /// Render only pixels X0..X1 × Y0..Y1 (half-open, as pbrt-v4's --pixelbounds) into an EXR
    /// whose data window is that tile; `pathspace merge` joins tiles into the full frame.
    #[arg(long, value_parser = parse_pixel_bounds)]
    pub pixel_bounds: Option<pathspace_render::PixelBounds>,
    /// Stream the image and its layers to tev at HOST:PORT while rendering.
    #[arg(long, value_name = "HOST:PORT")]
    pub display_server: Option<String>,
}

/// Parse `--pixel-bounds X0,Y0,X1,Y1`.
fn parse_pixel_bounds(s: &str) -> Result<pathspace_render::PixelBounds, String> {
    let v: Vec<u32> = s
        .split(',')
        .map(|t| t.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected X0,Y0,X1,Y1 (four pixel coordinates), found '{s}'"))?;
    let [x0, y0, x1, y1] = v[..] else {
        return Err(format!(
            "expected X0,Y0,X1,Y1 (four pixel coordinates), found '{s}'"
        ));
    };
    if x0 >= x1 || y0 >= y1 {
        return Err(format!(
            "the pixel bounds {s} are empty (X0 < X1 and Y0 < Y1 are needed)"
        ));
    }
    Ok(pathspace_render::PixelBounds { x0, y0, x1, y1 })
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
    let loaded = a.view.load_animated()?;
    let frames = frames(&a)?;
    let scene = loaded.scene_at(frames[0].time)?;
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
        .map_err(|e| anyhow::anyhow!("--layer: {e}"))?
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
    let mut build_s = t0.elapsed().as_secs_f64();
    let camera = PerspectiveCamera::new(&rscene.scene.camera, width, height, 0.0);
    let pipeline = crate::pipeline::Pipeline::new(&a, (width, height), spp, max_depth)?;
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
    // Edits anchored to objects use the objects' places at the frame's time.
    let compile = |time: f32, scene: &pathspace_scene::Scene| -> Result<Option<Arc<FrameEdits>>> {
        let (Some(doc), Some(file)) = (&doc, &a.edits) else {
            return Ok(None);
        };
        let frame = pathspace_render::compile_edits(scene, doc, time).map_err(|mut e| {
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
        let moved = match &loaded.rig {
            Some(_) if doc.is_some() => Some(loaded.scene_at(f.time)?),
            _ => None,
        };
        let e = compile(f.time, moved.as_ref().unwrap_or(&rscene.scene))?;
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
    session.set_pixel_bounds(a.pixel_bounds);
    let mut progress = crate::progress::Progress::new(a.quiet, frames.len());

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
        if k > 0 && loaded.rig.is_some() {
            // An animated scene: this frame's geometry, lights and camera, and a new BVH.
            let t = Instant::now();
            let scene = loaded.scene_at(frame.time)?;
            let camera = PerspectiveCamera::new(&scene.camera, width, height, 0.0);
            let rscene = Arc::new(pool.install(|| RenderScene::new(scene)));
            session
                .set_scene(rscene)
                .map_err(|e| anyhow::anyhow!("--edits: {e}"))?;
            session.set_camera(camera);
            build_s = t.elapsed().as_secs_f64();
        }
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
            (&pipeline, &mut progress, k),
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
    Ok(match (&a.frames, a.frame) {
        (Some(list), _) => (list.0.iter())
            .map(|&n| frame_path(&a.output, n).map(|o| one(n, o)))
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
    (pipeline, progress, index): (
        &crate::pipeline::Pipeline,
        &mut crate::progress::Progress,
        usize,
    ),
) -> Result<()> {
    let estimator = session.settings().estimator;
    let camera = session.camera();
    let (width, height) = (camera.width(), camera.height());
    // Work per iteration, in the units the progress bar counts.
    let per_iteration = match estimator {
        Estimator::Path | Estimator::Bdpt => width as u64 * height as u64,
        Estimator::Light | Estimator::Sppm => session.settings().photons,
    };
    progress.start_frame(
        index,
        per_iteration * iterations as u64,
        &format!("{label}rendering {}", frame.output.display()),
    );
    let mut display = pipeline.display(session, &frame.output);
    let t1 = Instant::now();
    let mut last_preview: Option<Instant> = None;
    while session.stats().iterations < iterations && !session.is_cancelled() {
        let base = session.stats().iterations as u64 * per_iteration;
        pool.install(|| session.iterate_with(&|d| progress.set(base + d.min(per_iteration))));
        let st = session.stats();
        progress.message(format!(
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
        if let Some(d) = &mut display {
            crate::pipeline::show(d, session, false);
        }
    }
    let render_s = t1.elapsed().as_secs_f64();
    progress.finish_frame(&format!(
        "{label}rendered, writing {}",
        frame.output.display()
    ));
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
    // A PNG has no alpha; the coverage pass is only for EXR files and the live view.
    let alpha = if crate::output::is_exr(output) || display.is_some() {
        pool.install(|| session.alpha())
    } else {
        vec![]
    };
    if let Some(d) = &mut display {
        crate::pipeline::show_final(d, (&image, &alpha), &named);
    }
    pipeline.write(
        output,
        (&image, &alpha),
        &named,
        frame.number,
        frame.time,
        frame.seed,
    )?;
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
