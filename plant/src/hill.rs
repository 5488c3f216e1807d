//! Hill's factors `Fl·Fv` of the plant's active group-points, evaluated in batch.
//!
//! A point `j` of the rod has five group-points, of five kinds: the three groups at element
//! `j` (kinds 0 LMt, 1 LMb, 2 TM) and the two longitudinal groups at Voronoi point `j` (kinds 3
//! LMt, 4 LMb). Only those with activation need a factor; the rest get 0.
//!
//! Which group-points are active changes only with the activations, so [`HillBatch::activate`]
//! lists each kind's runs of active points once per control period (a muscle's profile is one
//! window along the arm, so a kind has a run or a few). Each step then
//! - computes `Fl`'s exponent and `Fv`'s argument of the four longitudinal kinds at every point,
//!   in loops the compiler vectorises, and the transverse kind's in its runs;
//! - evaluates the factors over each run, in a loop without branches that the compiler
//!   vectorises too (`exp_f64_small`, `tanh_f64_small`). The few arguments outside the small-
//!   argument range go through [`Hill::factor`]'s scalar functions.
//!
//! The loops are compiled for AVX2 as well, chosen at run time where the processor has it
//! (`multiversion`). Every factor is the same IEEE-754 operations as [`Hill::factor`]'s, in the
//! same order (Rust does not fuse a multiply and an add), so the results are bit for bit those
//! of a per-point evaluation.

use core::ops::Range;

use controller::Real;
use controller::groups::{GROUPS, Group, LONGITUDINAL};
use controller::model::{ElementProps, Hill, VoronoiProps, muscle, strain};
use controller::real::fast;
use multiversion::multiversion;

/// Kinds of group-point (see the module): every group at the elements, then the longitudinal
/// groups at the Voronoi points.
const KINDS: usize = GROUPS + LONGITUDINAL;

/// The transverse kind.
const TRANSVERSE: usize = Group::Transverse.index();

/// Work arrays for the factors of an `n`-element rod.
#[derive(Clone, Debug)]
pub(crate) struct HillBatch {
    /// Per kind, the runs of points whose group-point has activation, ascending.
    active: [Vec<Range<usize>>; KINDS],
    /// The muscles' lever arm `φ_LM` per element and per Voronoi point, m.
    element_levers: Vec<f64>,
    voronoi_levers: Vec<f64>,
    /// Per kind and point, the arguments of the factor: the longitudinal kinds' at every point,
    /// the transverse kind's in its runs.
    arguments: [Arguments; KINDS],
    /// Per kind and point, `Fl·Fv`, 0 outside the runs.
    factors: [Vec<f64>; KINDS],
}

/// The arguments of Hill's factors along the rod.
#[derive(Clone, Debug)]
struct Arguments {
    /// `l = −½((ν − ν_rest)/σ)²`, `Fl = e^l`.
    exponent: Vec<f64>,
    /// `ν̇/ν̇_max`, `Fv = 1 + tanh` of it.
    ratio: Vec<f64>,
}

impl HillBatch {
    /// Work arrays for the rod of `elements` and `voronoi`, nothing active.
    pub(crate) fn new(elements: &[ElementProps<f64>], voronoi: &[VoronoiProps<f64>]) -> Self {
        let n = elements.len();
        Self {
            active: Default::default(),
            element_levers: elements.iter().map(|e| e.muscle_lever).collect(),
            voronoi_levers: voronoi.iter().map(|v| v.muscle_lever).collect(),
            arguments: core::array::from_fn(|_| Arguments {
                exponent: vec![0.0; n],
                ratio: vec![0.0; n],
            }),
            factors: core::array::from_fn(|_| vec![0.0; n]),
        }
    }

    /// Finds the runs of group-points whose weight (`element_weights`, `voronoi_weights`, N) is
    /// non-zero, and zeroes every factor.
    pub(crate) fn activate(
        &mut self,
        element_weights: &[[f64; GROUPS]],
        voronoi_weights: &[[f64; GROUPS]],
    ) {
        for (kind, runs) in self.active.iter_mut().enumerate() {
            runs.clear();
            let weights = element_weights.iter().zip(voronoi_weights);
            for (j, (e, v)) in weights.enumerate() {
                let w = if kind < GROUPS {
                    e[kind]
                } else {
                    v[kind - GROUPS]
                };
                match runs.last_mut() {
                    _ if w == 0.0 => {}
                    Some(run) if run.end == j => run.end = j + 1,
                    _ => runs.push(j..j + 1),
                }
            }
        }
        for f in &mut self.factors {
            f.fill(0.0);
        }
    }

    /// Evaluates the factors of the active group-points on the strains and rates of `field`.
    pub(crate) fn evaluate(&mut self, hill: &Hill<f64>, field: &muscle::StrainField<'_, f64>) {
        let [top, bottom, transverse, voronoi_top, voronoi_bottom] = &mut self.arguments;
        element_arguments(hill, &self.element_levers, field, [top, bottom]);
        let levers = &self.voronoi_levers;
        voronoi_arguments(hill, levers, field, [voronoi_top, voronoi_bottom]);
        for run in &self.active[TRANSVERSE] {
            transverse_arguments(hill, field, run.clone(), transverse);
        }
        for ((runs, args), factors) in self
            .active
            .iter()
            .zip(&self.arguments)
            .zip(&mut self.factors)
        {
            for run in runs {
                let (l, r) = (&args.exponent[run.clone()], &args.ratio[run.clone()]);
                let out = &mut factors[run.clone()];
                if small_factors(l, r, out) {
                    large_factors(l, r, out);
                }
            }
        }
    }

    /// The factors of the three groups at element `j`.
    pub(crate) fn element(&self, j: usize) -> [f64; GROUPS] {
        core::array::from_fn(|g| self.factors[g][j])
    }

    /// The factors of the two longitudinal groups at Voronoi point `j`.
    pub(crate) fn voronoi(&self, j: usize) -> [f64; LONGITUDINAL] {
        core::array::from_fn(|g| self.factors[GROUPS + g][j])
    }
}

/// The transverse group's arguments at the elements of `run`, with `std`'s square root, which
/// the compiler vectorises (correctly rounded, as the shared kernels' `libm` one: the same
/// bits).
#[multiversion(targets("x86_64+avx2"))]
fn transverse_arguments(
    hill: &Hill<f64>,
    field: &muscle::StrainField<'_, f64>,
    run: Range<usize>,
    out: &mut Arguments,
) {
    let (nu, nu_rate) = (&field.nu[run.clone()], &field.nu_rate[run.clone()]);
    let (exponent, ratio) = (&mut out.exponent[run.clone()], &mut out.ratio[run]);
    for (((&nu, &rate), l), r) in nu.iter().zip(nu_rate).zip(exponent).zip(ratio) {
        let (stretch, stretch_rate) = muscle::transverse(nu, rate, f64::sqrt);
        *l = hill.length_exponent(stretch);
        *r = hill.rate_ratio(stretch_rate);
    }
}

/// `value_i = e^{exponent_i}·(1 + tanh ratio_i)` where both arguments are small, bit for bit
/// the scalar functions'; returns whether any argument is not, in which case the caller
/// redoes those with [`large_factors`].
#[multiversion(targets("x86_64+avx2"))]
fn small_factors(exponent: &[f64], ratio: &[f64], value: &mut [f64]) -> bool {
    let mut outside = false;
    for (v, (&l, &r)) in value.iter_mut().zip(exponent.iter().zip(ratio)) {
        let (fl, far_l) = fast::exp_f64_small(l);
        let (tanh, far_r) = fast::tanh_f64_small(r);
        *v = fl * (1.0 + tanh);
        outside |= far_l | far_r;
    }
    outside
}

/// Redoes the factors of [`small_factors`]' arguments that are not small with the scalar
/// functions.
#[cold]
fn large_factors(exponent: &[f64], ratio: &[f64], value: &mut [f64]) {
    for (v, (&l, &r)) in value.iter_mut().zip(exponent.iter().zip(ratio)) {
        if fast::exp_f64_small(l).1 || fast::tanh_f64_small(r).1 {
            *v = l.fast_exp() * (1.0 + r.fast_tanh());
        }
    }
}

/// The arguments of both longitudinal groups (top, bottom) at every element: the stretches
/// of [`muscle::element_stretches`] with the curvature carried to the element.
#[multiversion(targets("x86_64+avx2"))]
fn element_arguments(
    hill: &Hill<f64>,
    levers: &[f64],
    field: &muscle::StrainField<'_, f64>,
    [top, bottom]: [&mut Arguments; LONGITUDINAL],
) {
    let n = levers.len();
    let (nu, nu_rate) = (&field.nu[..n], &field.nu_rate[..n]);
    let (kappa, kappa_rate) = (&field.kappa[..n], &field.kappa_rate[..n]);
    let (top_l, top_r) = (&mut top.exponent[..n], &mut top.ratio[..n]);
    let (bottom_l, bottom_r) = (&mut bottom.exponent[..n], &mut bottom.ratio[..n]);
    for j in 0..n {
        // `strain::kappa_at_element`, its end case apart so that the loop has no branch.
        let (k, k_rate) = if j + 1 < n {
            let next = j + 1;
            let k = strain::carried(kappa[j], kappa[next]);
            (k, strain::carried(kappa_rate[j], kappa_rate[next]))
        } else {
            (kappa[j], kappa_rate[j])
        };
        let [a, b, c, d] = arguments(hill, levers[j], (nu[j][0], k), (nu_rate[j][0], k_rate));
        (top_l[j], top_r[j], bottom_l[j], bottom_r[j]) = (a, b, c, d);
    }
}

/// The arguments of both longitudinal groups at every Voronoi point: the axial strain carried
/// to it, its own curvature.
#[multiversion(targets("x86_64+avx2"))]
fn voronoi_arguments(
    hill: &Hill<f64>,
    levers: &[f64],
    field: &muscle::StrainField<'_, f64>,
    [top, bottom]: [&mut Arguments; LONGITUDINAL],
) {
    let n = levers.len();
    let (nu, nu_rate) = (&field.nu[..n], &field.nu_rate[..n]);
    let (kappa, kappa_rate) = (&field.kappa[..n], &field.kappa_rate[..n]);
    let (top_l, top_r) = (&mut top.exponent[..n], &mut top.ratio[..n]);
    let (bottom_l, bottom_r) = (&mut bottom.exponent[..n], &mut bottom.ratio[..n]);
    for j in 0..n {
        // `strain::nu1_at_voronoi`, its end case apart.
        let (nu1, nu1_rate) = if j > 0 {
            let prev = j - 1;
            let nu1 = strain::carried(nu[prev][0], nu[j][0]);
            (nu1, strain::carried(nu_rate[prev][0], nu_rate[j][0]))
        } else {
            (nu[j][0], nu_rate[j][0])
        };
        let [a, b, c, d] = arguments(hill, levers[j], (nu1, kappa[j]), (nu1_rate, kappa_rate[j]));
        (top_l[j], top_r[j], bottom_l[j], bottom_r[j]) = (a, b, c, d);
    }
}

/// `Fl`'s exponent and `Fv`'s argument of the top, then the bottom group at a point of lever
/// arm `lever` (m), axial strain and curvature `(ν1, κ)` and their rates.
#[inline(always)]
fn arguments(
    hill: &Hill<f64>,
    lever: f64,
    (nu1, kappa): (f64, f64),
    rates: (f64, f64),
) -> [f64; 4] {
    let [top, bottom] = muscle::longitudinal_stretches(lever, nu1, kappa);
    let [top_rate, bottom_rate] = muscle::longitudinal_stretches(lever, rates.0, rates.1);
    [
        hill.length_exponent(top),
        hill.rate_ratio(top_rate),
        hill.length_exponent(bottom),
        hill.rate_ratio(bottom_rate),
    ]
}

#[cfg(test)]
mod tests {
    use controller::HillParams;

    use super::*;

    /// A deterministic stream in `[−1, 1)` (xorshift64*).
    struct Stream(u64);

    impl Stream {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let bits = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
            bits as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// The batch against the shared per-point kernels, bit for bit, on random strains whose
    /// spread `scale` sends some arguments past the small-argument range (`scale` 1) or none
    /// (`scale` 0.01), with runs of zero weight between active ones.
    #[test]
    fn batch_factors_are_the_per_point_ones_bit_for_bit() {
        let hill = Hill::new(&HillParams::default());
        let n = 60;
        let mut rng = Stream(0x9e37_79b9_7f4a_7c15);
        for scale in [0.01, 0.1, 1.0] {
            let mut draw = |base: f64, spread: f64| base + spread * scale * rng.next();
            let nu: Vec<[f64; 2]> = (0..n).map(|_| [draw(1.0, 0.5), draw(0.0, 0.3)]).collect();
            let kappa: Vec<f64> = (0..n).map(|_| draw(0.0, 20.0)).collect();
            let nu_rate: Vec<[f64; 2]> =
                (0..n).map(|_| [draw(0.0, 80.0), draw(0.0, 80.0)]).collect();
            let kappa_rate: Vec<f64> = (0..n).map(|_| draw(0.0, 2000.0)).collect();
            let elements: Vec<_> = (0..n)
                .map(|_| ElementProps {
                    muscle_lever: draw(0.006, 0.004),
                    ..ElementProps::ZERO
                })
                .collect();
            let voronoi: Vec<_> = (0..n)
                .map(|_| VoronoiProps {
                    muscle_lever: draw(0.006, 0.004),
                    ..VoronoiProps::ZERO
                })
                .collect();
            // Each kind active on two windows, apart and at either end, as muscles are.
            let weight = |j: usize, g: usize| {
                let on = (j + 7 * g) % 30 < 12 || j == n - 1;
                if on { 1.0 + j as f64 } else { 0.0 }
            };
            let element_weights: Vec<[f64; 3]> = (0..n)
                .map(|j| [weight(j, 0), weight(j, 1), weight(j, 2)])
                .collect();
            let voronoi_weights: Vec<[f64; 3]> =
                (0..n).map(|j| [weight(j, 3), weight(j, 4), 0.0]).collect();
            let field = muscle::StrainField {
                nu: &nu,
                kappa: &kappa,
                nu_rate: &nu_rate,
                kappa_rate: &kappa_rate,
            };
            let mut batch = HillBatch::new(&elements, &voronoi);
            batch.activate(&element_weights, &voronoi_weights);
            assert!(batch.active.iter().all(|runs| runs.len() >= 2));
            batch.evaluate(&hill, &field);
            for j in 0..n {
                let active = element_weights[j].map(|w| w != 0.0);
                let expect =
                    muscle::element_factors(&hill, elements[j].muscle_lever, &field, j, active);
                assert_eq!(
                    batch.element(j).map(f64::to_bits),
                    expect.map(f64::to_bits),
                    "{j}"
                );
                let active = [voronoi_weights[j][0] != 0.0, voronoi_weights[j][1] != 0.0];
                let expect =
                    muscle::voronoi_factors(&hill, voronoi[j].muscle_lever, &field, j, active);
                assert_eq!(
                    batch.voronoi(j).map(f64::to_bits),
                    expect.map(f64::to_bits),
                    "{j}"
                );
            }
        }
    }

    #[test]
    fn nothing_active_leaves_every_factor_zero() {
        let n = 10;
        let mut batch = HillBatch::new(&vec![ElementProps::ZERO; n], &vec![VoronoiProps::ZERO; n]);
        batch.activate(&vec![[1.0; 3]; n], &vec![[1.0; 3]; n]);
        let ones = vec![[1.0, 0.0]; n];
        let zeros = vec![0.0; n];
        let still = vec![[0.0; 2]; n];
        let field = muscle::StrainField {
            nu: &ones,
            kappa: &zeros,
            nu_rate: &still,
            kappa_rate: &zeros,
        };
        batch.evaluate(&Hill::new(&HillParams::default()), &field);
        assert_eq!(batch.element(3), [1.0; 3], "at rest Fl·Fv = 1");
        batch.activate(&vec![[0.0; 3]; n], &vec![[0.0; 3]; n]);
        batch.evaluate(&Hill::new(&HillParams::default()), &field);
        assert!((0..n).all(|j| batch.element(j) == [0.0; 3] && batch.voronoi(j) == [0.0; 2]));
    }
}
