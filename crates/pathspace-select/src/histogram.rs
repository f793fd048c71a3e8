//! Flux histograms over path classes (paper §4.2): the records (photons or importons) that a
//! selector picks are binned by their exact class with their flux, accumulated block by block
//! (iteration by iteration), with the photon count and a standard error per bin. For
//! discrimination ranking the same pass also bins the records of the enlarged region.

use crate::class::{ExactClass, Side};
use crate::region::Region;
use pathspace_math::{Rgb, luminance};
use pathspace_render::{Record, RecordBlock};
use rayon::prelude::*;
use rustc_hash::FxHashMap as HashMap;

/// Which records are binned.
#[derive(Clone, Debug)]
pub enum Selector {
    /// Records in `region`; `outer` (which contains it) is binned too, for discrimination.
    Region {
        /// The user's region.
        region: Region,
        /// The enlarged region.
        outer: Region,
    },
    /// Records whose class visits these objects in this order (no region).
    Objects(Vec<u32>),
}

impl Selector {
    /// A region selector with the region enlarged by `factor` for discrimination.
    pub fn region(region: Region, factor: f32) -> Self {
        let outer = region.enlarged(factor);
        Selector::Region { region, outer }
    }
}

/// Sums of one exact class.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Bin {
    /// Power of the selected records (divide by the emitted count for flux).
    pub power: Rgb,
    /// Selected records.
    pub photons: u64,
    /// Sum of squared luminance of their powers (for the standard error).
    pub lum_sq: f64,
    /// Luminance-weighted sum of their positions (for the centroid).
    pub position_sum: [f64; 3],
    /// Power of the records in the enlarged region (the selected ones included).
    pub outer_power: Rgb,
    /// Records in the enlarged region.
    pub outer_photons: u64,
}

impl Bin {
    /// Add another bin's sums.
    pub fn merge(&mut self, other: &Bin) {
        self.power += other.power;
        self.photons += other.photons;
        self.lum_sq += other.lum_sq;
        for (a, b) in self.position_sum.iter_mut().zip(other.position_sum) {
            *a += b;
        }
        self.outer_power += other.outer_power;
        self.outer_photons += other.outer_photons;
    }
}

/// Binned records of one side.
#[derive(Clone, Debug)]
pub struct Histogram {
    side: Side,
    selector: Selector,
    bins: HashMap<ExactClass, Bin>,
    emitted: u64,
}

impl Histogram {
    /// An empty histogram.
    pub fn new(side: Side, selector: Selector) -> Self {
        Self {
            side,
            selector,
            bins: HashMap::default(),
            emitted: 0,
        }
    }

    /// The side binned.
    pub fn side(&self) -> Side {
        self.side
    }

    /// The selector.
    pub fn selector(&self) -> &Selector {
        &self.selector
    }

    /// Whether a record is selected (in the region, or visiting the objects in order).
    pub fn selects(&self, r: &Record) -> bool {
        match &self.selector {
            Selector::Region { region, .. } => region.contains(r.position),
            Selector::Objects(objects) => crate::class::Class::visits_in_order(
                &ExactClass::new(r.prefix, r.object.0),
                objects,
            ),
        }
    }

    /// Add one record (its sub-path's emitted count is added with [`Histogram::add_emitted`]).
    #[inline]
    pub fn add(&mut self, r: &Record) {
        Self::bin_record(&self.selector, &mut self.bins, r);
    }

    fn bin_record(selector: &Selector, bins: &mut HashMap<ExactClass, Bin>, r: &Record) {
        let (inner, outer) = match selector {
            Selector::Region { region, outer } => {
                if !outer.contains(r.position) {
                    return;
                }
                (region.contains(r.position), true)
            }
            Selector::Objects(objects) => {
                if !crate::class::visits_in_order(r.prefix, r.object.0, objects) {
                    return;
                }
                (true, false)
            }
        };
        let bin = bins
            .entry(ExactClass::new(r.prefix, r.object.0))
            .or_default();
        if outer {
            bin.outer_power += r.power;
            bin.outer_photons += 1;
        }
        if inner {
            let l = luminance(r.power) as f64;
            bin.power += r.power;
            bin.photons += 1;
            bin.lum_sq += l * l;
            for (s, p) in bin.position_sum.iter_mut().zip(r.position.to_array()) {
                *s += l * p as f64;
            }
        }
    }

    /// Count `n` more emitted sub-paths (photons or camera paths) in the estimate.
    pub fn add_emitted(&mut self, n: u64) {
        self.emitted += n;
    }

    /// Add every record of a block, and its emitted count.
    pub fn add_block(&mut self, block: &RecordBlock) {
        for r in block.iter() {
            self.add(&r);
        }
        self.add_emitted(block.emitted);
    }

    /// Add several blocks in parallel (one partial histogram per block, merged in order, so
    /// the sums do not depend on the thread count).
    pub fn add_blocks<'a>(&mut self, blocks: impl IntoIterator<Item = &'a RecordBlock>) {
        let blocks: Vec<&RecordBlock> = blocks.into_iter().collect();
        let selector = &self.selector;
        let parts: Vec<HashMap<ExactClass, Bin>> = blocks
            .par_iter()
            .map(|b| {
                let mut bins = HashMap::default();
                for r in b.iter() {
                    Self::bin_record(selector, &mut bins, &r);
                }
                bins
            })
            .collect();
        for (part, b) in parts.into_iter().zip(&blocks) {
            // Each class occurs once per part, so its sum runs over the parts in block order.
            for (k, v) in part {
                self.bins.entry(k).or_default().merge(&v);
            }
            self.emitted += b.emitted;
        }
    }

    /// Sub-paths emitted over everything added.
    pub fn emitted(&self) -> u64 {
        self.emitted
    }

    /// The exact bins (classes with records in the enlarged region but none in the region
    /// have zero inner counts).
    pub fn bins(&self) -> &HashMap<ExactClass, Bin> {
        &self.bins
    }

    /// Records selected.
    pub fn photons(&self) -> u64 {
        self.bins.values().map(|b| b.photons).sum()
    }

    /// Flux of everything selected.
    pub fn flux(&self) -> Rgb {
        self.bins.values().map(|b| b.power).sum::<Rgb>() / self.emitted.max(1) as f32
    }
}
