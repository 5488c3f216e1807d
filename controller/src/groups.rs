//! How the twelve muscles are arranged (docs/MODEL.md §3): three groups of four, each group's
//! muscles centred at the same four points along the arm. Every count and index of a muscle
//! or a group is named here, so that another arrangement (a spatial arm's) changes one file.
//!
//! Order: muscle `i` is muscle `i % PER_GROUP` of group `i / PER_GROUP`, groups in
//! [`Group`]'s order (LMt 0–3, LMb 0–3, TM 0–3).

/// Muscles in each group, one at each of [`MuscleParams::centres`](crate::MuscleParams::centres).
pub const PER_GROUP: usize = 4;

/// Muscle groups: top and bottom longitudinal, transverse ([`Group`]).
pub const GROUPS: usize = 3;

/// The longitudinal groups (top and bottom), the first [`LONGITUDINAL`] of [`Group`]: the ones
/// with a lever arm, and so a couple.
pub const LONGITUDINAL: usize = 2;

/// Number of muscles.
pub const MUSCLES: usize = GROUPS * PER_GROUP;

/// A muscle group.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// Longitudinal, top (`+φ_LM b`): contracts and bends counter-clockwise.
    Top = 0,
    /// Longitudinal, bottom (`−φ_LM b`): contracts and bends clockwise.
    Bottom = 1,
    /// Transverse: squeezes the section and so extends the arm.
    Transverse = 2,
}

impl Group {
    /// The group of muscle `i` (0–3 top, 4–7 bottom, 8–11 transverse).
    pub const fn of(i: usize) -> Self {
        match Self::index_of(i) {
            0 => Self::Top,
            1 => Self::Bottom,
            _ => Self::Transverse,
        }
    }

    /// The group's index in [`Group`]'s order, `0..GROUPS`.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The index of muscle `i`'s group, `Group::of(i).index()` by arithmetic alone (a
    /// kernel's loop over the muscles keeps no branch for it).
    pub const fn index_of(i: usize) -> usize {
        i / PER_GROUP
    }
}

/// Which of its group's centres muscle `i` sits at, `0..PER_GROUP`.
pub const fn centre_of(i: usize) -> usize {
    i % PER_GROUP
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_follow_the_documented_order() {
        assert_eq!(Group::of(0), Group::Top);
        assert_eq!(Group::of(7), Group::Bottom);
        assert_eq!(Group::of(8), Group::Transverse);
        assert_eq!(Group::of(11), Group::Transverse);
        assert_eq!(Group::of(MUSCLES - 1).index(), GROUPS - 1);
        assert!((0..MUSCLES).all(|i| Group::index_of(i) == Group::of(i).index()));
        assert_eq!(Group::Bottom.index(), LONGITUDINAL - 1);
        assert_eq!((centre_of(5), centre_of(11)), (1, 3));
    }
}
