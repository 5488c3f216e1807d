//! Sections, stiffnesses, masses and inertias of the discrete tapered rod (docs/MODEL.md §1–2).
//!
//! Each quantity is evaluated pointwise at its own index space's rest arclength, so that the
//! plant (run-time element count) and the controller (compile-time count) agree exactly.

use core::f64::consts::PI;

use crate::{ArmParams, ParamError, Real};

/// Per-element properties. Element `j` is centred at `s = (j + ½)Δs`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementProps<T> {
    /// Rest arclength of the centre, m.
    pub s: T,
    /// Radius `φ(s)`, m.
    pub radius: T,
    /// Axial stiffness `EA`, N.
    pub axial_stiffness: T,
    /// Shear stiffness `GA`, N (no shear correction factor).
    pub shear_stiffness: T,
    /// Rotational inertia `ρIΔs`, kg·m².
    pub inertia: T,
    /// Lever arm of the longitudinal muscles `φ_LM(s)`, m.
    pub muscle_lever: T,
}

impl<T: Real> ElementProps<T> {
    /// All zero (a placeholder before the model is built).
    pub const ZERO: Self = Self {
        s: T::ZERO,
        radius: T::ZERO,
        axial_stiffness: T::ZERO,
        shear_stiffness: T::ZERO,
        inertia: T::ZERO,
        muscle_lever: T::ZERO,
    };
}

/// Per-Voronoi-point properties. Point `k` sits at `s = kΔs`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoronoiProps<T> {
    /// Rest arclength, m.
    pub s: T,
    /// Domain (rest) length `D_k`: `Δs` inside, `Δs/2` at the clamp, m.
    pub length: T,
    /// `1/D_k`, m⁻¹.
    pub inv_length: T,
    /// Bending stiffness `EI`, N·m².
    pub bend_stiffness: T,
    /// Lever arm of the longitudinal muscles `φ_LM(s)`, m.
    pub muscle_lever: T,
}

impl<T: Real> VoronoiProps<T> {
    /// All zero (a placeholder before the model is built).
    pub const ZERO: Self = Self {
        s: T::ZERO,
        length: T::ZERO,
        inv_length: T::ZERO,
        bend_stiffness: T::ZERO,
        muscle_lever: T::ZERO,
    };
}

/// Per-free-node properties. Free node `i` is node `i + 1`, at `s = (i + 1)Δs`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeProps<T> {
    /// Rest arclength, m.
    pub s: T,
    /// Radius `φ(s)`, m (the contact radius).
    pub radius: T,
    /// Lumped mass `ρAΔs/2` from each neighbouring element, kg.
    pub mass: T,
    /// Length of arm the node stands for (`Δs` inside, `Δs/2` at the tip), m; densities of
    /// force on the node are its force divided by this length.
    pub length: T,
}

impl<T: Real> NodeProps<T> {
    /// All zero (a placeholder before the model is built).
    pub const ZERO: Self = Self {
        s: T::ZERO,
        radius: T::ZERO,
        mass: T::ZERO,
        length: T::ZERO,
    };
}

/// Checks that a rod of `n` elements can be built.
pub fn check_elements(n: usize) -> Result<(), ParamError> {
    if n < 2 {
        Err(ParamError::TooFewElements(n))
    } else {
        Ok(())
    }
}

// Every quantity is computed in the working precision `T` from the parameters, each rounded
// once: a board's FPU is single precision, and `f64` arithmetic there is soft-float code. In
// `f64` the operations are those the parameters' own precision had, in the same order, so the
// host's model is the same to the bit.

/// Element rest length `Δs = L0 / n`, m.
pub fn rest_length<T: Real>(p: &ArmParams, n: usize) -> T {
    T::lit(p.rest_length) / T::count(n)
}

/// Rest arclength of element `j`'s centre, m.
pub fn element_s<T: Real>(p: &ArmParams, n: usize, j: usize) -> T {
    (T::count(j) + T::lit(0.5)) * rest_length(p, n)
}

/// Rest arclength of Voronoi point `k`, m.
pub fn voronoi_s<T: Real>(p: &ArmParams, n: usize, k: usize) -> T {
    T::count(k) * rest_length(p, n)
}

/// Rest arclength of free node `i` (node `i + 1`), m.
pub fn node_s<T: Real>(p: &ArmParams, n: usize, i: usize) -> T {
    T::count(i + 1) * rest_length(p, n)
}

/// Cross-section area `A = πφ²` at rest arclength `s` (m), m².
pub fn area_at<T: Real>(p: &ArmParams, s: T) -> T {
    let r = p.radius_at(s);
    T::lit(PI) * r * r
}

/// Second moment `I = πφ⁴/4` at `s`, m⁴.
fn second_moment_at<T: Real>(p: &ArmParams, s: T) -> T {
    let r = p.radius_at(s);
    T::lit(PI) * r * r * r * r / T::lit(4.0)
}

/// Properties of element `j` of an `n`-element rod.
pub fn element_props<T: Real>(p: &ArmParams, n: usize, j: usize) -> ElementProps<T> {
    let s = element_s(p, n, j);
    let area = area_at(p, s);
    ElementProps {
        s,
        radius: p.radius_at(s),
        axial_stiffness: T::lit(p.youngs_modulus) * area,
        shear_stiffness: T::lit(p.shear_modulus) * area,
        inertia: T::lit(p.density) * second_moment_at(p, s) * rest_length(p, n),
        muscle_lever: T::lit(p.muscles.lever_ratio) * p.radius_at(s),
    }
}

/// Properties of Voronoi point `k` of an `n`-element rod.
pub fn voronoi_props<T: Real>(p: &ArmParams, n: usize, k: usize) -> VoronoiProps<T> {
    let s = voronoi_s(p, n, k);
    let ds: T = rest_length(p, n);
    let length = if k == 0 { T::lit(0.5) * ds } else { ds };
    VoronoiProps {
        s,
        length,
        inv_length: T::one() / length,
        bend_stiffness: T::lit(p.youngs_modulus) * second_moment_at(p, s),
        muscle_lever: T::lit(p.muscles.lever_ratio) * p.radius_at(s),
    }
}

/// Properties of free node `i` of an `n`-element rod.
pub fn node_props<T: Real>(p: &ArmParams, n: usize, i: usize) -> NodeProps<T> {
    let ds: T = rest_length(p, n);
    let s = node_s(p, n, i);
    let (half, density) = (T::lit(0.5), T::lit(p.density));
    // Node i + 1 touches element i and, unless it is the tip, element i + 1.
    let mut mass = half * density * area_at(p, element_s(p, n, i)) * ds;
    let mut length = half * ds;
    if i + 1 < n {
        mass += half * density * area_at(p, element_s(p, n, i + 1)) * ds;
        length += half * ds;
    }
    NodeProps {
        s,
        radius: p.radius_at(s),
        mass,
        length,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masses_add_up_to_the_rod_less_the_clamped_half_element() {
        let p = ArmParams::default();
        let n = 100;
        let total: f64 = (0..n).map(|i| node_props::<f64>(&p, n, i).mass).sum();
        let ds: f64 = rest_length(&p, n);
        let elements: f64 = (0..n)
            .map(|j| p.density * area_at(&p, element_s::<f64>(&p, n, j)) * ds)
            .sum();
        let clamped = 0.5 * p.density * area_at(&p, element_s::<f64>(&p, n, 0)) * ds;
        assert!((total - (elements - clamped)).abs() < 1e-15);
    }

    #[test]
    fn voronoi_domains_cover_the_arm_less_half_a_tip_element() {
        let p = ArmParams::default();
        let n = 50;
        let cover: f64 = (0..n).map(|k| voronoi_props::<f64>(&p, n, k).length).sum();
        let ds: f64 = rest_length(&p, n);
        assert!((cover - (p.rest_length - 0.5 * ds)).abs() < 1e-15);
    }

    #[test]
    fn taper_is_linear_from_base_to_tip() {
        let p = ArmParams::default();
        assert_eq!(p.radius_at(0.0), p.base_radius);
        assert!((p.radius_at(p.rest_length) - p.tip_radius).abs() < 1e-15);
        let e: ElementProps<f64> = element_props(&p, 10, 9);
        assert!((e.radius - p.radius_at(0.19)).abs() < 1e-15);
    }
}
