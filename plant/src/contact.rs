//! Penalty contact of the arm with a rigid static disc (the grasp experiment, docs/MODEL.md §6.2).
//!
//! Each free node `i`, of radius `φ_i` and arm length `ℓ_i`, that overlaps the disc by
//! `δ = R + φ_i − |r_i − c| > 0` gets the outward normal force `ℓ_i·max(0, k δ − c_n v·n̂)`.
//! At equilibrium a normal load density `f` (N/m) pressing on the disc leaves a penetration
//! `δ = f/k`: with the default `k = 1e6` Pa a load of 50 N/m (far above what the muscles
//! exert) gives 0.05 mm. Only nodes are checked: between two nodes the centre line can cut a
//! disc of radius `R` by at most `Δs²/(8R)` (0.025 mm for `Δs` = 2 mm, `R` = 20 mm).
//! The stiffness limits the time step: `Δt < 2/√(kℓ/m)` (≈ 1e-4 s at `N = 100`).

use controller::math::{DIM, Vector};

/// A rigid disc fixed in the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre, m (lab frame).
    pub centre: Vector<f64>,
    /// Radius, m.
    pub radius: f64,
    /// Normal stiffness per unit length of arm, N/m² (Pa). Default [`Disc::STIFFNESS`].
    pub stiffness: f64,
    /// Normal damping per unit length of arm, N·s/m². Default [`Disc::DAMPING`].
    pub damping: f64,
}

impl Disc {
    /// The default contact stiffness per unit length, Pa: the plant's and a scenario's.
    pub const STIFFNESS: f64 = 1e6;

    /// The default contact damping per unit length, N·s/m².
    pub const DAMPING: f64 = 10.0;

    /// A disc with the default contact stiffness and damping.
    pub fn new(centre: Vector<f64>, radius: f64) -> Self {
        Self {
            centre,
            radius,
            stiffness: Self::STIFFNESS,
            damping: Self::DAMPING,
        }
    }

    /// Overlap `δ` (m, positive inside) of a node at `r` with radius `node_radius`, and the
    /// outward unit normal.
    #[inline]
    pub fn penetration(&self, r: Vector<f64>, node_radius: f64) -> (f64, Vector<f64>) {
        let d = [r[0] - self.centre[0], r[1] - self.centre[1]];
        let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let normal = if dist > 0.0 {
            [d[0] / dist, d[1] / dist]
        } else {
            [0.0, 1.0]
        };
        (self.radius + node_radius - dist, normal)
    }

    /// Contact force (N) on a node of arm length `length` at `r` moving at `v`, and its
    /// penetration (m, 0 if apart).
    #[inline]
    pub fn force(
        &self,
        r: Vector<f64>,
        v: Vector<f64>,
        node_radius: f64,
        length: f64,
    ) -> (Vector<f64>, f64) {
        let (delta, n) = self.penetration(r, node_radius);
        if delta <= 0.0 {
            return ([0.0; DIM], 0.0);
        }
        let vn = v[0] * n[0] + v[1] * n[1];
        let f = length * (self.stiffness * delta - self.damping * vn).max(0.0);
        ([f * n[0], f * n[1]], delta)
    }

    pub(crate) fn is_valid(&self) -> bool {
        self.centre.iter().all(|c| c.is_finite())
            && self.radius.is_finite()
            && self.radius > 0.0
            && self.stiffness.is_finite()
            && self.stiffness > 0.0
            && self.damping.is_finite()
            && self.damping >= 0.0
    }
}
