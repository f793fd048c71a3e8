//! Compositing-ready OpenEXR files: an `RGBA` beauty pass and `NAME.R/G/B/A` layers, Rec.709
//! chromaticities, the render settings and each layer's path expression as string attributes,
//! a chosen compression (ZIP scanlines by default), half or float samples, and a data window
//! for `--pixel-bounds` tiles. The header's attributes are written sorted by name (as OpenEXR's
//! own library writes them), so the same pixels and settings always give the same bytes.

use crate::film::PixelBounds;
use crate::image_io::{ImageError, RgbImage, write_bytes_atomic};
use exr::meta::attribute::Chromaticities;
use exr::prelude::*;
use std::path::Path;

/// How the pixel data are compressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ExrCompression {
    /// Uncompressed.
    None,
    /// Deflate over blocks of 16 scanlines (OpenEXR's `ZIP_COMPRESSION`), lossless.
    #[default]
    Zip,
    /// Wavelet, lossless; the best ratio for noisy renders.
    Piz,
    /// DreamWorks' lossy DCT compression over 32 scanlines (default level 45).
    Dwaa,
}

impl ExrCompression {
    fn to_exr(self) -> Compression {
        match self {
            Self::None => Compression::Uncompressed,
            Self::Zip => Compression::ZIP16,
            Self::Piz => Compression::PIZ,
            Self::Dwaa => Compression::DWAA(None),
        }
    }

    fn from_exr(c: Compression) -> Option<Self> {
        Some(match c {
            Compression::Uncompressed => Self::None,
            Compression::ZIP16 => Self::Zip,
            Compression::PIZ => Self::Piz,
            Compression::DWAA(_) => Self::Dwaa,
            _ => return None,
        })
    }

    /// Whether decoding gives back exactly the samples written.
    pub fn lossless(self) -> bool {
        self != Self::Dwaa
    }
}

/// The value a half sample stores for `x` (round to nearest even).
pub fn f16_round(x: f32) -> f32 {
    f16::from_f32(x).to_f32()
}

/// The samples of one channel, row-major over the data window.
#[derive(Clone, Debug, PartialEq)]
pub enum ExrSamples {
    /// 16-bit floats.
    F16(Vec<f16>),
    /// 32-bit floats.
    F32(Vec<f32>),
}

impl ExrSamples {
    /// The samples as 32-bit floats.
    pub fn to_f32(&self) -> Vec<f32> {
        match self {
            Self::F16(v) => v.iter().map(|h| h.to_f32()).collect(),
            Self::F32(v) => v.clone(),
        }
    }
}

/// One named channel.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrChannel {
    /// Full name, e.g. `A` or `caustics.R`.
    pub name: String,
    /// Samples over the data window.
    pub samples: ExrSamples,
}

/// A single-part scanline OpenEXR image as pathspace writes it.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrFile {
    /// Width and height of the display window (the whole frame).
    pub display: (usize, usize),
    /// The data window: the pixels stored (all of the frame, or a tile of it).
    pub window: PixelBounds,
    /// Channels, sorted by name.
    pub channels: Vec<ExrChannel>,
    /// String attributes (name, value), sorted by name.
    pub attributes: Vec<(String, String)>,
    /// Compression of the pixel data.
    pub compression: ExrCompression,
}

/// One extra layer: its name, its image and the path expression it holds.
pub struct ExrLayer<'a> {
    /// Layer name (`NAME.R` ...).
    pub name: &'a str,
    /// Its pixels.
    pub image: &'a RgbImage,
    /// The path expression, stored as attribute `pathspace/layer/NAME` (none when empty).
    pub expression: &'a str,
}

/// Layer names compositors reserve (Nuke's built-in layers and channel sets), compared
/// without case.
const RESERVED_LAYER_NAMES: [&str; 14] = [
    "rgba",
    "rgb",
    "alpha",
    "depth",
    "motion",
    "forward",
    "backward",
    "mask",
    "rotopaint_mask",
    "mask_extra",
    "deep",
    "none",
    "all",
    "other",
];

/// Why `name` cannot name an EXR layer, if it cannot: it must match `[A-Za-z_][A-Za-z0-9_]*`,
/// be at most [`crate::MAX_LAYER_NAME`] bytes and not be a name compositors reserve.
pub fn layer_name_error(name: &str) -> Option<String> {
    let mut chars = name.chars();
    let first_ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
    if !first_ok || !chars.all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Some(format!(
            "layer name '{name}' must match [A-Za-z_][A-Za-z0-9_]* (a letter or '_', then letters, digits or '_')"
        ));
    }
    if name.len() > crate::MAX_LAYER_NAME {
        return Some(format!(
            "a layer name of {} bytes is too long (at most {}, for OpenEXR attribute names)",
            name.len(),
            crate::MAX_LAYER_NAME
        ));
    }
    if RESERVED_LAYER_NAMES
        .iter()
        .any(|r| r.eq_ignore_ascii_case(name))
    {
        return Some(format!(
            "layer name '{name}' is reserved by compositors (Nuke's {})",
            RESERVED_LAYER_NAMES.join(", ")
        ));
    }
    None
}

/// Rec. 709 / sRGB primaries and D65 white point (ITU-R BT.709-6, table 1).
pub const REC709: [(f32, f32); 4] = [(0.64, 0.33), (0.30, 0.60), (0.15, 0.06), (0.3127, 0.3290)];

impl ExrFile {
    /// The beauty pass as `R`, `G`, `B` (and `A` from `alpha`), each layer as `NAME.R/G/B`
    /// (and `NAME.A`), over `window` of the full-size images; `attributes` are added to the
    /// layers' `pathspace/layer/NAME` expressions.
    pub fn from_render(
        beauty: &RgbImage,
        alpha: Option<&[f32]>,
        layers: &[ExrLayer],
        window: PixelBounds,
        half: bool,
        compression: ExrCompression,
        attributes: &[(String, String)],
    ) -> std::result::Result<Self, String> {
        let (w, h) = (beauty.width, beauty.height);
        if window.x1 as usize > w || window.y1 as usize > h || window.is_empty() {
            return Err(format!(
                "pixel bounds {window} are not inside the {w}x{h} image"
            ));
        }
        let crop = |value: &dyn Fn(usize) -> f32| -> ExrSamples {
            let values = (window.y0..window.y1)
                .flat_map(|y| (window.x0..window.x1).map(move |x| y as usize * w + x as usize))
                .map(value);
            if half {
                ExrSamples::F16(values.map(f16::from_f32).collect())
            } else {
                ExrSamples::F32(values.collect())
            }
        };
        let mut channels = vec![];
        let mut push = |prefix: &str, img: &RgbImage| {
            for (c, name) in ["R", "G", "B"].iter().enumerate() {
                channels.push(ExrChannel {
                    name: format!("{prefix}{name}"),
                    samples: crop(&|i| img.pixels[i][c]),
                });
            }
            if let Some(a) = alpha {
                channels.push(ExrChannel {
                    name: format!("{prefix}A"),
                    samples: crop(&|i| a[i]),
                });
            }
        };
        push("", beauty);
        let mut attributes = attributes.to_vec();
        for l in layers {
            if let Some(e) = layer_name_error(l.name) {
                return Err(e);
            }
            push(&format!("{}.", l.name), l.image);
            if !l.expression.is_empty() {
                attributes.push((format!("pathspace/layer/{}", l.name), l.expression.into()));
            }
        }
        channels.sort_by(|a, b| a.name.cmp(&b.name));
        if let Some(pair) = channels.windows(2).find(|p| p[0].name == p[1].name) {
            return Err(format!("two channels are named '{}'", pair[0].name));
        }
        attributes.sort();
        Ok(Self {
            display: (w, h),
            window,
            channels,
            attributes,
            compression,
        })
    }

    /// The channel named `name`.
    pub fn channel(&self, name: &str) -> Option<&ExrChannel> {
        self.channels.iter().find(|c| c.name == name)
    }

    /// The string attribute named `name`.
    pub fn attribute(&self, name: &str) -> Option<&str> {
        (self.attributes.iter())
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// The file's bytes.
    pub fn encode(&self) -> std::result::Result<Vec<u8>, String> {
        let size = (self.window.width() as usize, self.window.height() as usize);
        let channels: Vec<AnyChannel<FlatSamples>> = (self.channels.iter())
            .map(|c| {
                let samples = match &c.samples {
                    ExrSamples::F16(v) => FlatSamples::F16(v.clone()),
                    ExrSamples::F32(v) => FlatSamples::F32(v.clone()),
                };
                AnyChannel::new(c.name.as_str(), samples)
            })
            .collect();
        let mut attributes = LayerAttributes {
            layer_position: Vec2(self.window.x0 as i32, self.window.y0 as i32),
            ..LayerAttributes::default()
        };
        for (k, v) in &self.attributes {
            attributes.other.insert(
                Text::from_slice_unchecked(k.as_bytes()),
                AttributeValue::Text(Text::from_slice_unchecked(v.as_bytes())),
            );
        }
        let layer = Layer::new(
            size,
            attributes,
            Encoding {
                compression: self.compression.to_exr(),
                blocks: Blocks::ScanLines,
                line_order: LineOrder::Increasing,
            },
            AnyChannels::sort(SmallVec::from_vec(channels)),
        );
        let mut image = Image::from_layer(layer);
        image.attributes.display_window =
            IntegerBounds::new((0, 0), (self.display.0, self.display.1));
        let [r, g, b, white] = REC709.map(|(x, y)| Vec2(x, y));
        image.attributes.chromaticities = Some(Chromaticities {
            red: r,
            green: g,
            blue: b,
            white,
        });
        let mut bytes = std::io::Cursor::new(Vec::new());
        // Sequential block order, so that the same pixels always give the same bytes.
        image
            .write()
            .non_parallel()
            .to_buffered(&mut bytes)
            .map_err(|e| e.to_string())?;
        let mut bytes = bytes.into_inner();
        sort_header_attributes(&mut bytes)?;
        Ok(bytes)
    }

    /// Write atomically (a temporary file beside `path`, then renamed).
    pub fn write(&self, path: &Path) -> std::result::Result<(), ImageError> {
        let bytes = self.encode().map_err(|e| ImageError::Io {
            path: path.to_path_buf(),
            message: e,
        })?;
        write_bytes_atomic(path, &bytes)
    }

    /// Read a single-part scanline or tiled EXR with float or half channels.
    pub fn read(path: &Path) -> std::result::Result<Self, ImageError> {
        let err = |message: String| ImageError::Io {
            path: path.to_path_buf(),
            message,
        };
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map_err(|e| err(e.to_string()))?;
        let layer = &image.layer_data;
        let d = image.attributes.display_window;
        if d.position != Vec2(0, 0) {
            return Err(err("the display window does not start at 0,0".into()));
        }
        let (x0, y0) = (
            layer.attributes.layer_position.0,
            layer.attributes.layer_position.1,
        );
        if x0 < 0 || y0 < 0 {
            return Err(err(
                "the data window starts left of or above the frame".into()
            ));
        }
        let (x0, y0) = (x0 as u32, y0 as u32);
        let window = PixelBounds {
            x0,
            y0,
            x1: x0 + layer.size.width() as u32,
            y1: y0 + layer.size.height() as u32,
        };
        let channels = (layer.channel_data.list.iter())
            .map(|c| {
                let samples = match &c.sample_data {
                    FlatSamples::F16(v) => ExrSamples::F16(v.clone()),
                    FlatSamples::F32(v) => ExrSamples::F32(v.clone()),
                    FlatSamples::U32(_) => {
                        return Err(err(format!("channel '{}' holds integers", c.name)));
                    }
                };
                Ok(ExrChannel {
                    name: c.name.to_string(),
                    samples,
                })
            })
            .collect::<std::result::Result<Vec<_>, _>>()?;
        let text = |t: &Text| String::from_utf8_lossy(t.as_slice()).into_owned();
        let mut attributes: Vec<(String, String)> = (layer.attributes.other.iter())
            .chain(image.attributes.other.iter())
            .filter_map(|(k, v)| match v {
                AttributeValue::Text(t) => Some((text(k), text(t))),
                _ => None,
            })
            .collect();
        attributes.sort();
        let compression =
            ExrCompression::from_exr(layer.encoding.compression).ok_or_else(|| {
                err(format!(
                    "compression {} is not one pathspace writes (none, zip, piz, dwaa)",
                    layer.encoding.compression
                ))
            })?;
        Ok(Self {
            display: (d.size.width(), d.size.height()),
            window,
            channels,
            attributes,
            compression,
        })
    }
}

/// Reorder the attributes of a single-part EXR header by name. The header's length does not
/// change, so the offset table after it stays valid.
fn sort_header_attributes(bytes: &mut [u8]) -> std::result::Result<(), String> {
    let bad = || "malformed EXR header".to_string();
    let start = 8; // magic number and version
    let mut at = start;
    let mut attributes: Vec<(&[u8], std::ops::Range<usize>)> = vec![];
    let cstr_end = |from: usize| bytes[from..].iter().position(|&b| b == 0).map(|p| from + p);
    while *bytes.get(at).ok_or_else(bad)? != 0 {
        let name_end = cstr_end(at).ok_or_else(bad)?;
        let type_end = cstr_end(name_end + 1).ok_or_else(bad)?;
        let size_at = type_end + 1;
        let size = bytes.get(size_at..size_at + 4).ok_or_else(bad)?;
        let size = i32::from_le_bytes(size.try_into().map_err(|_| bad())?);
        let end = size_at + 4 + usize::try_from(size).map_err(|_| bad())?;
        if end > bytes.len() {
            return Err(bad());
        }
        attributes.push((&bytes[at..name_end], at..end));
        at = end;
    }
    let mut sorted = attributes.clone();
    sorted.sort_by(|a, b| a.0.cmp(b.0));
    let header: Vec<u8> = sorted
        .iter()
        .flat_map(|(_, r)| bytes[r.clone()].iter().copied())
        .collect();
    bytes[start..start + header.len()].copy_from_slice(&header);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_math::Rgb;

    fn images() -> (RgbImage, Vec<f32>, RgbImage) {
        let mut img = RgbImage::new(5, 4);
        for (i, p) in img.pixels.iter_mut().enumerate() {
            *p = Rgb::new(i as f32, 0.5 * i as f32, 0.25);
        }
        let alpha = (0..20).map(|i| (i % 3) as f32 / 2.0).collect();
        let layer = RgbImage {
            pixels: img.pixels.iter().map(|p| *p * 2.0).collect(),
            ..img.clone()
        };
        (img, alpha, layer)
    }

    #[test]
    fn a_tile_round_trips_with_its_window_channels_and_attributes() {
        let (img, alpha, layer) = images();
        let layers = [ExrLayer {
            name: "caustics",
            image: &layer,
            expression: "L S+ D E",
        }];
        let window = PixelBounds {
            x0: 1,
            y0: 2,
            x1: 4,
            y1: 4,
        };
        for compression in [
            ExrCompression::None,
            ExrCompression::Zip,
            ExrCompression::Piz,
        ] {
            for half in [false, true] {
                let settings = [("pathspace/settings".to_string(), "spp=4".to_string())];
                let f = ExrFile::from_render(
                    &img,
                    Some(&alpha),
                    &layers,
                    window,
                    half,
                    compression,
                    &settings,
                )
                .unwrap();
                let names: Vec<_> = f.channels.iter().map(|c| c.name.as_str()).collect();
                assert_eq!(
                    names,
                    [
                        "A",
                        "B",
                        "G",
                        "R",
                        "caustics.A",
                        "caustics.B",
                        "caustics.G",
                        "caustics.R"
                    ]
                );
                let dir = std::env::temp_dir().join(format!(
                    "pathspace-exrfile-{}-{compression:?}-{half}",
                    std::process::id()
                ));
                std::fs::create_dir_all(&dir).unwrap();
                let path = dir.join("t.exr");
                f.write(&path).unwrap();
                let back = ExrFile::read(&path).unwrap();
                assert_eq!(back, f);
                assert_eq!(back.attribute("pathspace/layer/caustics"), Some("L S+ D E"));
                // Row 2, columns 1..4 of the green channel of the layer.
                let g = back.channel("caustics.G").unwrap().samples.to_f32();
                assert_eq!(g[..3], [11.0, 12.0, 13.0]);
                // Same content, same bytes (attribute order does not depend on hashing).
                assert_eq!(f.encode().unwrap(), std::fs::read(&path).unwrap());
                std::fs::remove_dir_all(&dir).unwrap();
            }
        }
    }

    #[test]
    fn header_attributes_are_sorted_by_name() {
        let (img, alpha, layer) = images();
        let names = ["zeta", "alpha_", "mid"];
        let layers: Vec<_> = names
            .iter()
            .map(|n| ExrLayer {
                name: n,
                image: &layer,
                expression: n,
            })
            .collect();
        let f = ExrFile::from_render(
            &img,
            Some(&alpha),
            &layers,
            PixelBounds::full(5, 4),
            false,
            ExrCompression::Zip,
            &[],
        )
        .unwrap();
        let bytes = f.encode().unwrap();
        let mut at = 8;
        let mut seen = vec![];
        while bytes[at] != 0 {
            let n = bytes[at..].iter().position(|&b| b == 0).unwrap();
            seen.push(String::from_utf8(bytes[at..at + n].to_vec()).unwrap());
            let t = bytes[at + n + 1..].iter().position(|&b| b == 0).unwrap();
            let s = at + n + 1 + t + 1;
            at = s + 4 + i32::from_le_bytes(bytes[s..s + 4].try_into().unwrap()) as usize;
        }
        let mut sorted = seen.clone();
        sorted.sort();
        assert_eq!(seen, sorted);
        assert!(seen.contains(&"chromaticities".to_string()), "{seen:?}");
        assert!(
            seen.contains(&"pathspace/layer/mid".to_string()),
            "{seen:?}"
        );
    }

    #[test]
    fn bad_layer_names_are_refused_with_the_rule() {
        for bad in ["1st", "a-b", "", "rgba", "Alpha", "depth", "a.b", "é"] {
            let e = layer_name_error(bad).unwrap_or_else(|| panic!("{bad} accepted"));
            assert!(e.contains(bad) || e.contains("bytes"), "{e}");
        }
        for good in ["caustics", "_x", "Layer_2", "R"] {
            assert_eq!(layer_name_error(good), None, "{good}");
        }
        assert!(layer_name_error(&"n".repeat(crate::MAX_LAYER_NAME + 1)).is_some());
    }
}
