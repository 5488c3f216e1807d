//! The twelve muscles (docs/MODEL.md §3): profiles, stretches and Hill's law.
//!
//! Order: LMt (top longitudinal, at `+φ_LM b`) at the four centres, then LMb (bottom, at
//! `−φ_LM b`), then TM (transverse, on the centre line). At unit activation muscle `i` adds the
//! material-frame stress
//!
//! | group | n1 (N)        | n2 | m (N·m)              |
//! |-------|---------------|----|----------------------|
//! | LMt   | `+n_mag`      | 0  | `−φ_LM n_mag`        |
//! | LMb   | `+n_mag`      | 0  | `+φ_LM n_mag`        |
//! | TM    | `−n_mag`      | 0  | 0                    |
//!
//! with `n_mag = A_m n_max Fl(ν_m) Fv(ν̇_m) exp(−½((s − s0)/σa)²)`. A positive `n1` is a
//! tension: it shortens the arm; LMt bends it counter-clockwise (κ > 0).
//!
//! All muscles of one group share their stretch `ν_m` at a point, hence their Hill factor: the
//! kernels compute three factors per point, not twelve.

use super::{geometry, strain};
use crate::groups::{GROUPS, Group, LONGITUDINAL, MUSCLES, PER_GROUP, centre_of};
use crate::math::{DIM, Vector};
use crate::{ArmParams, HillParams, Real};

/// One activation per muscle, in [0, 1], in the muscles' order (LMt 0–3, LMb 0–3, TM 0–3).
pub type Activations<T> = [T; MUSCLES];

/// Hill's law in working precision (see [`HillParams`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hill<T> {
    /// Whether `Fl·Fv` scales the force (otherwise it is 1).
    pub enabled: bool,
    /// `ν_rest`.
    pub rest_stretch: T,
    /// `1/σ`.
    pub inv_width: T,
    /// `1/ν̇_max`, s.
    pub inv_max_rate: T,
}

impl<T: Real> Hill<T> {
    /// Off, all zero (a placeholder before the model is built).
    pub const OFF: Self = Self {
        enabled: false,
        rest_stretch: T::ZERO,
        inv_width: T::ZERO,
        inv_max_rate: T::ZERO,
    };

    /// Converts validated parameters.
    pub fn new(p: &HillParams) -> Self {
        Self {
            enabled: p.enabled,
            rest_stretch: T::lit(p.rest_stretch),
            inv_width: T::one() / T::lit(p.width),
            inv_max_rate: T::one() / T::lit(p.max_rate),
        }
    }

    /// Force–length factor `Fl(ν) = e^{l(ν)}` (see [`Self::length_exponent`]), as
    /// [`Real::fast_gaussian`] of the scaled stretch.
    #[inline(always)]
    pub fn length_factor(&self, stretch: T) -> T {
        self.scaled_stretch(stretch).fast_gaussian()
    }

    /// `(ν − ν_rest)/σ`, the stretch in widths from rest.
    #[inline(always)]
    pub fn scaled_stretch(&self, stretch: T) -> T {
        (stretch - self.rest_stretch) * self.inv_width
    }

    /// `l(ν) = −½((ν − ν_rest)/σ)²`, the exponent of `Fl`.
    #[inline(always)]
    pub fn length_exponent(&self, stretch: T) -> T {
        let x = self.scaled_stretch(stretch);
        -T::lit(0.5) * x * x
    }

    /// Force–velocity factor `Fv(ν̇) = 1 + tanh(ν̇/ν̇_max)`, `ν̇` in s⁻¹.
    #[inline(always)]
    pub fn velocity_factor(&self, rate: T) -> T {
        T::one() + self.rate_ratio(rate).fast_tanh()
    }

    /// `ν̇/ν̇_max`, the argument of `Fv`'s tanh.
    #[inline(always)]
    pub fn rate_ratio(&self, rate: T) -> T {
        rate * self.inv_max_rate
    }

    /// `Fl(ν)·Fv(ν̇)`, or 1 with Hill off.
    #[inline(always)]
    pub fn factor(&self, stretch: T, rate: T) -> T {
        if self.enabled {
            self.length_factor(stretch) * self.velocity_factor(rate)
        } else {
            T::one()
        }
    }

    /// [`Self::factor`] of `G` stretches and rates at once, bit for bit, by
    /// [`Real::hill_block`].
    #[inline(always)]
    pub fn factors<const G: usize>(&self, stretch: [T; G], rate: [T; G]) -> [T; G] {
        if self.enabled {
            T::hill_block(
                stretch.map(|s| self.scaled_stretch(s)),
                rate.map(|r| self.rate_ratio(r)),
            )
        } else {
            [T::one(); G]
        }
    }

    /// `Fl(ν)` alone (the static factor, `Fv = 1`), or 1 with Hill off.
    #[inline]
    pub fn static_factor(&self, stretch: T) -> T {
        if self.enabled {
            self.length_factor(stretch)
        } else {
            T::one()
        }
    }
}

/// Force magnitudes at unit activation without Hill's factors, `A_m n_max g_i(s)` in N, of all
/// twelve muscles at rest arclength `s` (m); zero more than
/// [`MuscleParams::profile_cutoff`](crate::MuscleParams::profile_cutoff) widths from the
/// muscle's centre, so that each muscle has a compact support that the control law skips
/// outside of.
pub fn profile<T: Real>(p: &ArmParams, s: T) -> [T; MUSCLES] {
    let m = &p.muscles;
    let area = T::lit(m.area_fraction) * geometry::area_at(p, s);
    let (along, cutoff) = (s / T::lit(p.rest_length), T::lit(m.profile_cutoff));
    core::array::from_fn(|i| {
        let (max_stress, width) = match Group::of(i) {
            Group::Top | Group::Bottom => (m.longitudinal_max_stress, m.longitudinal_width),
            Group::Transverse => (m.transverse_max_stress, m.transverse_width),
        };
        let z = (along - T::lit(m.centres[centre_of(i)])) / T::lit(width);
        if z.abs() > cutoff {
            T::zero()
        } else {
            area * T::lit(max_stress) * (T::lit(-0.5) * z * z).model_exp()
        }
    })
}

/// Activation-weighted magnitudes of each group, `Σ_{i ∈ g} u_i P_i` (N), from a point's
/// [`profile`] and the activations `u`.
#[inline]
pub fn group_weights<T: Real>(profile: &[T; MUSCLES], u: &[T; MUSCLES]) -> [T; GROUPS] {
    const {
        assert!(
            GROUPS == 3 && PER_GROUP == 4,
            "the sums below are written out"
        )
    };
    // Written out, each group's muscles summed in their order from zero (the loop's
    // operations): a board compiles the re-design for size, where a loop's adapters and
    // index checks stay in it.
    let (p, a) = (profile, u);
    [
        T::zero() + p[0] * a[0] + p[1] * a[1] + p[2] * a[2] + p[3] * a[3],
        T::zero() + p[4] * a[4] + p[5] * a[5] + p[6] * a[6] + p[7] * a[7],
        T::zero() + p[8] * a[8] + p[9] * a[9] + p[10] * a[10] + p[11] * a[11],
    ]
}

/// Stretches `ν_m` of the three groups at an element, from its strains `ν = (ν1, ν2)`, the
/// curvature carried to it `κ̄` (m⁻¹) and the lever arm `φ_LM` (m).
#[inline]
pub fn element_stretches<T: Real>(lever: T, nu: Vector<T>, kappa: T) -> [T; GROUPS] {
    let [top, bottom] = longitudinal_stretches(lever, nu[0], kappa);
    [top, bottom, transverse_stretch(nu)]
}

/// The transverse group's stretch `1/|ν|` at an element of strains `ν`.
#[inline(always)]
pub fn transverse_stretch<T: Real>(nu: Vector<T>) -> T {
    transverse(nu, [T::zero(); DIM], T::fast_sqrt).0
}

/// The transverse group's stretch rate `−(ν·ν̇)/|ν|³` (s⁻¹) at an element of strains `ν` and
/// strain rates `ν̇`.
#[inline(always)]
pub fn transverse_stretch_rate<T: Real>(nu: Vector<T>, nu_rate: Vector<T>) -> T {
    transverse(nu, nu_rate, T::fast_sqrt).1
}

/// [`transverse_stretch`] and [`transverse_stretch_rate`] with the square root `sqrt`: any
/// correctly rounded one (IEEE 754's) gives the same bits, and a caller with `std` may pass one
/// the compiler vectorises, which `libm`'s is not.
#[inline(always)]
pub fn transverse<T: Real>(nu: Vector<T>, nu_rate: Vector<T>, sqrt: impl Fn(T) -> T) -> (T, T) {
    let sq = nu[0] * nu[0] + nu[1] * nu[1];
    let norm = sqrt(sq);
    let rate = -(nu[0] * nu_rate[0] + nu[1] * nu_rate[1]) / (sq * norm);
    (T::one() / norm, rate)
}

/// Stretch rates `ν̇_m` (s⁻¹) of the three groups at an element; arguments as
/// [`element_stretches`] plus their rates.
#[inline]
pub fn element_stretch_rates<T: Real>(
    lever: T,
    nu: Vector<T>,
    nu_rate: Vector<T>,
    kappa_rate: T,
) -> [T; GROUPS] {
    let [top, bottom] = longitudinal_stretches(lever, nu_rate[0], kappa_rate);
    [top, bottom, transverse_stretch_rate(nu, nu_rate)]
}

/// Stretches `ν1 ∓ φ_LM κ` of the two longitudinal groups (top, bottom) at a point, from the
/// axial strain `ν1` and the curvature `κ` there (one of them carried to the point: see
/// [`element_stretches`] and [`voronoi_factors`]) and the lever arm `φ_LM`; with the rates of
/// `ν1` and `κ`, their stretch rates.
#[inline(always)]
pub fn longitudinal_stretches<T: Real>(lever: T, nu1: T, kappa: T) -> [T; LONGITUDINAL] {
    [nu1 - lever * kappa, nu1 + lever * kappa]
}

/// The strains of a rod and their rates, over its points: `(ν1, ν2)` and `(ν̇1, ν̇2)` per
/// element, `κ` and `κ̇` (m⁻¹, s⁻¹·m⁻¹) per Voronoi point. The law's fixed-size arrays and the
/// plant's run-time-sized ones both lend themselves as one.
#[derive(Clone, Copy, Debug)]
pub struct StrainField<'a, T> {
    /// `(ν1, ν2)` per element.
    pub nu: &'a [Vector<T>],
    /// `κ` per Voronoi point, m⁻¹.
    pub kappa: &'a [T],
    /// `(ν̇1, ν̇2)` per element, s⁻¹.
    pub nu_rate: &'a [Vector<T>],
    /// `κ̇` per Voronoi point, m⁻¹·s⁻¹.
    pub kappa_rate: &'a [T],
}

/// Hill's factors `Fl(ν_m)·Fv(ν̇_m)` of the three groups at element `j` (stretches from its own
/// strains and the curvature carried to it, lever arm `lever` in m). A group whose `active`
/// entry is false gets 0 without evaluating its `exp` and `tanh` (the plant skips the groups
/// with no activation at the point).
#[inline(always)]
pub fn element_factors<T: Real>(
    hill: &Hill<T>,
    lever: T,
    field: &StrainField<'_, T>,
    j: usize,
    active: [bool; GROUPS],
) -> [T; GROUPS] {
    let (stretch, rate) = element_arguments(lever, field, j);
    gated_factors(hill, stretch, rate, active)
}

/// The three groups' stretches and stretch rates at element `j` (see [`element_factors`]).
#[inline(always)]
fn element_arguments<T: Real>(
    lever: T,
    field: &StrainField<'_, T>,
    j: usize,
) -> ([T; GROUPS], [T; GROUPS]) {
    let stretch = element_stretches(lever, field.nu[j], strain::kappa_at_element(field.kappa, j));
    let rate = element_stretch_rates(
        lever,
        field.nu[j],
        field.nu_rate[j],
        strain::kappa_at_element(field.kappa_rate, j),
    );
    (stretch, rate)
}

/// Hill's factors of the two longitudinal groups at Voronoi point `j` (the axial strain
/// carried to it, its own curvature); `active` as in [`element_factors`].
#[inline(always)]
pub fn voronoi_factors<T: Real>(
    hill: &Hill<T>,
    lever: T,
    field: &StrainField<'_, T>,
    j: usize,
    active: [bool; LONGITUDINAL],
) -> [T; LONGITUDINAL] {
    let (stretch, rate) = voronoi_arguments(lever, field, j);
    gated_factors(hill, stretch, rate, active)
}

/// The two longitudinal groups' stretches and stretch rates at Voronoi point `j` (see
/// [`voronoi_factors`]).
#[inline(always)]
fn voronoi_arguments<T: Real>(
    lever: T,
    field: &StrainField<'_, T>,
    j: usize,
) -> ([T; LONGITUDINAL], [T; LONGITUDINAL]) {
    let stretch =
        longitudinal_stretches(lever, strain::nu1_at_voronoi(field.nu, j), field.kappa[j]);
    let rate = longitudinal_stretches(
        lever,
        strain::nu1_at_voronoi(field.nu_rate, j),
        field.kappa_rate[j],
    );
    (stretch, rate)
}

/// [`element_factors`] and [`voronoi_factors`] of point `j` (all groups active) at once, bit
/// for bit, in one [`Hill::factors`] block: the control law's per-point kernel. The levers
/// are the element's and the Voronoi point's lever arms (m).
#[inline(always)]
pub fn point_factors<T: Real>(
    hill: &Hill<T>,
    (element_lever, voronoi_lever): (T, T),
    field: &StrainField<'_, T>,
    j: usize,
) -> ([T; GROUPS], [T; LONGITUDINAL]) {
    let ([et, eb, ex], [rt, rb, rx]) = element_arguments(element_lever, field, j);
    let ([vt, vb], [qt, qb]) = voronoi_arguments(voronoi_lever, field, j);
    let [a, b, c, d, e] = hill.factors([et, eb, ex, vt, vb], [rt, rb, rx, qt, qb]);
    ([a, b, c], [d, e])
}

/// `Fl·Fv` of each group from its stretch and stretch rate, 0 for the inactive ones (whose
/// `exp` and `tanh` are skipped).
#[inline(always)]
fn gated_factors<T: Real, const G: usize>(
    hill: &Hill<T>,
    stretch: [T; G],
    rate: [T; G],
    active: [bool; G],
) -> [T; G] {
    core::array::from_fn(|g| {
        if active[g] {
            hill.factor(stretch[g], rate[g])
        } else {
            T::zero()
        }
    })
}

/// At rest (no rates, `Fv = 1`): the three groups' stretches at element `j` of the strains
/// `nu`, `kappa` (the curvature carried to it), and their static Hill factors `Fl`.
#[inline(always)]
pub fn element_static<T: Real>(
    hill: &Hill<T>,
    lever: T,
    nu: &[Vector<T>],
    kappa: &[T],
    j: usize,
) -> ([T; GROUPS], [T; GROUPS]) {
    let s = element_stretches(lever, nu[j], strain::kappa_at_element(kappa, j));
    let f = [
        hill.static_factor(s[0]),
        hill.static_factor(s[1]),
        hill.static_factor(s[2]),
    ];
    (s, f)
}

/// At rest: the two longitudinal groups' stretches at Voronoi point `j` (the axial strain
/// carried to it) and their static Hill factors `Fl`.
#[inline(always)]
pub fn voronoi_static<T: Real>(
    hill: &Hill<T>,
    lever: T,
    nu: &[Vector<T>],
    kappa: &[T],
    j: usize,
) -> ([T; LONGITUDINAL], [T; LONGITUDINAL]) {
    let s = longitudinal_stretches(lever, strain::nu1_at_voronoi(nu, j), kappa[j]);
    (s, [hill.static_factor(s[0]), hill.static_factor(s[1])])
}

/// The muscles' axial stress `n1` (N) at an element from group weights and Hill factors.
#[inline]
pub fn tension<T: Real>(weights: [T; GROUPS], factors: [T; GROUPS]) -> T {
    weights[0] * factors[0] + weights[1] * factors[1] - weights[2] * factors[2]
}

/// The muscles' couple `m` (N·m) at a Voronoi point from the lever arm, the longitudinal group
/// weights and their Hill factors.
#[inline]
pub fn couple<T: Real>(lever: T, weights: [T; GROUPS], factors: [T; LONGITUDINAL]) -> T {
    lever * (weights[1] * factors[1] - weights[0] * factors[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_peaks_at_the_centre_with_the_section_force() {
        let p = ArmParams::default();
        let s = 0.4 * p.rest_length;
        let prof: [f64; MUSCLES] = profile(&p, s);
        let r = p.radius_at(s);
        let full = core::f64::consts::PI * r * r * 1e3;
        assert!((prof[1] - full).abs() < 1e-15);
        assert!((prof[9] - 1.5 * full).abs() < 1e-15);
        // One σ away: e^{-1/2}.
        let prof: [f64; MUSCLES] = profile(&p, s + 0.05 * p.rest_length);
        let r = p.radius_at(s + 0.05 * p.rest_length);
        let expect = core::f64::consts::PI * r * r * 1e3 * libm::exp(-0.5);
        assert!((prof[1] - expect).abs() < 1e-15);
    }

    /// A profile is its Gaussian up to `profile_cutoff` widths from its centre, the same in the
    /// board's model as in the plant's, and zero past it.
    #[test]
    fn profiles_are_cut_at_their_cutoff() {
        let full = ArmParams::default();
        for p in [full, full.for_board()] {
            let k = p.muscles.profile_cutoff;
            let (centre, width) = (0.4 * p.rest_length, 0.05 * p.rest_length);
            let at = |widths: f64| -> [f64; MUSCLES] { profile(&p, centre + widths * width) };
            let (inside, outside) = (at(k - 0.01), at(k + 0.01));
            let reference: [f64; MUSCLES] = profile(&full, centre + (k - 0.01) * width);
            assert!(inside[1] > 0.0 && inside[1] == reference[1], "{k} widths");
            assert_eq!(outside[1], 0.0, "{k} widths");
        }
    }

    #[test]
    fn hill_is_one_at_rest_and_off() {
        let h: Hill<f64> = Hill::new(&HillParams::default());
        assert!((h.factor(1.0, 0.0) - 1.0).abs() < 1e-15);
        // One width off rest: e^{-1/2}; shortening at ν̇_max: 1 − tanh 1.
        assert!((h.length_factor(1.2) - libm::exp(-0.5)).abs() < 1e-15);
        assert!((h.velocity_factor(-300.0) - (1.0 - libm::tanh(1.0))).abs() < 1e-15);
        let off: Hill<f64> = Hill::new(&HillParams {
            enabled: false,
            ..HillParams::default()
        });
        assert_eq!(off.factor(0.5, -100.0), 1.0);
    }

    #[test]
    fn top_muscle_bends_counter_clockwise() {
        // Couple of LMt alone is negative, so the elastic equilibrium EI κ = −m has κ > 0.
        let m = couple(0.01, [1.0, 0.0, 0.0], [1.0, 1.0]);
        assert!(m < 0.0);
        assert!(tension([1.0, 0.0, 0.0], [1.0; GROUPS]) > 0.0);
        assert!(tension([0.0, 0.0, 1.0], [1.0; GROUPS]) < 0.0);
    }
}
