//! BDPT's multiple importance sampling weights (Veach thesis §10.2.1 and §9.2, power heuristic;
//! pbrt-v4 `MISWeight`), over the strategies an edit allows.
//!
//! A full path z₀ … z₍ₙ₋₁₎ (light first, camera last) sampled with s light and t = n − s camera
//! vertices has density p_s = Π_{i<s} p→(zᵢ) Π_{i≥s} p←(zᵢ), where p→ is the area density of
//! sampling zᵢ from the light side and p← from the eye side. The ratios p_{s+1}/p_s =
//! p→(z_s)/p←(z_s) give every other strategy's density relative to this one's in one pass each
//! way. Strategies that connect at a delta vertex (or hit a delta light) cannot sample the path
//! and are skipped; zero densities of delta lobes are read as 1 (pbrt's `remap0`).
//!
//! Edits narrow the set: only strategies with `lo ≤ s′ ≤ hi` light vertices may build the path
//! (`docs/bdpt.md`: a light-side retarget's moved segment is sampled from the light only, an
//! eye-side one's from the eye only), and the weights are renormalised over them — for each
//! path they still sum to one over the strategies that can produce it.

/// One vertex of the full path as the weights see it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VertexPdfs {
    /// p→: area density from the light side.
    pub light: f32,
    /// p←: area density from the eye side.
    pub eye: f32,
    /// The vertex scattered by a delta lobe (no connection can end here).
    pub delta: bool,
}

/// The strategies allowed to build a path of `n` vertices: `lo ≤ s ≤ hi` light vertices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Allowed {
    /// Fewest light vertices.
    pub lo: usize,
    /// Most light vertices.
    pub hi: usize,
}

impl Allowed {
    /// Every strategy with at least one camera vertex.
    pub fn all(n: usize) -> Self {
        Self { lo: 0, hi: n - 1 }
    }

    /// Whether `s` light vertices are allowed.
    #[inline]
    pub fn contains(&self, s: usize) -> bool {
        self.lo <= s && s <= self.hi
    }
}

/// MIS weight (power heuristic) of strategy `s` for the path `z`, whose first vertex is a light
/// with a delta position when `delta_light` (nothing hits it: strategy 0 is impossible).
pub fn weight(z: &[VertexPdfs], s: usize, allowed: Allowed, delta_light: bool) -> f32 {
    let n = z.len();
    if !allowed.contains(s) {
        return 0.0;
    }
    let remap = |p: f32| if p == 0.0 { 1.0 } else { p };
    let mut sum = 0.0f32;
    // More light vertices: z_s, z_{s+1}, … move to the light side.
    let mut r = 1.0f32;
    for i in s..n - 1 {
        r *= remap(z[i].light) / remap(z[i].eye);
        let s2 = i + 1;
        if allowed.contains(s2) && !z[i].delta && !z[i + 1].delta {
            sum += r * r;
        }
    }
    // Fewer light vertices: z_{s−1}, z_{s−2}, … move to the eye side.
    let mut r = 1.0f32;
    for i in (0..s).rev() {
        r *= remap(z[i].eye) / remap(z[i].light);
        let before_delta = if i > 0 { z[i - 1].delta } else { delta_light };
        if allowed.contains(i) && !z[i].delta && !before_delta {
            sum += r * r;
        }
    }
    1.0 / (1.0 + sum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_math::Pcg32;

    /// The density of strategy s, as the weights read it.
    fn density(z: &[VertexPdfs], s: usize) -> f32 {
        let remap = |p: f32| if p == 0.0 { 1.0 } else { p };
        (0..z.len())
            .map(|i| remap(if i < s { z[i].light } else { z[i].eye }))
            .product()
    }

    fn sampleable(z: &[VertexPdfs], s: usize, delta_light: bool) -> bool {
        let n = z.len();
        s < n
            && !z[s].delta
            && if s == 0 {
                !delta_light
            } else {
                !z[s - 1].delta
            }
    }

    /// For random paths, the weights of the strategies that can sample a path sum to one, each
    /// is p_s² / Σ p², and restricting the strategies renormalises over the rest.
    #[test]
    fn weights_are_a_partition_of_unity_over_the_allowed_strategies() {
        let mut rng = Pcg32::new(7, 1);
        for case in 0..2000 {
            let n = 2 + (rng.next_u32() % 7) as usize;
            let mut z: Vec<VertexPdfs> = (0..n)
                .map(|_| VertexPdfs {
                    light: 0.01 + 10.0 * rng.next_f32(),
                    eye: 0.01 + 10.0 * rng.next_f32(),
                    delta: rng.next_f32() < 0.2,
                })
                .collect();
            // The camera and the light end the path; they are not delta lobes.
            z[n - 1].delta = false;
            z[0].delta = false;
            let delta_light = case % 3 == 0;
            let lo = (rng.next_u32() as usize) % n;
            let hi = lo + (rng.next_u32() as usize) % (n - lo);
            let allowed = if case % 2 == 0 {
                Allowed::all(n)
            } else {
                Allowed { lo, hi }
            };
            let ok: Vec<usize> = (0..n)
                .filter(|&s| allowed.contains(s) && sampleable(&z, s, delta_light))
                .collect();
            let total: f32 = ok
                .iter()
                .map(|&s| weight(&z, s, allowed, delta_light))
                .sum();
            if ok.is_empty() {
                continue;
            }
            assert!((total - 1.0).abs() < 1e-4, "case {case}: sum {total}");
            let p2: f32 = ok.iter().map(|&s| density(&z, s).powi(2)).sum();
            for &s in &ok {
                let w = weight(&z, s, allowed, delta_light);
                let expected = density(&z, s).powi(2) / p2;
                assert!(
                    (w - expected).abs() < 1e-4 * expected.max(1.0),
                    "case {case} s {s}"
                );
            }
            // A strategy outside the allowed set gets nothing.
            if allowed.lo > 0 {
                assert_eq!(weight(&z, allowed.lo - 1, allowed, delta_light), 0.0);
            }
        }
    }
}
