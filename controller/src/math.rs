//! The plane the arm lives in, in one place: what "planar" means to the rest of the stack.
//! Points and vectors are `[x, y]`; an element's orientation is its director
//! `[cos θ, sin θ]` (θ counter-clockwise from lab x); a generalised force on a segment is a
//! wrench `[f_x, f_y, τ]` (N, N, N·m, τ counter-clockwise). A spatial arm would start here.

/// Dimensions of the space the arm moves in.
pub const DIM: usize = 2;

/// Rotational degrees of freedom of an element: one angle θ in the plane (three in space).
pub const ANGLES: usize = DIM * (DIM - 1) / 2;

/// Components of a [`Wrench`]: a force's [`DIM`] and a couple's [`ANGLES`].
pub const WRENCH: usize = DIM + ANGLES;

/// A point or a vector in the plane, `[x, y]`: positions (m), velocities (m/s), forces (N),
/// and the body-frame strains `(ν1, ν2)` and stresses `(n1, n2)`.
pub type Vector<T> = [T; DIM];

/// An element's orientation, the rotation by θ, as its director `[cos θ, sin θ]`: the unit
/// vector the rotation takes lab x to, which in the plane determines it (in space a rotation
/// needs a matrix).
pub type Rotation<T> = Vector<T>;

/// A generalised force on a segment: `[f_x, f_y, τ]` (N, N, N·m).
pub type Wrench<T> = [T; WRENCH];
