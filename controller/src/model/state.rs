//! The arm's state and strains as the controller and the design hold them, sized at compile
//! time (see the crate docs for the index spaces).

use crate::Real;
use crate::math::Vector;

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
        positions: [[T::ZERO; 2]; N],
        velocities: [[T::ZERO; 2]; N],
        thetas: [T::ZERO; N],
        omegas: [T::ZERO; N],
    };

    /// Whether every entry is finite. `v·0` is 0 for a finite `v` and NaN otherwise, so a sum
    /// of them is 0 exactly when every entry is: one multiply-add an entry and no branch (on a
    /// Cortex-M4F the test and branch of each entry cost 2,000 instructions more a step).
    pub fn is_finite(&self) -> bool {
        let zero = T::zero();
        let mut sum = zero;
        for values in [
            self.positions.as_flattened(),
            self.velocities.as_flattened(),
            &self.thetas,
            &self.omegas,
        ] {
            for &v in values {
                sum += v * zero;
            }
        }
        sum == zero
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
        nu: [[T::ZERO; 2]; N],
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
