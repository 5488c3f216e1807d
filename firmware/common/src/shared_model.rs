//! The law's model in static storage of its own, which the law and a board's background
//! re-design both read: the re-design then needs no copy of it (`Model<f32, 25>` is 3.9 KB).
//!
//! The model is written only by a set-up ([`SharedModel::init`]), which a board makes only
//! while no re-design runs on it ([`crate::pil::Board::with_anytime`]'s contract); otherwise
//! everyone reads it.

use core::cell::UnsafeCell;

use controller::model::{Model, ModelStore};
use controller::{ArmParams, ParamError, Real};

/// A [`Model`] the law holds by reference ([`controller::law::Controller::holding`]) and a
/// background re-design reads at the same time.
pub struct SharedModel<T, const N: usize>(UnsafeCell<Model<T, N>>);

// SAFETY: the model is written only through `init`, whose callers guarantee that no one reads
// it meanwhile; otherwise it is only read.
#[allow(unsafe_code)]
unsafe impl<T: Sync, const N: usize> Sync for SharedModel<T, N> {}

impl<T: Real, const N: usize> SharedModel<T, N> {
    /// An empty model ([`Model::EMPTY`], a `const fn` for static storage).
    pub const fn new() -> Self {
        Self(UnsafeCell::new(Model::EMPTY))
    }

    /// The model, to read.
    #[inline(always)]
    pub fn read(&self) -> &Model<T, N> {
        // SAFETY: a write (`SharedModel::init`) happens only while no reference from here is
        // alive (its callers' contract).
        #[allow(unsafe_code)]
        unsafe {
            &*self.0.get()
        }
    }

    /// Builds the model in place for validated parameters ([`Model::init`]); on error it is
    /// left unchanged.
    ///
    /// # Safety
    /// No reference to the model ([`SharedModel::read`]) is alive while it runs: no re-design
    /// runs on it, and the law does not step.
    #[allow(unsafe_code)]
    pub unsafe fn init(&self, params: &ArmParams) -> Result<(), ParamError> {
        // SAFETY: no one else reads the model meanwhile (the caller's contract).
        unsafe { (*self.0.get()).init(params) }
    }
}

impl<T: Real, const N: usize> Default for SharedModel<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

/// Where a board's law keeps its model: the law and an anytime re-design read it
/// ([`ModelStore::get`]), a set-up rebuilds it.
pub trait BoardModel<const N: usize>: ModelStore<f32, N> {
    /// Builds the model in place for validated parameters; on error it is left unchanged.
    ///
    /// # Safety
    /// As [`SharedModel::init`]: no reference to the model is alive while it runs.
    #[allow(unsafe_code)]
    unsafe fn init(&self, params: &ArmParams) -> Result<(), ParamError>;
}

impl<const N: usize> BoardModel<N> for &SharedModel<f32, N> {
    #[allow(unsafe_code)]
    unsafe fn init(&self, params: &ArmParams) -> Result<(), ParamError> {
        // SAFETY: the caller's contract is `SharedModel::init`'s.
        unsafe { SharedModel::init(self, params) }
    }
}

impl<T: Real, const N: usize> ModelStore<T, N> for &SharedModel<T, N> {
    #[inline(always)]
    fn get(&self) -> &Model<T, N> {
        self.read()
    }
}
