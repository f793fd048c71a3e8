//! Piecewise-constant 1D and 2D distributions (pbrt-v4 §A.4.2), used for light selection by
//! power, triangle selection by area and environment maps.

use glam::Vec2;

/// Up to this many items, sampling counts the cdf entries below `u` instead of searching.
const SMALL: usize = 16;

/// A discrete distribution over `n` items proportional to non-negative weights.
#[derive(Clone, Debug)]
pub struct Distribution1D {
    cdf: Vec<f32>,
    total: f32,
    /// Weight / total per item (the weights themselves are not kept): probabilities are
    /// read, not divided, at every sample.
    probs: Vec<f32>,
    /// 1 / (cdf[i + 1] − cdf[i]) per item (0 where the item has no width), for remapping `u`.
    inv_widths: Vec<f32>,
}

impl Distribution1D {
    /// Distribution proportional to `weights`; all-zero weights fall back to uniform.
    pub fn new(weights: &[f32]) -> Self {
        let mut w: Vec<f32> = weights
            .iter()
            .map(|&x| if x.is_finite() && x > 0.0 { x } else { 0.0 })
            .collect();
        let mut total: f64 = w.iter().map(|&x| x as f64).sum();
        if total <= 0.0 {
            w.iter_mut().for_each(|x| *x = 1.0);
            total = w.len() as f64;
        }
        let mut cdf = Vec::with_capacity(w.len() + 1);
        let mut acc = 0.0f64;
        cdf.push(0.0);
        for &x in &w {
            acc += x as f64;
            cdf.push((acc / total) as f32);
        }
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        let total = total as f32;
        let probs = w.iter().map(|&x| x / total).collect();
        let inv_widths = cdf
            .windows(2)
            .map(|c| {
                if c[1] > c[0] {
                    1.0 / (c[1] - c[0])
                } else {
                    0.0
                }
            })
            .collect();
        Self {
            cdf,
            total,
            probs,
            inv_widths,
        }
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.probs.len()
    }

    /// True when there are no items.
    pub fn is_empty(&self) -> bool {
        self.probs.is_empty()
    }

    /// Sum of the (sanitised) weights.
    pub fn total(&self) -> f32 {
        self.total
    }

    /// Probability of item `i`.
    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.probs[i]
    }

    /// Sample an item with `u` in [0,1); returns (index, probability, `u` remapped to [0,1)).
    #[inline(always)]
    pub fn sample(&self, u: f32) -> (usize, f32, f32) {
        let n = self.probs.len();
        // One item (a scene's only light): what the search below gives, without it. Its
        // weight is positive (all-zero weights became 1) and the total is that weight, so the
        // probability is exactly 1.
        if n == 1 {
            return (0, 1.0, u.clamp(0.0, 1.0 - f32::EPSILON));
        }
        // Largest i with cdf[i] <= u, among items of non-zero probability. The cdf does not
        // decrease, so the entries <= u are a prefix: for a few items (an emitter's triangles,
        // a room's lights) counting them all, without branches, is cheaper than the search.
        let below = if n <= SMALL {
            self.cdf.iter().map(|&c| (c <= u) as usize).sum()
        } else {
            self.cdf.partition_point(|&c| c <= u)
        };
        let mut i = below.saturating_sub(1).min(n - 1);
        while self.probs[i] == 0.0 && i + 1 < n {
            i += 1;
        }
        // A zero width has a zero inverse, which maps u to 0.
        let u_rem = ((u - self.cdf[i]) * self.inv_widths[i]).clamp(0.0, 1.0 - f32::EPSILON);
        (i, self.pmf(i), u_rem)
    }
}

/// A piecewise-constant 2D distribution on [0,1]², sampled marginal-then-conditional.
#[derive(Clone, Debug)]
pub struct Distribution2D {
    conditional: Vec<Distribution1D>,
    marginal: Distribution1D,
    width: usize,
    height: usize,
}

impl Distribution2D {
    /// Distribution over a `width × height` grid of weights, row-major.
    pub fn new(weights: &[f32], width: usize, height: usize) -> Self {
        let conditional: Vec<Distribution1D> = (0..height)
            .map(|y| Distribution1D::new(&weights[y * width..(y + 1) * width]))
            .collect();
        let row_sums: Vec<f32> = (0..height)
            .map(|y| weights[y * width..(y + 1) * width].iter().sum())
            .collect();
        Self {
            conditional,
            marginal: Distribution1D::new(&row_sums),
            width,
            height,
        }
    }

    /// Sample a point in [0,1]²; returns the point and its density with respect to area.
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (y, py, uy) = self.marginal.sample(u.y);
        let (x, px, ux) = self.conditional[y].sample(u.x);
        let p = Vec2::new(
            (x as f32 + ux) / self.width as f32,
            (y as f32 + uy) / self.height as f32,
        );
        (p, px * py * (self.width * self.height) as f32)
    }

    /// Density of a point in [0,1]² with respect to area.
    pub fn pdf(&self, p: Vec2) -> f32 {
        let x = ((p.x * self.width as f32) as usize).min(self.width - 1);
        let y = ((p.y * self.height as f32) as usize).min(self.height - 1);
        self.marginal.pmf(y) * self.conditional[y].pmf(x) * (self.width * self.height) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    #[test]
    fn sampling_frequencies_follow_weights() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0, 4.0]);
        let mut counts = [0usize; 4];
        let mut rng = Pcg32::new(5, 5);
        let n = 80_000;
        for _ in 0..n {
            let (i, p, u) = d.sample(rng.next_f32());
            assert!((0.0..1.0).contains(&u));
            assert_eq!(p, d.pmf(i));
            counts[i] += 1;
        }
        assert_eq!(counts[1], 0);
        for (i, &c) in counts.iter().enumerate() {
            let p = d.pmf(i) as f64;
            let sigma = (n as f64 * p * (1.0 - p)).sqrt();
            assert!(
                (c as f64 - n as f64 * p).abs() <= 5.0 * sigma + 1.0,
                "item {i}: {c}"
            );
        }
    }

    /// A single item takes the shortcut; it must give what the search gives, probability
    /// and remapped u alike, at the ends of [0, 1) too.
    #[test]
    fn one_item_samples_like_the_search() {
        for w in [0.3f32, 1.0, 7e20, 0.0] {
            let d = Distribution1D::new(&[w]);
            for u in [
                0.0f32,
                1e-30,
                0.25,
                0.5,
                1.0 - f32::EPSILON,
                1.0 - f32::EPSILON / 2.0,
            ] {
                let (lo, hi) = (d.cdf[0], d.cdf[1]);
                let searched = ((u - lo) / (hi - lo)).clamp(0.0, 1.0 - f32::EPSILON);
                assert_eq!(d.sample(u), (0, d.pmf(0), searched), "w {w} u {u}");
            }
        }
    }

    /// Few items are sampled by counting the cdf entries below u: the item must be the one
    /// the binary search finds, on the cdf's own steps, at zero-weight items, past the ends
    /// and for NaN too.
    #[test]
    fn few_items_are_counted_like_the_search() {
        let mut rng = Pcg32::new(3, 7);
        for n in 2..=SMALL + 1 {
            let weights: Vec<f32> = (0..n)
                .map(|i| if i % 3 == 1 { 0.0 } else { rng.next_f32() })
                .collect();
            let d = Distribution1D::new(&weights);
            let steps = d.cdf.clone();
            let fixed = [-1.0, 0.0, 1e-30, 1.0 - f32::EPSILON, 1.0, 2.0, f32::NAN];
            for u in steps
                .into_iter()
                .chain(fixed)
                .chain((0..200).map(|_| rng.next_f32()))
            {
                let mut expected = d
                    .cdf
                    .partition_point(|&c| c <= u)
                    .saturating_sub(1)
                    .min(n - 1);
                while d.probs[expected] == 0.0 && expected + 1 < n {
                    expected += 1;
                }
                let (i, p, r) = d.sample(u);
                assert_eq!((i, p), (expected, d.pmf(expected)), "n {n} u {u}");
                assert!(u.is_nan() || (0.0..1.0).contains(&r), "n {n} u {u} r {r}");
            }
        }
    }

    #[test]
    fn distribution_2d_pdf_matches_sample_density() {
        let w = [1.0, 2.0, 0.5, 4.0, 0.0, 1.0];
        let d = Distribution2D::new(&w, 3, 2);
        let mut rng = Pcg32::new(9, 1);
        for _ in 0..1000 {
            let (p, pdf) = d.sample(rng.next_2d());
            assert!((pdf - d.pdf(p)).abs() < 1e-3 * pdf.max(1.0));
        }
    }
}
