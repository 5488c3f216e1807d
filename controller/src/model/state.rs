//! The arm's state and strains as the controller and the design hold them, sized at compile
//! time (see the crate docs for the index spaces).

use crate::Real;
use crate::math::{DIM, Vector};

/// A measured state of the arm (see the crate docs for the index spaces). `#[repr(C)]`: its
/// four arrays in order, no padding, so that a message can carry it as bytes.
#[derive(Clone, Debug, PartialEq)]
#[repr(C)]
pub struct ArmState<T, const N: usize> {
    /// Free-node positions, m (lab frame, base at the origin).
    pub positions: [Vector<T>; N],
    /// Free-node velocities, m/s.
    pub velocities: [Vector<T>; N],
    /// Element angles θ, rad (counter-clockwise from lab x).
    pub thetas: [T; N],
    /// Element angular velocities, rad/s.
    pub omegas: [T; N],
}

impl<T: Real, const N: usize> ArmState<T, N> {
    /// All zero: every node at the base, at rest (a placeholder for static storage).
    pub const ZERO: Self = Self {
        positions: [[T::ZERO; DIM]; N],
        velocities: [[T::ZERO; DIM]; N],
        thetas: [T::ZERO; N],
        omegas: [T::ZERO; N],
    };

    /// Whether every entry is finite ([`Real::all_finite`] of each array: no test and branch
    /// an entry).
    pub fn is_finite(&self) -> bool {
        T::all_finite(self.positions.as_flattened())
            && T::all_finite(self.velocities.as_flattened())
            && T::all_finite(&self.thetas)
            && T::all_finite(&self.omegas)
    }
}

/// Desired strains `w^d`: `(ν1d, ν2d)` per element and `κd` (m⁻¹) per Voronoi point.
#[derive(Clone, Debug, PartialEq)]
pub struct Strains<T, const N: usize> {
    /// `(ν1, ν2)` per element.
    pub nu: [Vector<T>; N],
    /// `κ` per Voronoi point, m⁻¹.
    pub kappa: [T; N],
}

impl<T: Real, const N: usize> Strains<T, N> {
    /// All zero (a placeholder for static storage; not a physical state).
    pub const ZERO: Self = Self {
        nu: [[T::ZERO; DIM]; N],
        kappa: [T::ZERO; N],
    };

    /// The rest strains (straight, unstretched).
    pub fn rest() -> Self {
        Self {
            nu: [[T::one(), T::zero()]; N],
            kappa: [T::zero(); N],
        }
    }

    /// Sets the rest strains in place.
    pub fn set_rest(&mut self) {
        self.nu.fill([T::one(), T::zero()]);
        self.kappa.fill(T::zero());
    }
}
