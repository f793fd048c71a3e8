//! Bundled light-path visualization (paper §4.3): the segments of the selected paths are
//! grouped into bundles — two segments share a bundle when they are the same number of
//! interactions from the selection (the X token) and their end vertices match in the notation
//! (kind, event and object; or the objects alone, contracting across interaction types) — and
//! each segment is drawn as a quadratic curve whose middle is pulled towards its bundle's
//! medial axis by a global strength, its endpoints staying at the recorded vertices. The paper's
//! variant of force-directed edge bundling (Holten and van Wijk 2009) without the simulation.

use crate::class::{Class, ExactClass, Grouping};
use crate::histogram::Histogram;
use pathspace_math::{Rgb, Vec3, luminance};
use pathspace_paths::Token;
use pathspace_render::Record;
use rustc_hash::FxHashMap as HashMap;

/// What to bundle and draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BundleOptions {
    /// Segments drawn (sampled in proportion to their path's flux); all bundles still use every
    /// selected segment for their axes.
    pub count: usize,
    /// Pull of a curve's middle towards its bundle's axis: 0 draws straight segments, 1 passes
    /// through the axis.
    pub contraction: f32,
    /// Bundle segments whose end vertices differ only in interaction type.
    pub across_types: bool,
    /// Straight pieces a curve is drawn with.
    pub pieces: usize,
    /// Seed of the segment sampling.
    pub seed: u64,
}

impl Default for BundleOptions {
    fn default() -> Self {
        Self {
            count: 2000,
            contraction: 0.6,
            across_types: false,
            pieces: 12,
            seed: 0,
        }
    }
}

/// One selected path: its vertices (the first at the light or the eye, the last where it
/// landed in the selection), their tokens, its power and the ranked class it belongs to.
#[derive(Clone, Debug, PartialEq)]
pub struct SelectedPath {
    /// Vertex positions, landing last.
    pub vertices: Vec<Vec3>,
    /// Tokens parallel to `vertices` (the landing's names only its object).
    pub tokens: Vec<Token>,
    /// Power arriving at the landing.
    pub power: Rgb,
    /// Index of its class among the ranked ones (`None`: not among them).
    pub class: Option<usize>,
}

/// Which segments share a bundle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BundleKey {
    /// Interactions between the segment's far end and the landing (1: it ends there).
    pub from_landing: u32,
    /// The near end's token (its kind and event cleared when bundling across types).
    pub start: u32,
    /// The far end's token (likewise).
    pub end: u32,
}

/// One segment of a selected path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The path (index into the input).
    pub path: u32,
    /// Its position along the path (0: leaving the light or the eye).
    pub index: u32,
    /// Near end.
    pub a: Vec3,
    /// Far end.
    pub b: Vec3,
    /// Its bundle (index into [`Bundles::bundles`]).
    pub bundle: u32,
}

/// A bundle: its key, its segments and its medial axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Bundle {
    /// What its segments share.
    pub key: BundleKey,
    /// Its segments (indices into [`Bundles::segments`]).
    pub segments: Vec<u32>,
    /// The medial axis: the flux-weighted mean near end and mean far end.
    pub axis: (Vec3, Vec3),
    /// Sum of its paths' power luminance.
    pub weight: f64,
}

/// A drawn segment.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// The segment (index into [`Bundles::segments`]).
    pub segment: u32,
    /// The object whose interaction the segment ends at (its colour).
    pub object: u32,
    /// Its path's class (as [`SelectedPath::class`]).
    pub class: Option<usize>,
    /// Its path's power luminance.
    pub flux: f32,
    /// Points along the curve: the recorded near end first, the far end last.
    pub points: Vec<Vec3>,
}

/// The bundles of a selection and the curves to draw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bundles {
    /// Every segment of the selected paths.
    pub segments: Vec<Segment>,
    /// The bundles, partitioning the segments, in key order.
    pub bundles: Vec<Bundle>,
    /// The sampled segments as curves.
    pub curves: Vec<Curve>,
}

/// The selected records (those `h` selects) as paths, with their class among `classes` (as
/// `grouping` groups them).
pub fn selected_paths<'a>(
    h: &Histogram,
    records: impl Iterator<Item = Record<'a>>,
    classes: &[Class],
    grouping: Grouping,
) -> Vec<SelectedPath> {
    records
        .filter(|r| h.selects(r))
        .map(|r| {
            let class = Class::group(&ExactClass::new(r.prefix, r.object.0), grouping);
            let mut vertices = r.vertices.to_vec();
            vertices.push(r.position);
            let mut tokens = r.prefix.to_vec();
            tokens.push(Token(r.object.0 << 5));
            SelectedPath {
                vertices,
                tokens,
                power: r.power,
                class: classes.iter().position(|c| *c == class),
            }
        })
        .collect()
}

/// A token as a bundle key compares it: whole, or its object alone.
fn key_token(t: Token, across_types: bool) -> u32 {
    if across_types { t.object() } else { t.0 }
}

/// Bundle the segments of `paths` and draw `options.count` of them as curves.
pub fn bundle(paths: &[SelectedPath], options: &BundleOptions) -> Bundles {
    // Segments, keyed.
    let mut segments = vec![];
    let mut keys = vec![];
    for (p, path) in paths.iter().enumerate() {
        let n = path.vertices.len().min(path.tokens.len());
        for k in 0..n.saturating_sub(1) {
            keys.push(BundleKey {
                from_landing: (n - 1 - k) as u32,
                start: key_token(path.tokens[k], options.across_types),
                end: key_token(path.tokens[k + 1], options.across_types),
            });
            segments.push(Segment {
                path: p as u32,
                index: k as u32,
                a: path.vertices[k],
                b: path.vertices[k + 1],
                bundle: 0,
            });
        }
    }
    // Bundles in key order (deterministic whatever the hash map does).
    let mut by_key: HashMap<BundleKey, Vec<u32>> = HashMap::default();
    for (i, k) in keys.iter().enumerate() {
        by_key.entry(*k).or_default().push(i as u32);
    }
    let mut sorted: Vec<(BundleKey, Vec<u32>)> = by_key.into_iter().collect();
    sorted.sort_by_key(|(k, _)| *k);
    let weight_of = |s: &Segment| luminance(paths[s.path as usize].power).max(0.0) as f64;
    let bundles: Vec<Bundle> = sorted
        .into_iter()
        .enumerate()
        .map(|(b, (key, members))| {
            let (mut a, mut e, mut w) = ([0.0f64; 3], [0.0f64; 3], 0.0f64);
            for &i in &members {
                let s = &mut segments[i as usize];
                s.bundle = b as u32;
                // A path of zero power still shapes the axis a little (an unweighted mean
                // when the whole bundle has none).
                let sw = weight_of(s).max(1e-30);
                for c in 0..3 {
                    a[c] += sw * s.a[c] as f64;
                    e[c] += sw * s.b[c] as f64;
                }
                w += sw;
            }
            let mean =
                |v: [f64; 3]| Vec3::new((v[0] / w) as f32, (v[1] / w) as f32, (v[2] / w) as f32);
            Bundle {
                key,
                axis: (mean(a), mean(e)),
                segments: members,
                weight: w,
            }
        })
        .collect();
    let curves = sample(&segments, paths, options)
        .into_iter()
        .map(|i| {
            let s = &segments[i as usize];
            let path = &paths[s.path as usize];
            let axis = bundles[s.bundle as usize].axis;
            Curve {
                segment: i,
                object: path.tokens[s.index as usize + 1].object(),
                class: path.class,
                flux: luminance(path.power),
                points: curve(s.a, s.b, axis, options.contraction, options.pieces),
            }
        })
        .collect();
    Bundles {
        segments,
        bundles,
        curves,
    }
}

/// Up to `count` distinct segments, drawn in proportion to their path's power by systematic
/// sampling of the cumulative weights (one random offset from the seed), in segment order.
fn sample(segments: &[Segment], paths: &[SelectedPath], options: &BundleOptions) -> Vec<u32> {
    let n = options.count;
    if n == 0 || segments.is_empty() {
        return vec![];
    }
    if n >= segments.len() {
        return (0..segments.len() as u32).collect();
    }
    let weights: Vec<f64> = segments
        .iter()
        .map(|s| (luminance(paths[s.path as usize].power).max(0.0) as f64).max(1e-30))
        .collect();
    let total: f64 = weights.iter().sum();
    let step = total / n as f64;
    let mut u = step * unit(options.seed);
    let (mut acc, mut out) = (0.0f64, vec![]);
    for (i, w) in weights.iter().enumerate() {
        acc += w;
        let mut picked = false;
        while u < acc && out.len() < n {
            picked = true;
            u += step;
        }
        if picked {
            out.push(i as u32);
        }
    }
    out
}

/// A number in [0, 1) from a seed (SplitMix64).
fn unit(seed: u64) -> f64 {
    let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// The quadratic Bézier from `a` to `b` whose middle (t = ½) lies at the segment's midpoint
/// moved by `contraction` towards the axis's midpoint, as `pieces` + 1 points.
pub fn curve(a: Vec3, b: Vec3, axis: (Vec3, Vec3), contraction: f32, pieces: usize) -> Vec<Vec3> {
    let mid = (a + b) * 0.5;
    let target = mid.lerp((axis.0 + axis.1) * 0.5, contraction.clamp(0.0, 1.0));
    // B(½) = (a + 2c + b) / 4 = target.
    let c = target * 2.0 - mid;
    let pieces = pieces.max(1);
    (0..=pieces)
        .map(|i| {
            let t = i as f32 / pieces as f32;
            let s = 1.0 - t;
            if i == 0 {
                a
            } else if i == pieces {
                b
            } else {
                a * (s * s) + c * (2.0 * s * t) + b * (t * t)
            }
        })
        .collect()
}

/// A distinct colour per object (hues a golden angle apart), sRGB in [0, 1].
pub fn object_color(object: u32) -> [f32; 3] {
    let h = (object as f32 * 0.618_034 + 0.1).fract() * 6.0;
    let (s, v) = (0.65, 0.95);
    let f = h.fract();
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    match h as u32 {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

/// Illuminated-line shading (Banks 1994; Zöckler, Stalling and Hege 1996): a line of unit
/// tangent `t` has no normal of its own, so the diffuse and specular terms take the normal in
/// the plane of `t` and the light `l` that maximises them: diffuse √(1 − (l·t)²), specular
/// (√(1 − (l·t)²) √(1 − (v·t)²) − (l·t)(v·t))ⁿ for the view direction `v`.
pub fn illuminated_line(t: Vec3, l: Vec3, v: Vec3, shininess: f32) -> (f32, f32) {
    let (lt, vt) = (l.dot(t), v.dot(t));
    let diffuse = (1.0 - lt * lt).max(0.0).sqrt();
    let spec = (diffuse * (1.0 - vt * vt).max(0.0).sqrt() - lt * vt).max(0.0);
    (diffuse, spec.powf(shininess))
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_paths::{Event, Kind};

    fn path(points: &[[f32; 3]], objects: &[u32], power: f32) -> SelectedPath {
        let n = points.len();
        let tokens = (0..n)
            .map(|i| match i {
                0 => Token::new(Kind::L, Event::None, objects[0]),
                i if i == n - 1 => Token(objects[i] << 5),
                _ => Token::new(Kind::S, Event::T, objects[i]),
            })
            .collect();
        SelectedPath {
            vertices: points.iter().map(|p| Vec3::from_array(*p)).collect(),
            tokens,
            power: Rgb::splat(power),
            class: Some(0),
        }
    }

    fn fan() -> Vec<SelectedPath> {
        (0..50)
            .map(|i| {
                let x = i as f32 * 0.02 - 0.5;
                path(
                    &[[0.0, 2.0, 0.0], [x * 0.2, 1.0, 0.0], [x, 0.0, 0.1]],
                    &[7, 3, 1],
                    1.0 + i as f32,
                )
            })
            .chain((0..20).map(|i| {
                let x = i as f32 * 0.05;
                path(&[[1.0, 2.0, 0.0], [x, 0.0, 0.0]], &[8, 1], 0.5)
            }))
            .collect()
    }

    #[test]
    fn bundles_partition_the_segments() {
        let paths = fan();
        let b = bundle(&paths, &BundleOptions::default());
        assert_eq!(b.segments.len(), 50 * 2 + 20);
        let mut seen = vec![0u32; b.segments.len()];
        for (bi, bundle) in b.bundles.iter().enumerate() {
            for &s in &bundle.segments {
                seen[s as usize] += 1;
                assert_eq!(b.segments[s as usize].bundle as usize, bi);
            }
        }
        assert!(
            seen.iter().all(|&n| n == 1),
            "each segment in exactly one bundle"
        );
        // Light → glass, glass → floor, other light → floor: three bundles.
        assert_eq!(b.bundles.len(), 3);
        // Across types the light → glass and other-light segments still differ (objects).
        let across = bundle(
            &paths,
            &BundleOptions {
                across_types: true,
                ..Default::default()
            },
        );
        assert_eq!(across.bundles.len(), 3);
    }

    #[test]
    fn curves_start_and_end_at_the_recorded_vertices() {
        let paths = fan();
        let b = bundle(
            &paths,
            &BundleOptions {
                count: 40,
                ..Default::default()
            },
        );
        assert!(!b.curves.is_empty() && b.curves.len() <= 40);
        for c in &b.curves {
            let s = &b.segments[c.segment as usize];
            assert_eq!(c.points[0], s.a);
            assert_eq!(*c.points.last().unwrap(), s.b);
            let path = &paths[s.path as usize];
            assert_eq!(s.a, path.vertices[s.index as usize]);
            assert_eq!(s.b, path.vertices[s.index as usize + 1]);
        }
    }

    #[test]
    fn no_contraction_draws_straight_segments() {
        let b = bundle(
            &fan(),
            &BundleOptions {
                contraction: 0.0,
                ..Default::default()
            },
        );
        for c in &b.curves {
            let (a, e) = (c.points[0], *c.points.last().unwrap());
            for p in &c.points {
                let off = (*p - a).cross(e - a).length() / (e - a).length();
                assert!(off < 1e-5, "off the segment by {off}");
            }
        }
        // With contraction the middle moves towards the axis.
        let bent = bundle(
            &fan(),
            &BundleOptions {
                contraction: 1.0,
                ..Default::default()
            },
        );
        let moved = bent.curves.iter().any(|c| {
            let (a, e) = (c.points[0], *c.points.last().unwrap());
            (c.points[c.points.len() / 2] - (a + e) * 0.5).length() > 1e-3
        });
        assert!(moved);
    }

    #[test]
    fn the_axis_of_identical_segments_is_the_segment() {
        let p = path(&[[0.0, 2.0, 0.0], [0.5, 0.0, 0.25]], &[7, 1], 2.0);
        let paths = vec![p.clone(), p.clone(), p];
        let b = bundle(
            &paths,
            &BundleOptions {
                contraction: 1.0,
                ..Default::default()
            },
        );
        assert_eq!(b.bundles.len(), 1);
        let (a, e) = b.bundles[0].axis;
        assert!((a - Vec3::new(0.0, 2.0, 0.0)).length() < 1e-6);
        assert!((e - Vec3::new(0.5, 0.0, 0.25)).length() < 1e-6);
        // Fully contracted onto its own axis, a segment stays straight.
        let c = &b.curves[0];
        let mid = c.points[c.points.len() / 2];
        assert!((mid - (a + e) * 0.5).length() < 1e-5);
    }

    #[test]
    fn the_output_is_deterministic_and_sampled_by_flux() {
        let paths = fan();
        let o = BundleOptions {
            count: 30,
            seed: 5,
            ..Default::default()
        };
        assert_eq!(bundle(&paths, &o), bundle(&paths, &o));
        // The bright fan (power 1..50) gets far more of the drawn segments than the dim paths
        // (power 0.5): their share of the total power is under 1%.
        let b = bundle(&paths, &o);
        let dim = b
            .curves
            .iter()
            .filter(|c| b.segments[c.segment as usize].path >= 50)
            .count();
        assert!(dim <= 1, "{dim} dim segments drawn of {}", b.curves.len());
    }

    #[test]
    fn illuminated_lines_are_brightest_across_the_light() {
        let l = Vec3::Z;
        let v = Vec3::Z;
        let (d_across, s_across) = illuminated_line(Vec3::X, l, v, 16.0);
        let (d_along, _) = illuminated_line(Vec3::Z, l, v, 16.0);
        assert!((d_across - 1.0).abs() < 1e-6 && d_along.abs() < 1e-6);
        assert!((s_across - 1.0).abs() < 1e-6);
    }
}
