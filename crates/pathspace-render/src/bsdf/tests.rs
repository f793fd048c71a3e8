//! Statistical tests of every BSDF: chi-square goodness of fit of `sample` against `pdf`
//! (Mitsuba's `chi2` test with a Šidák-corrected significance), consistency of sample weights
//! with eval / pdf, energy conservation and reciprocity.

use super::*;
use pathspace_math::{PI, Pcg32};
use pathspace_scene::{Distribution, Principled, Texture};
use statrs::distribution::{ContinuousCDF, Normal};

/// Family-wise significance of each test's z-tests.
const ALPHA: f64 = 0.01;

/// Two-sided threshold on |z| for one of `m` comparisons at family-wise error [`ALPHA`]
/// (Šidák: each at 1 − (1 − α)^(1/m)).
pub(super) fn z_limit(m: usize) -> f64 {
    let per = 1.0 - (1.0 - ALPHA).powf(1.0 / m.max(1) as f64);
    Normal::standard().inverse_cdf(1.0 - per / 2.0)
}

/// Running mean and variance of i.i.d. samples (Welford).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Moments {
    n: u64,
    mean: f64,
    m2: f64,
}

impl Moments {
    pub(super) fn add(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    pub(super) fn mean(&self) -> f64 {
        self.mean
    }

    /// Standard error of the mean.
    pub(super) fn std_error(&self) -> f64 {
        if self.n < 2 {
            return 0.0;
        }
        (self.m2 / (self.n - 1) as f64 / self.n as f64).sqrt()
    }
}

/// ∫ f(ω) dω over the upper hemisphere by the midpoint rule on a 1024 × 2048 (θ, φ) grid (bands
/// weighted by their exact solid angle), and a bound on its error: its difference from the same
/// rule on half the grid (at least first-order convergence makes that an over-estimate).
pub(super) fn hemisphere_integral(f: impl Fn(Vec3) -> f64) -> (f64, f64) {
    let rule = |n_theta: usize| {
        let n_phi = 2 * n_theta;
        let mut sum = 0.0f64;
        for ti in 0..n_theta {
            let (t0, t1) = (
                ti as f64 / n_theta as f64 * std::f64::consts::FRAC_PI_2,
                (ti + 1) as f64 / n_theta as f64 * std::f64::consts::FRAC_PI_2,
            );
            let d_omega = (t0.cos() - t1.cos()) * 2.0 * std::f64::consts::PI / n_phi as f64;
            let (st, ct) = (0.5 * (t0 + t1)).sin_cos();
            let mut band = 0.0f64;
            for pi in 0..n_phi {
                let ph = (pi as f64 + 0.5) / n_phi as f64 * 2.0 * std::f64::consts::PI;
                let w = Vec3::new((st * ph.cos()) as f32, (st * ph.sin()) as f32, ct as f32);
                band += f(w);
            }
            sum += band * d_omega;
        }
        sum
    };
    let (fine, coarse) = (rule(1024), rule(512));
    (fine, (fine - coarse).abs())
}

fn materials() -> Vec<(&'static str, Bsdf)> {
    let c = |v: f32| Texture::Constant(Rgb::splat(v));
    let beck = Distribution::Beckmann;
    let ggx = Distribution::Ggx;
    let ms = vec![
        (
            "diffuse",
            Material::Diffuse {
                reflectance: c(0.7),
            },
        ),
        (
            "roughconductor-ggx",
            Material::RoughConductor {
                distribution: ggx,
                alpha: (0.3, 0.3),
                eta: Rgb::splat(0.2),
                k: Rgb::splat(3.0),
                specular_reflectance: c(1.0),
            },
        ),
        (
            "roughconductor-ggx-aniso",
            Material::RoughConductor {
                distribution: ggx,
                alpha: (0.15, 0.5),
                eta: Rgb::ZERO,
                k: Rgb::ONE,
                specular_reflectance: c(1.0),
            },
        ),
        (
            "roughconductor-beckmann",
            Material::RoughConductor {
                distribution: beck,
                alpha: (0.4, 0.4),
                eta: Rgb::ZERO,
                k: Rgb::ONE,
                specular_reflectance: c(1.0),
            },
        ),
        (
            "roughdielectric-ggx",
            Material::RoughDielectric {
                distribution: ggx,
                alpha: 0.3,
                eta: 1.5,
                specular_reflectance: c(1.0),
                specular_transmittance: c(1.0),
            },
        ),
        (
            "roughdielectric-beckmann",
            Material::RoughDielectric {
                distribution: beck,
                alpha: 0.25,
                eta: 1.33,
                specular_reflectance: c(1.0),
                specular_transmittance: c(1.0),
            },
        ),
        (
            "plastic",
            Material::Plastic {
                diffuse_reflectance: c(0.5),
                specular_reflectance: c(1.0),
                eta: 1.49,
                nonlinear: false,
            },
        ),
        (
            "roughplastic-beckmann",
            Material::RoughPlastic {
                distribution: beck,
                alpha: 0.2,
                diffuse_reflectance: c(0.4),
                specular_reflectance: c(1.0),
                eta: 1.5,
                nonlinear: false,
            },
        ),
        (
            "roughplastic-ggx-nonlinear",
            Material::RoughPlastic {
                distribution: ggx,
                alpha: 0.35,
                diffuse_reflectance: c(0.6),
                specular_reflectance: c(1.0),
                eta: 2.0,
                nonlinear: true,
            },
        ),
        (
            "twosided-diffuse",
            Material::TwoSided(Box::new(Material::Diffuse {
                reflectance: c(0.5),
            })),
        ),
    ];
    ms.into_iter()
        .chain(principled_materials())
        .map(|(n, m)| (n, MaterialParams::new(&m).bsdf(Vec2::ZERO)))
        .collect()
}

/// Principled configurations: the two with closed-form furnace values (a white metal is a
/// GGX conductor with F = 1; white glass is a GGX rough dielectric), then every lobe at once,
/// thick and thin.
fn principled_materials() -> Vec<(&'static str, Material)> {
    let p = |f: &dyn Fn(&mut Principled)| {
        let mut p = Principled::default();
        f(&mut p);
        Material::Principled(Box::new(p))
    };
    let mixed = |p: &mut Principled| {
        p.base_color = Texture::Constant(Rgb::new(0.8, 0.5, 0.3));
        p.metallic = 0.3;
        p.roughness = 0.6;
        p.anisotropic = 0.5;
        p.specular_tint = 0.5;
        p.transmission = 0.4;
        p.clearcoat = 0.7;
        p.clearcoat_alpha = 0.08;
        p.eta = 1.45;
    };
    vec![
        (
            "principled-metal",
            p(&|p| {
                p.base_color = Texture::Constant(Rgb::ONE);
                p.metallic = 1.0;
                p.roughness = 0.5;
            }),
        ),
        (
            "principled-glass",
            p(&|p| {
                p.base_color = Texture::Constant(Rgb::ONE);
                p.transmission = 1.0;
                p.roughness = 0.5;
                p.eta = 1.5;
            }),
        ),
        ("principled-mixed", p(&mixed)),
        (
            "principled-mixed-thin",
            p(&|p| {
                mixed(p);
                p.thin = true;
            }),
        ),
    ]
}

/// ∫ f over the whole sphere: the upper and the mirrored lower hemisphere (see
/// [`hemisphere_integral`]).
fn sphere_integral(f: impl Fn(Vec3) -> f64) -> (f64, f64) {
    let (up, e_up) = hemisphere_integral(&f);
    let (down, e_down) = hemisphere_integral(|w| f(flip_z(w)));
    (up + down, e_up + e_down)
}

fn incident_directions() -> Vec<Vec3> {
    vec![
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.5, 0.2, 0.7).normalize(),
        Vec3::new(-0.8, 0.3, 0.25).normalize(),
        Vec3::new(0.3, -0.4, -0.6).normalize(),
    ]
}

/// Regularised lower incomplete gamma P(a, x) (Numerical Recipes §6.2).
fn gamma_p(a: f64, x: f64) -> f64 {
    fn ln_gamma(z: f64) -> f64 {
        // Lanczos approximation, g = 7.
        let c = [
            0.999_999_999_999_809_9,
            676.5203681218851,
            -1259.1392167224028,
            771.323_428_777_653_1,
            -176.615_029_162_140_6,
            12.507343278686905,
            -0.13857109526572012,
            9.984_369_578_019_572e-6,
            1.5056327351493116e-7,
        ];
        let z = z - 1.0;
        let mut s = c[0];
        for (i, ci) in c.iter().enumerate().skip(1) {
            s += ci / (z + i as f64);
        }
        let t = z + 7.5;
        0.5 * (2.0 * std::f64::consts::PI).ln() + (z + 0.5) * t.ln() - t + s.ln()
    }
    if x <= 0.0 {
        return 0.0;
    }
    if x < a + 1.0 {
        let (mut sum, mut term, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        sum * (-x + a * x.ln() - ln_gamma(a)).exp()
    } else {
        let mut b = x + 1.0 - a;
        let mut c = 1e300;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..1000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < 1e-300 {
                d = 1e-300;
            }
            c = b + an / c;
            if c.abs() < 1e-300 {
                c = 1e-300;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-15 {
                break;
            }
        }
        1.0 - (-x + a * x.ln() - ln_gamma(a)).exp() * h
    }
}

const THETA_BINS: usize = 20;
const PHI_BINS: usize = 40;

fn bin_of(w: Vec3) -> usize {
    let t = ((w.z.clamp(-1.0, 1.0).acos() / PI) * THETA_BINS as f32) as usize;
    let p = (((w.y.atan2(w.x) + PI) / (2.0 * PI)) * PHI_BINS as f32) as usize;
    t.min(THETA_BINS - 1) * PHI_BINS + p.min(PHI_BINS - 1)
}

/// Expected fraction of samples per (θ, φ) bin: the pdf integrated with a fine midpoint rule.
fn expected_fractions(bsdf: &Bsdf, wo: Vec3) -> Vec<f64> {
    let sub = 24;
    let mut e = vec![0.0f64; THETA_BINS * PHI_BINS];
    for ti in 0..THETA_BINS * sub {
        let th0 = ti as f64 / (THETA_BINS * sub) as f64 * std::f64::consts::PI;
        let th1 = (ti + 1) as f64 / (THETA_BINS * sub) as f64 * std::f64::consts::PI;
        let d_cos = th0.cos() - th1.cos();
        let th = 0.5 * (th0 + th1);
        for pi in 0..PHI_BINS * sub {
            let ph = (pi as f64 + 0.5) / (PHI_BINS * sub) as f64 * 2.0 * std::f64::consts::PI
                - std::f64::consts::PI;
            let w = Vec3::new(
                (th.sin() * ph.cos()) as f32,
                (th.sin() * ph.sin()) as f32,
                th.cos() as f32,
            );
            let d_omega = d_cos * 2.0 * std::f64::consts::PI / (PHI_BINS * sub) as f64;
            e[(ti / sub) * PHI_BINS + pi / sub] += bsdf.pdf(wo, w) as f64 * d_omega;
        }
    }
    e
}

#[test]
fn sampling_matches_pdf_chi_square() {
    let cases: Vec<_> = materials()
        .into_iter()
        .flat_map(|(n, b)| incident_directions().into_iter().map(move |w| (n, b, w)))
        .collect();
    let alpha = 0.01f64;
    let sidak = 1.0 - (1.0 - alpha).powf(1.0 / cases.len() as f64);
    let n = 400_000usize;
    for (ci, (name, bsdf, wo)) in cases.iter().enumerate() {
        let mut rng = Pcg32::new(1234, ci as u64);
        let mut hist = vec![0u64; THETA_BINS * PHI_BINS];
        for _ in 0..n {
            let u1 = rng.next_f32();
            let u2 = rng.next_2d();
            if let Some(s) = bsdf.sample(*wo, u1, u2, Mode::Radiance) {
                // Delta samples carry no density; the pdf integrates to the continuous share.
                if !s.is_delta() {
                    hist[bin_of(s.wi)] += 1;
                }
            }
        }
        let expected = expected_fractions(bsdf, *wo);
        // Pool bins with small expectations (Mitsuba merges those below 5).
        let (mut chi2, mut dof, mut pool_o, mut pool_e) = (0.0f64, 0i64, 0.0f64, 0.0f64);
        let mut order: Vec<usize> = (0..hist.len()).collect();
        order.sort_by(|a, b| expected[*a].partial_cmp(&expected[*b]).unwrap());
        for i in order {
            let e = expected[i] * n as f64;
            let o = hist[i] as f64;
            if e < 5.0 {
                pool_o += o;
                pool_e += e;
                if pool_e >= 5.0 {
                    chi2 += (pool_o - pool_e).powi(2) / pool_e;
                    dof += 1;
                    pool_o = 0.0;
                    pool_e = 0.0;
                }
            } else {
                chi2 += (o - e).powi(2) / e;
                dof += 1;
            }
        }
        let total_e: f64 = expected.iter().sum();
        assert!(
            total_e <= 1.0 + 2e-3,
            "{name} wo={wo:?}: pdf integrates to {total_e}"
        );
        let dof = (dof - 1).max(1) as f64;
        let p = 1.0 - gamma_p(dof / 2.0, chi2 / 2.0);
        assert!(
            p > sidak,
            "{name} wo={wo:?}: chi2 = {chi2:.1} with {dof} dof, p = {p:.2e} < {sidak:.2e}"
        );
    }
}

#[test]
fn sample_weights_match_eval_over_pdf() {
    for (name, bsdf) in materials() {
        for wo in incident_directions() {
            let mut rng = Pcg32::new(99, 1);
            for _ in 0..100_000 {
                let Some(s) = bsdf.sample(wo, rng.next_f32(), rng.next_2d(), Mode::Radiance) else {
                    continue;
                };
                assert!(
                    s.weight.is_finite() && s.weight.min_element() >= 0.0,
                    "{name}: weight {:?}",
                    s.weight
                );
                if !s.is_delta() {
                    let f = bsdf.eval(wo, s.wi, Mode::Radiance);
                    let pdf = bsdf.pdf(wo, s.wi);
                    assert!(
                        (s.pdf - pdf).abs() <= 1e-3 * pdf.max(1e-3),
                        "{name}: pdf {} vs {pdf}",
                        s.pdf
                    );
                    let w = f / pdf;
                    assert!(
                        (s.weight - w).abs().max_element() <= 1e-3 * w.max_element().max(1.0),
                        "{name}"
                    );
                }
            }
        }
    }
}

/// Distribution of visible normals D_wo(m) = G1(wo, m) max(0, wo·m) D(m) / cos θo (Heitz 2014,
/// eq. 2), for `wo` in the upper hemisphere.
fn visible_normals(mf: &Microfacet, wo: Vec3, m: Vec3) -> f64 {
    (mf.g1(wo, m) * wo.dot(m).max(0.0) * mf.d(m) / wo.z) as f64
}

/// Directional albedo ∫ f |cos θi| dωi of a single-scattering microfacet interface, integrated
/// over microfacet normals: f |cos θi| dωi = D_wo(m) F G1(wi, m) dm for reflection and
/// D_wo(m) (1 − F) G1(wi, m) dm for transmission (Walter et al. 2007, eq. 14 and 17 with their
/// Jacobians; transmitted radiance's 1/η² left out). `fresnel(wo·m)` is F and the reflection
/// and transmission multipliers are folded in by the caller through `reflect` and `transmit`.
/// Returns the value and its quadrature error bound. Independent of `eval`, `pdf` and `sample`.
fn microfacet_albedo(
    mf: &Microfacet,
    wo: Vec3,
    fresnel: impl Fn(f32) -> (Rgb, f32, f32),
    reflect: Rgb,
    transmit: Rgb,
) -> (Rgb, f64) {
    let side = wo.z.signum();
    let up = wo * side;
    let channel = |c: usize| {
        hemisphere_integral(|m| {
            let visible = visible_normals(mf, up, m);
            if visible == 0.0 {
                return 0.0;
            }
            let (f, cos_t, eta_ti) = fresnel(wo.dot(m));
            let wr = fresnel::reflect_about(wo, m);
            let mut a = 0.0f64;
            if wr.z * side > 0.0 {
                a += (reflect[c] * f[c] * mf.g1(wr, m)) as f64;
            }
            if transmit != Rgb::ZERO {
                let wt = fresnel::refract_about(wo, m, cos_t, eta_ti);
                if wt.z * side < 0.0 {
                    a += (transmit[c] * (1.0 - f[c]) * mf.g1(wt, m)) as f64;
                }
            }
            visible * a
        })
    };
    let (r, g, b) = (channel(0), channel(1), channel(2));
    (
        Rgb::new(r.0 as f32, g.0 as f32, b.0 as f32),
        r.1.max(g.1).max(b.1),
    )
}

/// The directional albedo `bsdf` has at `wo` (the white furnace value: transmission counted
/// without its 1/η² radiance scaling), and a bound on the numerical error of computing it.
///
/// - diffuse: its reflectance; smooth conductor: F(θo); smooth and thin dielectric: R + T, each
///   times its multiplier (1 for white ones);
/// - plastic: the coat's reflection plus d (1 − F(θo)) for the base: Mitsuba's base is
///   normalised by 1 − F_dr,int, and η² (1 − F_dr,int) = 1 − F_dr,ext (reciprocity), so of what
///   the coat transmits the base returns the fraction d; `nonlinear` sums the internal
///   reflections instead, d (1 − F_dr,int) / (1 − d F_dr,int);
/// - rough interfaces have no closed form: the single-scattering microfacet model loses what the
///   microsurface masks after one bounce (Heitz et al. 2016), so the value is integrated over
///   microfacet normals ([`microfacet_albedo`]). The loss is large for GGX's long tail: at
///   normal incidence alone a fraction α²/(1 + α²) of the visible normals reflects below the
///   horizon. Of the white conductors below, GGX (0.15, 0.5) keeps 0.81 at normal incidence and
///   0.77 at θo = 74°, Beckmann 0.4 keeps 0.99 and 0.90 (the test prints every value).
fn reference_albedo(bsdf: &Bsdf, wo: Vec3) -> (Rgb, f64) {
    let wo = if bsdf.two_sided && wo.z < 0.0 {
        flip_z(wo)
    } else {
        wo
    };
    let front = wo.z > 0.0;
    let dielectric = |eta: f32| {
        move |cos: f32| {
            let (f, cos_t, _, eta_ti) = fresnel::fresnel_dielectric(cos, eta);
            (Rgb::splat(f), cos_t, eta_ti)
        }
    };
    match &bsdf.model {
        BsdfModel::Diffuse(r) if front => (*r, 0.0),
        BsdfModel::Conductor { eta, k, spec } if front => {
            (*spec * fresnel::fresnel_conductor(wo.z, *eta, *k), 0.0)
        }
        BsdfModel::Dielectric { eta, r, t } => {
            let f = fresnel::fresnel_dielectric(wo.z, *eta).0;
            (*r * f + *t * (1.0 - f), 0.0)
        }
        BsdfModel::ThinDielectric { eta, r, t } => {
            let f = dielectric::thin_reflectance(*eta, wo.z);
            (*r * f + *t * (1.0 - f), 0.0)
        }
        BsdfModel::RoughConductor { mf, eta, k, spec } if front => microfacet_albedo(
            mf,
            wo,
            |cos| (fresnel::fresnel_conductor(cos, *eta, *k), 0.0, 1.0),
            *spec,
            Rgb::ZERO,
        ),
        BsdfModel::RoughDielectric { mf, eta, r, t } => {
            microfacet_albedo(mf, wo, dielectric(*eta), *r, *t)
        }
        BsdfModel::Plastic(p) if front => {
            let f = fresnel::fresnel_dielectric(wo.z, p.eta).0;
            let (coat, coat_error) = match &p.rough {
                None => (p.specular * f, 0.0),
                Some(mf) => microfacet_albedo(mf, wo, dielectric(p.eta), p.specular, Rgb::ZERO),
            };
            // d, or d (1 − F_dr,int) / (1 − d F_dr,int) with `nonlinear` (which
            // `plastic_base_albedo_follows_mitsuba` checks `base_albedo` against).
            let base = p.base_albedo * (1.0 - p.fdr_int) * (1.0 - f);
            // The identity holds for the exact integrals; `fdr_int` is a quadrature.
            let fdr_ext = fresnel::fresnel_diffuse_reflectance(p.eta);
            let identity = ((1.0 - fdr_ext) / (p.eta * p.eta) / (1.0 - p.fdr_int) - 1.0).abs();
            (
                coat + base,
                coat_error + (base.max_element() * identity) as f64,
            )
        }
        // White metal: every Fresnel term is Schlick's with F0 = 1, i.e. 1.
        BsdfModel::Principled(p) if p.metallic == 1.0 && p.base == Rgb::ONE && front => {
            microfacet_albedo(&p.mf, wo, |_| (Rgb::ONE, 0.0, 1.0), Rgb::ONE, Rgb::ZERO)
        }
        BsdfModel::Principled(p) if p.transmission == 1.0 && p.base == Rgb::ONE && !p.thin => {
            microfacet_albedo(&p.mf, wo, dielectric(p.eta), Rgb::ONE, Rgb::ONE)
        }
        // No closed form: the quadrature of `eval` (so this checks that sampling integrates
        // it; the physics is checked by the two cases above and the Mitsuba reference).
        BsdfModel::Principled(_) => {
            let channel =
                |c: usize| sphere_integral(|wi| bsdf.eval(wo, wi, Mode::Importance)[c] as f64);
            let (r, g, b) = (channel(0), channel(1), channel(2));
            (
                Rgb::new(r.0 as f32, g.0 as f32, b.0 as f32),
                r.1.max(g.1).max(b.1),
            )
        }
        _ => (Rgb::ZERO, 0.0),
    }
}

/// Every BSDF of [`materials`] and the smooth ones, as their white furnace values say:
/// the mean sample weight (the albedo, an unbiased estimate) agrees with [`reference_albedo`]
/// to within its standard error, Šidák-corrected over every comparison.
#[test]
fn albedos_match_their_white_furnace_values() {
    let c = |v: f32| Texture::Constant(Rgb::splat(v));
    let smooth = [
        (
            "conductor",
            Material::Conductor {
                eta: Rgb::new(0.2, 0.9, 1.1),
                k: Rgb::new(3.9, 2.4, 1.8),
                specular_reflectance: c(1.0),
            },
        ),
        (
            "dielectric",
            Material::Dielectric {
                eta: 1.5,
                specular_reflectance: c(1.0),
                specular_transmittance: c(1.0),
            },
        ),
        (
            "thindielectric",
            Material::ThinDielectric {
                eta: 1.33,
                specular_reflectance: c(0.9),
                specular_transmittance: c(0.8),
            },
        ),
    ]
    .map(|(n, m)| (n, MaterialParams::new(&m).bsdf(Vec2::ZERO)));
    let cases: Vec<_> = materials()
        .into_iter()
        .chain(smooth)
        .flat_map(|(n, b)| incident_directions().into_iter().map(move |w| (n, b, w)))
        .collect();
    let limit = z_limit(3 * cases.len());
    for (ci, (name, bsdf, wo)) in cases.iter().enumerate() {
        let mut rng = Pcg32::new(99, ci as u64);
        let mut albedo = [Moments::default(); 3];
        for _ in 0..100_000 {
            let s = bsdf.sample(*wo, rng.next_f32(), rng.next_2d(), Mode::Radiance);
            // Radiance through a refraction is scaled by 1/η²; undo it to compare energy.
            let w = s.map_or(Rgb::ZERO, |s| {
                if s.lobe.transmission && s.eta != 1.0 {
                    s.weight * s.eta * s.eta
                } else {
                    s.weight
                }
            });
            for (c, a) in albedo.iter_mut().enumerate() {
                a.add(w[c] as f64);
            }
        }
        let (expected, numerical) = reference_albedo(bsdf, *wo);
        eprintln!(
            "{name} wo={wo:?}: albedo {:.4} {:.4} {:.4} (± {:.1e}), white furnace value {expected:.4}",
            albedo[0].mean(),
            albedo[1].mean(),
            albedo[2].mean(),
            albedo[0].std_error(),
        );
        for (c, a) in albedo.iter().enumerate() {
            // f32 weights are rounded: a few ulps of the value.
            let rounding = 8.0 * f32::EPSILON as f64 * (expected[c] as f64).max(a.mean());
            let tol = limit * a.std_error() + numerical + rounding;
            assert!(
                (a.mean() - expected[c] as f64).abs() <= tol,
                "{name} wo={wo:?} channel {c}: albedo {} ± {:.1e} but the white furnace value is {} (limit ±{tol:.1e})",
                a.mean(),
                a.std_error(),
                expected[c]
            );
        }
    }
}

#[test]
fn bsdfs_are_reciprocal() {
    let mut rng = Pcg32::new(5, 5);
    for (name, bsdf) in materials() {
        for _ in 0..2000 {
            let a = pathspace_math::sampling::square_to_uniform_sphere(rng.next_2d());
            let b = pathspace_math::sampling::square_to_uniform_sphere(rng.next_2d());
            // f*(a, b) = f(b, a) (Veach thesis eq. 3.15).
            let fab = bsdf.eval(a, b, Mode::Importance) / b.z.abs();
            let fba = bsdf.eval(b, a, Mode::Radiance) / a.z.abs();
            let tol = 2e-3 * fab.max_element().max(fba.max_element()).max(1e-3);
            assert!(
                (fab - fba).abs().max_element() <= tol,
                "{name}: {fab:?} vs {fba:?} for {a:?}, {b:?}"
            );
        }
    }
}

#[test]
fn diffuse_white_furnace_albedo_is_exact() {
    let b = MaterialParams::new(&Material::Diffuse {
        reflectance: Texture::Constant(Rgb::ONE),
    })
    .bsdf(Vec2::ZERO);
    let mut rng = Pcg32::new(1, 0);
    for _ in 0..1000 {
        let s = b
            .sample(Vec3::Z, rng.next_f32(), rng.next_2d(), Mode::Radiance)
            .unwrap();
        assert!((s.weight - Rgb::ONE).abs().max_element() < 1e-6);
    }
}

#[test]
fn smooth_dielectric_conserves_energy_and_classifies_lobes() {
    let b = MaterialParams::new(&Material::Dielectric {
        eta: 1.5,
        specular_reflectance: Texture::Constant(Rgb::ONE),
        specular_transmittance: Texture::Constant(Rgb::ONE),
    })
    .bsdf(Vec2::ZERO);
    let wo = Vec3::new(0.3, 0.0, 0.954).normalize();
    let mut rng = Pcg32::new(3, 3);
    let (mut refl, n) = (0, 100_000);
    for _ in 0..n {
        let s = b
            .sample(wo, rng.next_f32(), rng.next_2d(), Mode::Importance)
            .unwrap();
        assert_eq!(s.lobe.kind, LobeKind::Specular);
        if s.lobe.transmission {
            assert!(s.wi.z < 0.0);
            // Snell: sin θt = sin θi / η.
            let sin_t = (1.0 - s.wi.z * s.wi.z).sqrt();
            assert!((sin_t - (1.0 - wo.z * wo.z).sqrt() / 1.5).abs() < 1e-5);
        } else {
            refl += 1;
            assert!((s.wi - Vec3::new(-wo.x, -wo.y, wo.z)).length() < 1e-6);
        }
        assert!((s.weight - Rgb::ONE).abs().max_element() < 1e-6);
    }
    let f = fresnel::fresnel_dielectric(wo.z, 1.5).0 as f64;
    let sigma = (n as f64 * f * (1.0 - f)).sqrt();
    assert!((refl as f64 - n as f64 * f).abs() < 5.0 * sigma);
}

#[test]
fn nested_twosided_scatters_like_one_twosided() {
    let diffuse = Material::Diffuse {
        reflectance: Texture::Constant(Rgb::splat(0.5)),
    };
    let once = Material::TwoSided(Box::new(diffuse));
    let twice = Material::TwoSided(Box::new(once.clone()));
    let (a, b) = (
        MaterialParams::new(&once).bsdf(Vec2::ZERO),
        MaterialParams::new(&twice).bsdf(Vec2::ZERO),
    );
    let (wo, wi) = (
        Vec3::new(0.3, -0.4, -0.6).normalize(),
        Vec3::new(-0.2, 0.1, -0.9).normalize(),
    );
    assert_eq!(a.lobes(), b.lobes());
    assert_eq!(
        a.eval(wo, wi, Mode::Radiance),
        b.eval(wo, wi, Mode::Radiance)
    );
    assert!(
        b.eval(wo, wi, Mode::Radiance).x > 0.0,
        "the back side scatters"
    );
}
