//! Physical parameters of the arm and its muscles, with the paper's defaults
//! (Chang et al. 2020, Table I; docs/MODEL.md §1 and §3), and their validation.
//!
//! Parameters are plain `f64` data: they are read once, validated by [`ArmParams::validate`],
//! and turned into the working precision by the model's constructors.

use core::fmt;

use crate::Real;
use crate::groups::PER_GROUP;

/// The default [`MuscleParams::profile_cutoff`], the model's, in the plant and the host's
/// controller: 6 widths, where a profile is `e^{−18} ≈ 1.5e-8` of its peak (below single
/// precision's resolution).
pub const PROFILE_CUTOFF: f64 = 6.0;

/// The board's [`MuscleParams::profile_cutoff`] ([`ArmParams::for_board`]): 4 widths, where a
/// profile is `e^{−8} ≈ 3.4e-4` of its peak and the tails beyond hold 6e-5 of its integral. The
/// windows of a control step's muscle forces and products are a third shorter (docs/MODEL.md,
/// "Choices"); the board's law and its re-designs share it, so its law is exact at its
/// designed equilibrium.
pub const BOARD_PROFILE_CUTOFF: f64 = 4.0;

/// Geometry and material of the arm (docs/MODEL.md §1). SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmParams {
    /// Rest length `L0`, m. Default 0.20.
    pub rest_length: f64,
    /// Radius at the base `φ_base`, m. Default 0.012.
    pub base_radius: f64,
    /// Radius at the tip `φ_tip`, m; the radius tapers linearly from base to tip and may not
    /// exceed the base's. Default 0.001.
    pub tip_radius: f64,
    /// Young's modulus `E`, Pa. Default 1.0e4.
    pub youngs_modulus: f64,
    /// Shear modulus `G`, Pa (no shear correction factor). Default 20/3 · 1e3.
    pub shear_modulus: f64,
    /// Density `ρ`, kg/m³. Default 700.
    pub density: f64,
    /// The twelve muscles.
    pub muscles: MuscleParams,
}

/// The muscle model (docs/MODEL.md §3): four top longitudinal (LMt), four bottom longitudinal (LMb)
/// and four transverse (TM) muscles with Gaussian profiles centred at the same points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MuscleParams {
    /// Centres `s0 / L0` of the four muscles of each group, in (0, 1). Default 0.2, 0.4, 0.6, 0.8.
    pub centres: [f64; PER_GROUP],
    /// Maximum stress `n_max` of a longitudinal muscle, Pa. Default 1e3 (1 kPa).
    pub longitudinal_max_stress: f64,
    /// Maximum stress `n_max` of a transverse muscle, Pa. Default 1.5e3.
    pub transverse_max_stress: f64,
    /// Width `σa / L0` of a longitudinal muscle's Gaussian profile. Default 0.05.
    pub longitudinal_width: f64,
    /// Width `σa / L0` of a transverse muscle's Gaussian profile. Default 0.025.
    pub transverse_width: f64,
    /// Lever arm of the longitudinal muscles as a fraction of the local radius, `φ_LM / φ`.
    /// Default 2/3.
    pub lever_ratio: f64,
    /// Muscle area as a fraction of the local cross-section, `A_m / A`. Default 1.
    pub area_fraction: f64,
    /// Half-width of each muscle's support, in its profile's widths: the Gaussian is cut to
    /// zero beyond it, so that each muscle acts on a compact window. Default
    /// [`PROFILE_CUTOFF`]; the board's controller takes [`BOARD_PROFILE_CUTOFF`]
    /// ([`ArmParams::for_board`]).
    pub profile_cutoff: f64,
    /// Hill's force–length–velocity law.
    pub hill: HillParams,
}

/// Hill's law `Fl(ν) = exp(−½((ν − ν_rest)/σ)²)`, `Fv(ν̇) = 1 + tanh(ν̇ / ν̇_max)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HillParams {
    /// On: the muscle force is scaled by `Fl·Fv`. Off: `Fl ≡ Fv ≡ 1`. Default on.
    pub enabled: bool,
    /// Rest stretch `ν_rest` (dimensionless). Default 1.
    pub rest_stretch: f64,
    /// Width `σ` of the force–length curve (dimensionless). Default 0.2.
    pub width: f64,
    /// Stretch rate `ν̇_max` of the force–velocity curve, s⁻¹. Default 300.
    pub max_rate: f64,
}

impl Default for ArmParams {
    fn default() -> Self {
        Self {
            rest_length: 0.20,
            base_radius: 0.012,
            tip_radius: 0.001,
            youngs_modulus: 1.0e4,
            shear_modulus: 20.0e3 / 3.0,
            density: 700.0,
            muscles: MuscleParams::default(),
        }
    }
}

impl Default for MuscleParams {
    fn default() -> Self {
        Self {
            centres: [0.2, 0.4, 0.6, 0.8],
            longitudinal_max_stress: 1.0e3,
            transverse_max_stress: 1.5e3,
            longitudinal_width: 0.05,
            transverse_width: 0.025,
            lever_ratio: 2.0 / 3.0,
            area_fraction: 1.0,
            profile_cutoff: PROFILE_CUTOFF,
            hill: HillParams::default(),
        }
    }
}

impl Default for HillParams {
    fn default() -> Self {
        Self {
            enabled: true,
            rest_stretch: 1.0,
            width: 0.2,
            max_rate: 300.0,
        }
    }
}

/// Why a parameter set was rejected. Names the offending field.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ParamError {
    /// The field is NaN or infinite.
    NotFinite(&'static str),
    /// The field must be strictly positive.
    NotPositive(&'static str),
    /// The tip radius (first value, m) exceeds the base radius (second value, m).
    TipWiderThanBase(f64, f64),
    /// The field lies outside its admissible range (for example a muscle centre outside (0, 1)).
    OutOfRange(&'static str),
    /// The element count must be at least 2.
    TooFewElements(usize),
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotFinite(name) => write!(f, "parameter `{name}` is not finite"),
            Self::NotPositive(name) => write!(f, "parameter `{name}` must be positive"),
            Self::TipWiderThanBase(tip, base) => write!(
                f,
                "tip radius {tip} m is larger than the base radius {base} m (the arm tapers)"
            ),
            Self::OutOfRange(name) => write!(f, "parameter `{name}` is out of range"),
            Self::TooFewElements(n) => write!(f, "{n} elements: the rod needs at least 2"),
        }
    }
}

impl core::error::Error for ParamError {}

fn positive(name: &'static str, x: f64) -> Result<(), ParamError> {
    if !x.is_finite() {
        Err(ParamError::NotFinite(name))
    } else if x <= 0.0 {
        Err(ParamError::NotPositive(name))
    } else {
        Ok(())
    }
}

fn non_negative(name: &'static str, x: f64) -> Result<(), ParamError> {
    if !x.is_finite() {
        Err(ParamError::NotFinite(name))
    } else if x < 0.0 {
        Err(ParamError::OutOfRange(name))
    } else {
        Ok(())
    }
}

impl ArmParams {
    /// Checks every field: lengths and moduli positive and finite, a tapering (or uniform)
    /// radius, muscle centres inside the arm.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("rest_length", self.rest_length)?;
        positive("base_radius", self.base_radius)?;
        positive("tip_radius", self.tip_radius)?;
        positive("youngs_modulus", self.youngs_modulus)?;
        positive("shear_modulus", self.shear_modulus)?;
        positive("density", self.density)?;
        if self.tip_radius > self.base_radius {
            return Err(ParamError::TipWiderThanBase(
                self.tip_radius,
                self.base_radius,
            ));
        }
        self.muscles.validate()
    }

    /// The paper's arm ([`ArmParams::default`]) with both muscle groups' `n_max` scaled by
    /// `strength` ([`MuscleParams::scaled`]) and Hill's law on or off: the controller's model
    /// of a scenario, on the host and on a board alike.
    pub fn nominal(strength: f64, hill: bool) -> Self {
        Self::nominal_in::<f64>(strength, hill)
    }

    /// [`ArmParams::nominal`] with the strength applied in precision `T`
    /// ([`MuscleParams::scaled_in`]): a board's, whose FPU is single precision.
    pub fn nominal_in<T: Real>(strength: f64, hill: bool) -> Self {
        let mut arm = Self::default();
        arm.muscles = arm.muscles.scaled_in::<T>(strength);
        arm.muscles.hill.enabled = hill;
        arm
    }

    /// This arm as a board's controller models it: its muscle profiles cut at
    /// [`BOARD_PROFILE_CUTOFF`] widths (the model's at [`PROFILE_CUTOFF`]), so that each
    /// muscle's window of a control step is a third shorter.
    pub fn for_board(mut self) -> Self {
        self.muscles.profile_cutoff = BOARD_PROFILE_CUTOFF;
        self
    }

    /// Radius `φ(s) = φ_base + (φ_tip − φ_base)·s/L0` at rest arclength `s` (m), in m, in the
    /// precision of `s`.
    pub fn radius_at<T: Real>(&self, s: T) -> T {
        let (base, tip) = (T::lit(self.base_radius), T::lit(self.tip_radius));
        base + (tip - base) * s / T::lit(self.rest_length)
    }
}

impl MuscleParams {
    /// These muscles with both groups' maximum stresses `n_max` scaled by `strength` (1: as
    /// they are).
    pub fn scaled(self, strength: f64) -> Self {
        self.scaled_in::<f64>(strength)
    }

    /// [`MuscleParams::scaled`] with the product taken in precision `T`: in `f32` each
    /// stress is its `f32` value times the strength's, rounded once more (a board's model
    /// holds them in `f32` in any case), without `f64` arithmetic.
    pub fn scaled_in<T: Real>(self, strength: f64) -> Self {
        let scale = |stress: f64| (T::lit(stress) * T::lit(strength)).to_f64();
        Self {
            longitudinal_max_stress: scale(self.longitudinal_max_stress),
            transverse_max_stress: scale(self.transverse_max_stress),
            ..self
        }
    }

    /// Checks every field (see [`ArmParams::validate`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        for &c in &self.centres {
            if !c.is_finite() {
                return Err(ParamError::NotFinite("muscles.centres"));
            }
            if c <= 0.0 || c >= 1.0 {
                return Err(ParamError::OutOfRange("muscles.centres"));
            }
        }
        non_negative(
            "muscles.longitudinal_max_stress",
            self.longitudinal_max_stress,
        )?;
        non_negative("muscles.transverse_max_stress", self.transverse_max_stress)?;
        positive("muscles.longitudinal_width", self.longitudinal_width)?;
        positive("muscles.transverse_width", self.transverse_width)?;
        non_negative("muscles.lever_ratio", self.lever_ratio)?;
        if self.lever_ratio > 1.0 {
            return Err(ParamError::OutOfRange("muscles.lever_ratio"));
        }
        positive("muscles.area_fraction", self.area_fraction)?;
        if self.area_fraction > 1.0 {
            return Err(ParamError::OutOfRange("muscles.area_fraction"));
        }
        positive("muscles.profile_cutoff", self.profile_cutoff)?;
        self.hill.validate()
    }
}

impl HillParams {
    /// Checks every field (see [`ArmParams::validate`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("muscles.hill.rest_stretch", self.rest_stretch)?;
        positive("muscles.hill.width", self.width)?;
        positive("muscles.hill.max_rate", self.max_rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let p = ArmParams::default();
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(
            (p.rest_length, p.base_radius, p.tip_radius),
            (0.2, 0.012, 0.001)
        );
        assert_eq!(p.muscles.longitudinal_max_stress, 1e3);
        assert!(p.muscles.hill.enabled);
    }

    #[test]
    fn each_bad_field_is_rejected_by_name() {
        let base = ArmParams::default();
        let cases: [(ArmParams, ParamError); 11] = [
            (
                ArmParams {
                    rest_length: 0.0,
                    ..base
                },
                ParamError::NotPositive("rest_length"),
            ),
            (
                ArmParams {
                    base_radius: f64::NAN,
                    ..base
                },
                ParamError::NotFinite("base_radius"),
            ),
            (
                ArmParams {
                    tip_radius: -1e-3,
                    ..base
                },
                ParamError::NotPositive("tip_radius"),
            ),
            (
                ArmParams {
                    youngs_modulus: f64::INFINITY,
                    ..base
                },
                ParamError::NotFinite("youngs_modulus"),
            ),
            (
                ArmParams {
                    shear_modulus: -1.0,
                    ..base
                },
                ParamError::NotPositive("shear_modulus"),
            ),
            (
                ArmParams {
                    density: 0.0,
                    ..base
                },
                ParamError::NotPositive("density"),
            ),
            (
                ArmParams {
                    tip_radius: 0.02,
                    ..base
                },
                ParamError::TipWiderThanBase(0.02, 0.012),
            ),
            (
                ArmParams {
                    muscles: MuscleParams {
                        centres: [0.2, 0.4, 0.6, 1.2],
                        ..base.muscles
                    },
                    ..base
                },
                ParamError::OutOfRange("muscles.centres"),
            ),
            (
                ArmParams {
                    muscles: MuscleParams {
                        profile_cutoff: 0.0,
                        ..base.muscles
                    },
                    ..base
                },
                ParamError::NotPositive("muscles.profile_cutoff"),
            ),
            (
                ArmParams {
                    muscles: MuscleParams {
                        profile_cutoff: f64::NAN,
                        ..base.muscles
                    },
                    ..base
                },
                ParamError::NotFinite("muscles.profile_cutoff"),
            ),
            (
                ArmParams {
                    muscles: MuscleParams {
                        hill: HillParams {
                            width: 0.0,
                            ..base.muscles.hill
                        },
                        ..base.muscles
                    },
                    ..base
                },
                ParamError::NotPositive("muscles.hill.width"),
            ),
        ];
        for (params, expected) in cases {
            assert_eq!(params.validate(), Err(expected));
        }
    }

    #[test]
    fn a_uniform_rod_is_allowed() {
        let p = ArmParams {
            tip_radius: 0.012,
            ..ArmParams::default()
        };
        assert_eq!(p.validate(), Ok(()));
    }
}
