//! The matching condition (eq. 11) on the discrete points, static (`Fv = 1`):
//!
//! - element `j`: `EA_j(ν1_j − 1) + Σ_g W_g(j) s_g Fl(ν_m,g) = 0` with the LM stretches
//!   `ν1_j ∓ φ_LM κ̄_j` and the TM stretch `1/ν1_j` (`ν2_j = 0`: the muscles make no shear);
//! - Voronoi point `k`: `EI_k κ_k + φ_LM (W_b Fl(ν̄1_k + φ_LM κ_k) − W_t Fl(ν̄1_k − φ_LM κ_k)) = 0`,
//!
//! with `W_g` the α-weighted group profiles and `κ̄`, `ν̄1` carried as in [`crate::model::strain`].
//!
//! With Hill off (`Fl ≡ 1`) this is explicit (Proposition 4.2, eq. 18). With Hill on, each point's
//! equation is a scalar monotone equation in its own unknown (its derivative is at least
//! `EA − 3(W_t + W_b + W_tm)/σ·e^{−½}`, positive for any admissible muscle), bracketed because
//! `0 < Fl ≤ 1`; it is solved by Newton safeguarded by bisection. The points couple only
//! through the carried strains (a weak coupling, of relative size `φ_LM n_max/(σ E)`), which
//! Gauss–Seidel sweeps (all elements, then all Voronoi points) resolve.

use crate::model::{Model, muscle, strain};
use crate::{Real, law::Strains};

/// Sweep cap of the Gauss–Seidel iteration.
const MAX_SWEEPS: u32 = 60;
/// Iteration cap of one point's safeguarded Newton solve.
const MAX_NEWTON: u32 = 60;

/// How the matching condition was solved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MatchReport<const N: usize> {
    /// Gauss–Seidel sweeps taken (1 with Hill off).
    pub sweeps: u32,
    /// Whether the sweeps stopped changing the strains (to a few ulps).
    pub converged: bool,
    /// Per element: its last Newton solve converged.
    pub element_converged: [bool; N],
    /// Per Voronoi point: its last Newton solve converged.
    pub voronoi_converged: [bool; N],
}

impl<const N: usize> MatchReport<N> {
    /// Whether the sweeps and every point converged.
    pub fn all_converged(&self) -> bool {
        self.converged
            && self.element_converged.iter().all(|&c| c)
            && self.voronoi_converged.iter().all(|&c| c)
    }
}

/// Solves the matching condition for activations `alpha` into `out` (which also serves as the
/// starting guess: pass the rest strains or a previous design).
pub fn solve<T: Real, const N: usize>(
    model: &Model<T, N>,
    alpha: &[T; 12],
    out: &mut Strains<T, N>,
) -> MatchReport<N> {
    let mut report = MatchReport {
        sweeps: 0,
        converged: false,
        element_converged: [false; N],
        voronoi_converged: [false; N],
    };
    let hill = model.hill;
    for j in 0..N {
        out.nu[j][1] = T::zero();
    }
    if !hill.enabled {
        // Eq. (18): Fl ≡ 1, explicit.
        for j in 0..N {
            let e = &model.elements[j];
            let w = muscle::group_weights(&model.element_profiles[j], alpha);
            out.nu[j][0] = T::one() - muscle::tension(w, [T::one(); 3]) / e.axial_stiffness;
            let v = &model.voronoi[j];
            let w = muscle::group_weights(&model.voronoi_profiles[j], alpha);
            out.kappa[j] = -muscle::couple(v.muscle_lever, w, [T::one(); 2]) / v.bend_stiffness;
        }
        return MatchReport {
            sweeps: 1,
            converged: true,
            element_converged: [true; N],
            voronoi_converged: [true; N],
        };
    }
    let tol = T::default_epsilon() * T::lit(16.0);
    while report.sweeps < MAX_SWEEPS {
        report.sweeps += 1;
        let mut change = T::zero();
        for j in 0..N {
            let e = &model.elements[j];
            let w = muscle::group_weights(&model.element_profiles[j], alpha);
            let kbar = strain::kappa_at_element(&out.kappa, j);
            let lever = e.muscle_lever;
            let ea = e.axial_stiffness;
            let residual = |nu1: T| {
                let f = [
                    hill.static_factor(nu1 - lever * kbar),
                    hill.static_factor(nu1 + lever * kbar),
                    hill.static_factor(T::one() / nu1),
                ];
                let df = [
                    hill_slope(&hill, nu1 - lever * kbar, f[0]),
                    hill_slope(&hill, nu1 + lever * kbar, f[1]),
                    -hill_slope(&hill, T::one() / nu1, f[2]) / (nu1 * nu1),
                ];
                (
                    ea * (nu1 - T::one()) + muscle::tension(w, f),
                    ea + muscle::tension(w, df),
                )
            };
            let lo = T::one() - (w[0] + w[1]) / ea;
            let hi = T::one() + w[2] / ea;
            let (x, ok) = newton(residual, out.nu[j][0], lo, hi);
            change = change.max((x - out.nu[j][0]).abs());
            out.nu[j][0] = x;
            report.element_converged[j] = ok;
        }
        for k in 0..N {
            let v = &model.voronoi[k];
            let w = muscle::group_weights(&model.voronoi_profiles[k], alpha);
            let nubar = strain::nu1_at_voronoi(&out.nu, k);
            let lever = v.muscle_lever;
            let ei = v.bend_stiffness;
            let residual = |kappa: T| {
                let s = muscle::voronoi_stretches(lever, nubar, kappa);
                let f = [hill.static_factor(s[0]), hill.static_factor(s[1])];
                // d/dκ of the stretches is ∓φ_LM.
                let df = [
                    -lever * hill_slope(&hill, s[0], f[0]),
                    lever * hill_slope(&hill, s[1], f[1]),
                ];
                (
                    ei * kappa + muscle::couple(lever, w, f),
                    ei + muscle::couple(lever, w, df),
                )
            };
            let lo = -lever * w[1] / ei;
            let hi = lever * w[0] / ei;
            let (x, ok) = newton(residual, out.kappa[k], lo, hi);
            change = change.max((x - out.kappa[k]).abs() * lever.max(T::default_epsilon()));
            out.kappa[k] = x;
            report.voronoi_converged[k] = ok;
        }
        if change <= tol {
            report.converged = true;
            break;
        }
    }
    report
}

/// `dFl/dν` at `ν` given `Fl(ν)`, or 0 with Hill off.
fn hill_slope<T: Real>(hill: &muscle::Hill<T>, stretch: T, factor: T) -> T {
    if hill.enabled {
        let x = (stretch - hill.rest_stretch) * hill.inv_width;
        -factor * x * hill.inv_width
    } else {
        T::zero()
    }
}

/// Safeguarded Newton for an increasing `f` with `f(lo) ≤ 0 ≤ f(hi)`: Newton steps from
/// `start` (clamped into the bracket), bisection when a step leaves the bracket.
fn newton<T: Real>(f: impl Fn(T) -> (T, T), start: T, mut lo: T, mut hi: T) -> (T, bool) {
    if hi <= lo {
        // A degenerate bracket: no muscle acts here, the root is the bracket itself.
        let (r, _) = f(lo);
        return (lo, r.abs() <= T::default_epsilon());
    }
    let mut x = start.max(lo).min(hi);
    let eps = T::default_epsilon() * T::lit(4.0);
    for _ in 0..MAX_NEWTON {
        let (r, d) = f(x);
        if r == T::zero() {
            return (x, true);
        }
        if r < T::zero() {
            lo = x;
        } else {
            hi = x;
        }
        let mut next = x - r / d;
        let inside = d > T::zero() && next > lo && next < hi;
        if !inside {
            next = T::lit(0.5) * (lo + hi);
        }
        let step = (next - x).abs();
        x = next;
        if step <= eps * (T::one() + x.abs()) || hi - lo <= eps * (T::one() + x.abs()) {
            return (x, true);
        }
    }
    (x, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ArmParams;

    const N: usize = 50;

    fn alpha() -> [f64; 12] {
        [0.1, 0.7, 0.2, 0.0, 0.0, 0.3, 0.0, 0.4, 0.5, 0.0, 0.2, 0.6]
    }

    #[test]
    fn hill_off_is_the_explicit_eq_18() {
        let mut p = ArmParams::default();
        p.muscles.hill.enabled = false;
        let model = Model::<f64, N>::new(&p).unwrap();
        let mut w = Strains::rest();
        let report = solve(&model, &alpha(), &mut w);
        assert!(report.all_converged());
        for j in 0..N {
            let g = muscle::group_weights(&model.element_profiles[j], &alpha());
            let expect = 1.0 - (g[0] + g[1] - g[2]) / model.elements[j].axial_stiffness;
            assert!((w.nu[j][0] - expect).abs() < 1e-15);
            let g = muscle::group_weights(&model.voronoi_profiles[j], &alpha());
            let v = &model.voronoi[j];
            let expect = -v.muscle_lever * (g[1] - g[0]) / v.bend_stiffness;
            assert!((w.kappa[j] - expect).abs() <= 1e-13 * expect.abs().max(1.0));
        }
    }

    #[test]
    fn hill_on_satisfies_every_points_equation() {
        let p = ArmParams::default();
        let model = Model::<f64, N>::new(&p).unwrap();
        let mut w = Strains::rest();
        let report = solve(&model, &alpha(), &mut w);
        assert!(report.all_converged(), "{} sweeps", report.sweeps);
        assert!(report.sweeps < 20, "{} sweeps", report.sweeps);
        let hill = model.hill;
        for j in 0..N {
            let e = &model.elements[j];
            let g = muscle::group_weights(&model.element_profiles[j], &alpha());
            let kbar = strain::kappa_at_element(&w.kappa, j);
            let s = muscle::element_stretches(e.muscle_lever, w.nu[j], kbar);
            let f = core::array::from_fn(|i| hill.static_factor(s[i]));
            let r = e.axial_stiffness * (w.nu[j][0] - 1.0) + muscle::tension(g, f);
            assert!(r.abs() <= 1e-12 * e.axial_stiffness, "element {j}: {r}");
            let v = &model.voronoi[j];
            let g = muscle::group_weights(&model.voronoi_profiles[j], &alpha());
            let s = muscle::voronoi_stretches(
                v.muscle_lever,
                strain::nu1_at_voronoi(&w.nu, j),
                w.kappa[j],
            );
            let r = v.bend_stiffness * w.kappa[j]
                + muscle::couple(
                    v.muscle_lever,
                    g,
                    [hill.static_factor(s[0]), hill.static_factor(s[1])],
                );
            assert!(
                r.abs() <= 1e-12 * v.bend_stiffness * 10.0,
                "voronoi {j}: {r}"
            );
        }
        // Hill's Fl < 1 weakens the muscles: less bending than with Hill off.
        let mut off = p;
        off.muscles.hill.enabled = false;
        let model_off = Model::<f64, N>::new(&off).unwrap();
        let mut w_off = Strains::rest();
        solve(&model_off, &alpha(), &mut w_off);
        let total = |w: &Strains<f64, N>| w.kappa.iter().map(|k| k.abs()).sum::<f64>();
        assert!(total(&w) < total(&w_off));
    }
}
