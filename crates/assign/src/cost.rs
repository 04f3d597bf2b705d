//! The element types a cost matrix may hold.

use std::fmt;
use std::ops::{Add, AddAssign, Sub, SubAssign};

use crate::AssignError;

/// A cost type the solver accepts: `i8`, `i16`, `i32`, `i64`, `u8`, `u16`, `u32`, `u64`, `f32`
/// and `f64`.
///
/// Potentials, reduced costs and totals are computed in the signed type [`Cost::Wide`], which is
/// wide enough that no entry the matrix accepts can overflow it: during the algorithm every
/// potential stays within twice, and every path length it computes within seven times, the
/// largest entry magnitude, and a total is a sum of at most `min(rows, cols)` entries.
///
/// | cost | `Wide` | accepted entries |
/// | --- | --- | --- |
/// | `i8` … `i32`, `u8` … `u32` | `i64` | all |
/// | `i64`, `u64` | `i128` | all |
/// | `f32` | `f64` | finite |
/// | `f64` | `f64` | finite, magnitude at most `1e300` |
///
/// The `f64` limit keeps seven times the largest entry, and the sum of up to 10⁸ entries, finite.
///
/// The trait is sealed because those guarantees depend on the pairing of each type with its
/// `Wide`.
pub trait Cost: Copy + PartialOrd + fmt::Debug + private::Sealed {
    /// Signed type of potentials, reduced costs and totals.
    type Wide: Copy
        + PartialOrd
        + fmt::Debug
        + fmt::Display
        + Add<Output = Self::Wide>
        + Sub<Output = Self::Wide>
        + AddAssign
        + SubAssign;

    /// Zero of [`Cost::Wide`].
    const ZERO: Self::Wide;

    /// A value of [`Cost::Wide`] above every reduced cost, used as "not reached yet".
    const UNREACHED: Self::Wide;

    /// The entry converted, exactly for integers, to [`Cost::Wide`].
    fn widen(self) -> Self::Wide;

    /// The entry as `f64`, for error messages.
    fn to_f64(self) -> f64;

    /// Checks that the entry, found at `row` and `col`, is one the solver accepts.
    ///
    /// # Errors
    ///
    /// [`AssignError::NotFinite`] for NaN or an infinity, [`AssignError::TooLarge`] beyond the
    /// accepted magnitude.
    fn check(self, row: usize, col: usize) -> Result<(), AssignError>;
}

mod private {
    pub trait Sealed {}
}

/// Integers: every value is accepted, because the wide type has room for all of them.
macro_rules! impl_int {
    ($wide:ty => $($t:ty),*) => {$(
        impl private::Sealed for $t {}

        impl Cost for $t {
            type Wide = $wide;
            const ZERO: $wide = 0;
            const UNREACHED: $wide = <$wide>::MAX;

            #[inline]
            fn widen(self) -> $wide {
                <$wide>::from(self)
            }

            #[inline]
            fn to_f64(self) -> f64 {
                // Only used for messages, where rounding a huge integer is harmless.
                self as f64
            }

            #[inline]
            fn check(self, _row: usize, _col: usize) -> Result<(), AssignError> {
                Ok(())
            }
        }
    )*};
}

impl_int!(i64 => i8, i16, i32, u8, u16, u32);
impl_int!(i128 => i64, u64);

/// The largest `f64` entry magnitude accepted; see the table on [`Cost`].
const F64_LIMIT: f64 = 1e300;

impl private::Sealed for f32 {}

impl Cost for f32 {
    type Wide = f64;
    const ZERO: f64 = 0.0;
    const UNREACHED: f64 = f64::INFINITY;

    #[inline]
    fn widen(self) -> f64 {
        f64::from(self)
    }

    #[inline]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }

    #[inline]
    fn check(self, row: usize, col: usize) -> Result<(), AssignError> {
        if self.is_finite() {
            Ok(())
        } else {
            let value = self.to_f64();
            Err(AssignError::NotFinite { row, col, value })
        }
    }
}

impl private::Sealed for f64 {}

impl Cost for f64 {
    type Wide = f64;
    const ZERO: f64 = 0.0;
    const UNREACHED: f64 = f64::INFINITY;

    #[inline]
    fn widen(self) -> f64 {
        self
    }

    #[inline]
    fn to_f64(self) -> f64 {
        self
    }

    #[inline]
    fn check(self, row: usize, col: usize) -> Result<(), AssignError> {
        let value = self;
        if !value.is_finite() {
            Err(AssignError::NotFinite { row, col, value })
        } else if value.abs() > F64_LIMIT {
            let limit = F64_LIMIT;
            Err(AssignError::TooLarge {
                row,
                col,
                value,
                limit,
            })
        } else {
            Ok(())
        }
    }
}
