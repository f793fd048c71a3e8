//! `pathspace merge OUT TILE...`: join `--pixel-bounds` tiles into the full frame. Tiles of one
//! render share their channels, attributes and compression and differ only in their data
//! windows; the merged file is written exactly as the full render writes it, so with lossless
//! compression it is byte for byte the file a render without `--pixel-bounds` writes.

use anyhow::{Context, Result, bail};
use pathspace_render::exr_file::{ExrChannel, ExrSamples};
use pathspace_render::{ExrFile, PixelBounds};
use std::path::PathBuf;

/// Arguments of `pathspace merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The merged EXR.
    pub output: PathBuf,
    /// The tiles (EXR files written with `--pixel-bounds`), covering the frame once.
    #[arg(required = true)]
    pub tiles: Vec<PathBuf>,
}

/// Merge as the arguments say.
pub fn run(a: MergeArgs) -> Result<()> {
    if !crate::output::is_exr(&a.output) {
        bail!(
            "{}: merge writes an EXR file (expected a .exr file name)",
            a.output.display()
        );
    }
    if a.tiles.iter().any(|t| t == &a.output) {
        bail!("{}: the output is one of the tiles", a.output.display());
    }
    let tiles: Vec<ExrFile> = (a.tiles.iter())
        .map(|t| ExrFile::read(t).with_context(|| "cannot read a tile".to_string()))
        .collect::<Result<_>>()?;
    let merged = merge(&tiles, &a.tiles)?;
    merged
        .write(&a.output)
        .context("cannot write the merged image")?;
    eprintln!(
        "{}: {}x{} from {} tiles",
        a.output.display(),
        merged.display.0,
        merged.display.1,
        tiles.len()
    );
    Ok(())
}

/// The frame the tiles make up; each pixel must be in exactly one tile.
pub fn merge(tiles: &[ExrFile], names: &[PathBuf]) -> Result<ExrFile> {
    let first = &tiles[0];
    let (w, h) = first.display;
    let mut owner: Vec<Option<usize>> = vec![None; w * h];
    for (k, (t, name)) in tiles.iter().zip(names).enumerate() {
        let differs = |what: &str| {
            anyhow::anyhow!(
                "{}: its {what} differs from {}'s (tiles of one render only)",
                name.display(),
                names[0].display()
            )
        };
        if t.display != first.display {
            return Err(differs("frame size"));
        }
        if t.attributes != first.attributes {
            return Err(differs("render settings (attributes)"));
        }
        if t.compression != first.compression {
            return Err(differs("compression"));
        }
        let kinds = |f: &ExrFile| -> Vec<(String, bool)> {
            (f.channels.iter())
                .map(|c| (c.name.clone(), matches!(c.samples, ExrSamples::F16(_))))
                .collect()
        };
        if kinds(t) != kinds(first) {
            return Err(differs("channel list"));
        }
        let b = t.window;
        for y in b.y0..b.y1 {
            for x in b.x0..b.x1 {
                let o = &mut owner[y as usize * w + x as usize];
                if let Some(j) = o {
                    bail!(
                        "{}: pixel {x},{y} is also in {} (tiles overlap)",
                        name.display(),
                        names[*j].display()
                    );
                }
                *o = Some(k);
            }
        }
    }
    if let Some(i) = owner.iter().position(|o| o.is_none()) {
        bail!(
            "pixel {},{} is in no tile (the tiles do not cover the {w}x{h} frame)",
            i % w,
            i / w
        );
    }
    let channels = (first.channels.iter().enumerate())
        .map(|(c, ch)| {
            let mut values = match &ch.samples {
                ExrSamples::F16(_) => ExrSamples::F16(vec![Default::default(); w * h]),
                ExrSamples::F32(_) => ExrSamples::F32(vec![0.0; w * h]),
            };
            for t in tiles {
                let b = t.window;
                let tw = b.width() as usize;
                for y in b.y0..b.y1 {
                    let src = (y - b.y0) as usize * tw;
                    let dst = y as usize * w + b.x0 as usize;
                    match (&mut values, &t.channels[c].samples) {
                        (ExrSamples::F16(d), ExrSamples::F16(s)) => {
                            d[dst..dst + tw].copy_from_slice(&s[src..src + tw])
                        }
                        (ExrSamples::F32(d), ExrSamples::F32(s)) => {
                            d[dst..dst + tw].copy_from_slice(&s[src..src + tw])
                        }
                        _ => unreachable!("sample types were checked"),
                    }
                }
            }
            ExrChannel {
                name: ch.name.clone(),
                samples: values,
            }
        })
        .collect();
    Ok(ExrFile {
        display: first.display,
        window: PixelBounds::full(w as u32, h as u32),
        channels,
        attributes: first.attributes.clone(),
        compression: first.compression,
    })
}
