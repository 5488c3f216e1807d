//! The PIL firmware's control step (the law's, and the estimator's that feeds it), in a crate
//! of its own so that it is compiled for speed (`opt-level = 3`) while the rest of the
//! firmware (the re-design, the set-up, the mailbox) is compiled for size (the `firmware`
//! profile's `opt-level = "z"`, in the workspace's `Cargo.toml`). Generic code is compiled in
//! the crate that names its types, so the step is instantiated here, at the build's grid: a
//! board calls [`step`] through `firmware_common::pil::Board`, never `Controller::step`
//! itself.
//!
//! The grid is the build's environment variable `CYBEROCTOPUS_CONTROLLER_ELEMENTS` (one of
//! `controller::GRIDS`; default [`DEFAULT_ELEMENTS`]).
#![no_std]

use controller::estimate::{Estimator, Health, Reading};
use controller::groups::LONGITUDINAL;
use controller::law::{Actuation, ArmState, Controller};
use controller::model::{Activations, Model, ModelStore, Strains};
use controller::{ArmParams, ParamError};
use firmware_common::shared_model::{BoardModel, SharedModel};

/// The controller's elements: `CYBEROCTOPUS_CONTROLLER_ELEMENTS` at build time, or
/// [`DEFAULT_ELEMENTS`].
pub const ELEMENTS: usize = match option_env!("CYBEROCTOPUS_CONTROLLER_ELEMENTS") {
    Some(n) => parse(n),
    None => DEFAULT_ELEMENTS,
};

/// The grid a board runs unless told otherwise: 25 elements (k = 4 plant elements each), the
/// choice of docs/PIL.md's grid table for its step's cost and its reach's accuracy.
pub const DEFAULT_ELEMENTS: usize = 25;

/// A decimal number, at compile time (a build with a malformed one fails).
const fn parse(text: &str) -> usize {
    let digits = text.as_bytes();
    assert!(
        !digits.is_empty(),
        "an empty CYBEROCTOPUS_CONTROLLER_ELEMENTS"
    );
    let mut n = 0;
    let mut i = 0;
    while i < digits.len() {
        let d = digits[i];
        assert!(
            d.is_ascii_digit(),
            "CYBEROCTOPUS_CONTROLLER_ELEMENTS is not a number"
        );
        n = n * 10 + (d - b'0') as usize;
        i += 1;
    }
    // One of `controller::GRIDS`: a board of another would be refused by every scenario.
    let mut known = false;
    let mut g = 0;
    while g < controller::GRIDS.len() {
        known |= controller::GRIDS[g] == n;
        g += 1;
    }
    assert!(
        known,
        "CYBEROCTOPUS_CONTROLLER_ELEMENTS must be one of controller::GRIDS"
    );
    n
}

/// The board law's model, which an anytime re-design reads in place.
static MODEL: SharedModel<f32, ELEMENTS> = SharedModel::new();

/// The board law's model store: [`MODEL`], named by its type, so that the law in static
/// storage starts all zero (in `.bss`, not an image in flash) and reads the model at a fixed
/// address.
#[derive(Clone, Copy, Debug, Default)]
pub struct StaticModel;

impl ModelStore<f32, ELEMENTS> for StaticModel {
    #[inline(always)]
    fn get(&self) -> &Model<f32, ELEMENTS> {
        MODEL.read()
    }
}

impl BoardModel<ELEMENTS> for StaticModel {
    #[allow(unsafe_code)]
    unsafe fn init(&self, params: &ArmParams) -> Result<(), ParamError> {
        // SAFETY: the caller's contract is `SharedModel::init`'s.
        unsafe { MODEL.init(params) }
    }
}

/// The board's law, in `f32` on [`StaticModel`].
pub type Law = Controller<f32, ELEMENTS, StaticModel>;

/// One control step of the grid's controller (`Controller::step`), compiled here.
#[inline(never)]
pub fn step(law: &mut Law, state: &ArmState<f32, ELEMENTS>) -> Actuation<f32> {
    law.step(state)
}

/// One period of the grid's estimator ([`Estimator::update`]): the reading in, the estimate
/// predicted to now; compiled here.
#[inline(never)]
pub fn sense(
    estimator: &mut Estimator<f32, ELEMENTS>,
    model: &Model<f32, ELEMENTS>,
    reading: &Reading<f32>,
) -> Health {
    estimator.update(model, reading)
}

/// The estimator told the law's answer ([`Estimator::actuated`]: the stretch it holds);
/// compiled here.
#[inline(never)]
pub fn actuated(
    estimator: &mut Estimator<f32, ELEMENTS>,
    model: &Model<f32, ELEMENTS>,
    activations: &Activations<f32>,
    couples: &[[f32; LONGITUDINAL]; ELEMENTS],
) {
    estimator.actuated(model, activations, couples);
}

/// A new design among the estimator's shapes ([`Estimator::set_design`]), compiled here for a
/// firmware with the anytime re-design, which runs it in the step that adopts the design
/// (measured: 55 k instructions compiled for size, 31 k with the law's target here).
#[inline(never)]
pub fn set_design(
    estimator: &mut Estimator<f32, ELEMENTS>,
    model: &Model<f32, ELEMENTS>,
    design: &Strains<f32, ELEMENTS>,
) {
    estimator.set_design(model, design);
}
