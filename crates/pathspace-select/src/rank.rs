//! Ranking classes (paper §4.2): by contribution (flux in the region) or by discrimination
//! (flux in the region over flux in the enlarged region: what is special here compared to
//! around). Bins with too few photons are marked unreliable and ranked after the reliable ones.

use crate::class::{Class, Grouping, Side};
use crate::histogram::{Bin, Histogram};
use pathspace_math::{Rgb, Vec3, luminance};
use pathspace_paths::Names;
use rustc_hash::FxHashMap as HashMap;

/// Order of the ranking.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ranking {
    /// Highest flux first.
    Contribution,
    /// Highest inner / outer flux ratio first.
    Discrimination,
}

/// What a ranking needs besides the histogram.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RankOptions {
    /// The order.
    pub ranking: Ranking,
    /// Class granularity.
    pub grouping: Grouping,
    /// Fewest photons for a bin to be ranked as reliable.
    pub min_photons: u64,
}

impl Default for RankOptions {
    fn default() -> Self {
        Self {
            ranking: Ranking::Contribution,
            grouping: Grouping::Exact,
            min_photons: 16,
        }
    }
}

/// One ranked class.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The class.
    pub class: Class,
    /// Its filter expression (canonical notation; selects exactly the bin's records).
    pub expression: String,
    /// In words.
    pub description: String,
    /// Flux in the region (RGB).
    pub flux_rgb: Rgb,
    /// Flux in the region (luminance).
    pub flux: f64,
    /// Standard error of `flux`.
    pub std_error: f64,
    /// Share of the region's flux.
    pub share: f64,
    /// Records in the region.
    pub photons: u64,
    /// Flux in the enlarged region (luminance; region selectors only).
    pub outer_flux: f64,
    /// Region flux over enlarged-region flux (region selectors only).
    pub discrimination: Option<f64>,
    /// The discrimination ratio shrunk by its statistical uncertainty (what discrimination
    /// ranking sorts by): the ratio times the Wilson lower bound of the inner / outer photon
    /// count fraction over that fraction, so that a class of 20 photons that all happen to fall
    /// inside does not outrank a caustic of thousands.
    pub discrimination_score: f64,
    /// Enough photons to be trusted.
    pub reliable: bool,
    /// Flux-weighted mean position of its records in the region.
    pub centroid: Vec3,
}

/// Rank the histogram's classes. `region` is the id the expressions give the region (`@P`);
/// `names` spells objects and regions.
pub fn rank(
    h: &Histogram,
    options: &RankOptions,
    names: &Names,
    region: Option<u32>,
) -> Vec<Entry> {
    let mut grouped: HashMap<Class, Bin> = HashMap::default();
    for (exact, bin) in h.bins() {
        grouped
            .entry(Class::group(exact, options.grouping))
            .or_default()
            .merge(bin);
    }
    let n = h.emitted().max(1) as f64;
    let total = luminance(h.flux()) as f64;
    let is_region = matches!(h.selector(), crate::histogram::Selector::Region { .. });
    let side = h.side();
    let mut entries: Vec<Entry> = grouped
        .into_iter()
        .filter(|(_, b)| b.photons > 0)
        .map(|(class, b)| {
            let flux_rgb = b.power / n as f32;
            let flux = luminance(flux_rgb) as f64;
            let sum = luminance(b.power) as f64;
            let std_error = ((b.lum_sq - sum * sum / n).max(0.0)).sqrt() / n;
            let outer_flux = luminance(b.outer_power) as f64 / n;
            let pattern = class.pattern(side, if is_region { region } else { None });
            Entry {
                expression: pathspace_paths::print(&pattern, names),
                description: match side {
                    Side::Light => pathspace_paths::describe(&pattern, names),
                    Side::Eye => describe_eye(&class, names, is_region),
                },
                flux_rgb,
                flux,
                std_error,
                share: if total > 0.0 { flux / total } else { 0.0 },
                photons: b.photons,
                outer_flux,
                discrimination: (is_region && outer_flux > 0.0).then(|| flux / outer_flux),
                discrimination_score: if is_region && outer_flux > 0.0 {
                    let (k, n) = (b.photons as f64, b.outer_photons.max(b.photons) as f64);
                    flux / outer_flux * wilson_lower(k, n) / (k / n)
                } else {
                    0.0
                },
                reliable: b.photons >= options.min_photons,
                centroid: if sum > 0.0 {
                    Vec3::from_array(b.position_sum.map(|v| (v / sum) as f32))
                } else {
                    Vec3::ZERO
                },
                class,
            }
        })
        .collect();
    let key = |e: &Entry| match options.ranking {
        Ranking::Contribution => e.flux,
        Ranking::Discrimination => e.discrimination_score,
    };
    entries.sort_by(|a, b| {
        b.reliable
            .cmp(&a.reliable)
            .then(key(b).total_cmp(&key(a)))
            .then(b.flux.total_cmp(&a.flux))
            .then(a.class.cmp(&b.class))
    });
    entries
}

/// Words for an eye-side class: what is seen, and through which chain, from the eye.
fn describe_eye(class: &Class, names: &Names, in_region: bool) -> String {
    let name = |o: u32| {
        pathspace_paths::describe::pretty_name(
            &names.object_name(o).unwrap_or_else(|| o.to_string()),
        )
    };
    let mut text = name(class.landing);
    if in_region {
        text.push_str(" in region P");
    }
    // Steps after E, in eye order.
    let chain: Vec<String> = class.steps[1..]
        .iter()
        .map(|s| {
            let what = match (s.kind, s.event) {
                (Some(pathspace_paths::Kind::S), Some(pathspace_paths::Event::T)) => {
                    "refraction through"
                }
                (Some(pathspace_paths::Kind::S), _) => "reflection in",
                (Some(pathspace_paths::Kind::G), Some(pathspace_paths::Event::T)) => {
                    "glossy refraction through"
                }
                (Some(pathspace_paths::Kind::G), _) => "glossy reflection in",
                _ => "scattering at",
            };
            let on = s.object.map_or("any object".to_string(), name);
            format!(
                "{what} {on}{}",
                if s.repeated { " (repeatedly)" } else { "" }
            )
        })
        .collect();
    if chain.is_empty() {
        text.push_str(", seen directly");
    } else {
        text.push_str(", seen via ");
        text.push_str(&chain.join(", then "));
    }
    text
}

/// Lower end of the Wilson score interval (z = 1.96) of a binomial fraction k / n.
fn wilson_lower(k: f64, n: f64) -> f64 {
    if n <= 0.0 {
        return 0.0;
    }
    let z2 = 1.96f64 * 1.96;
    let p = k / n;
    let centre = p + z2 / (2.0 * n);
    let spread = 1.96 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - spread) / (1.0 + z2 / n)).max(0.0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn wilson_bounds_shrink_small_counts_more() {
        let (small, large) = (
            super::wilson_lower(20.0, 20.0),
            super::wilson_lower(3000.0, 3100.0),
        );
        assert!(small < 0.85 && large > 0.95, "{small} {large}");
        assert!(super::wilson_lower(0.0, 10.0) == 0.0);
    }
}
