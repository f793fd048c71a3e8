//! What `pathspace render` adds for a studio pipeline: the EXR options and attributes of its
//! files (docs/pipeline.md), `--pixel-bounds` checks and the `--display-server` live view.

use crate::display::Display;
use crate::output::{ExrOptions, planes, write_frame};
use crate::render::RenderArgs;
use anyhow::{Result, bail};
use pathspace_render::{RgbImage, Session};
use std::path::Path;

/// The settings every frame of one `render` shares.
pub struct Pipeline {
    options: ExrOptions,
    expressions: Vec<(String, String)>,
    /// `pathspace/settings` without the per-frame part.
    settings: String,
    scene: String,
    display: Option<String>,
}

impl Pipeline {
    /// Check the pipeline arguments of `a` for a `width` × `height` render.
    pub fn new(
        a: &RenderArgs,
        (width, height): (u32, u32),
        spp: u32,
        max_depth: i32,
    ) -> Result<Self> {
        let exr = crate::output::is_exr(&a.output);
        if !exr && (a.half || a.pixel_bounds.is_some()) {
            bail!(
                "{}: --half and --pixel-bounds apply to EXR output (expected a .exr file name)",
                a.output.display()
            );
        }
        if let Some(b) = a.pixel_bounds
            && (b.x1 > width || b.y1 > height)
        {
            bail!("--pixel-bounds {b}: not inside the {width}x{height} image");
        }
        let integrator = format!("{:?}", a.integrator).to_ascii_lowercase();
        let mut settings = format!(
            "integrator={integrator} width={width} height={height} spp={spp} iterations={} max_depth={max_depth}",
            a.iterations.unwrap_or(spp)
        );
        if let Some(p) = a.photons {
            settings += &format!(" photons={p}");
        }
        if let Some(r) = a.radius {
            settings += &format!(" radius={r}");
        }
        if a.nee {
            settings += " nee";
        }
        if let Some(e) = &a.edits {
            settings += &format!(" edits={}", e.display());
        }
        for (k, v) in &a.view.define {
            settings += &format!(" -D{k}={v}");
        }
        Ok(Self {
            options: ExrOptions {
                compression: a.exr_compression.into(),
                half: a.half,
                window: a.pixel_bounds,
            },
            expressions: a.layers.clone(),
            settings,
            scene: a.view.scene.display().to_string(),
            display: a.display_server.clone(),
        })
    }

    /// The live view of the frame written to `output`, if one is asked for.
    pub fn display(&self, session: &Session, output: &Path) -> Option<Display> {
        let address = self.display.as_ref()?;
        let (beauty, named) = session.images();
        let alpha = vec![0.0; beauty.pixels.len()];
        let channels = planes(&beauty, Some(&alpha), &named)
            .into_iter()
            .map(|(n, _)| n)
            .collect();
        let name = output
            .file_name()
            .map_or("pathspace".into(), |n| n.to_string_lossy().into_owned());
        Some(Display::connect(
            address,
            &name,
            (beauty.width, beauty.height),
            channels,
        ))
    }

    /// Write frame `number` (edit time `time`, seed `seed`) to `output`.
    pub fn write(
        &self,
        output: &Path,
        image: (&RgbImage, &[f32]),
        named: &[(String, RgbImage)],
        number: Option<u32>,
        time: f32,
        seed: u64,
    ) -> Result<()> {
        let mut settings = format!("{} seed={seed} time={time}", self.settings);
        if let Some(n) = number {
            settings += &format!(" frame={n}");
        }
        let attributes = [
            ("pathspace/scene".to_string(), self.scene.clone()),
            ("pathspace/settings".to_string(), settings),
            (
                "pathspace/version".to_string(),
                env!("CARGO_PKG_VERSION").to_string(),
            ),
        ];
        write_frame(
            output,
            image,
            named,
            &self.expressions,
            self.options,
            &attributes,
        )
    }
}

/// Send the session's current image and layers (not the alpha, which is computed once at the
/// end) when an update is due.
pub fn show(d: &mut Display, session: &Session, last: bool) {
    if !d.due(last) {
        return;
    }
    let (beauty, named) = session.images();
    send(d, &planes(&beauty, None, &named));
}

/// Send the final image with its alpha: what the EXR holds.
pub fn show_final(
    d: &mut Display,
    (beauty, alpha): (&RgbImage, &[f32]),
    named: &[(String, RgbImage)],
) {
    if d.due(true) {
        send(d, &planes(beauty, Some(alpha), named));
    }
}

fn send(d: &mut Display, planes: &[(String, Vec<f32>)]) {
    let names: Vec<&str> = planes.iter().map(|(n, _)| n.as_str()).collect();
    let data: Vec<&[f32]> = planes.iter().map(|(_, p)| p.as_slice()).collect();
    d.update(&names, &data);
}
