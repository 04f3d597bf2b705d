//! The one error type of the crate.

/// Everything that can go wrong when building a cost matrix or solving an assignment.
///
/// Each message names the offending entry or the sizes involved, so that a caller can report it
/// without further context.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AssignError {
    /// The data slice does not have `rows * cols` entries.
    #[error("cost data has {len} entries, but a {rows}×{cols} matrix needs {expected}")]
    LengthMismatch {
        /// Rows announced.
        rows: usize,
        /// Columns announced.
        cols: usize,
        /// `rows * cols`.
        expected: usize,
        /// Entries actually given.
        len: usize,
    },

    /// `rows * cols` does not fit in `usize`.
    #[error("a {rows}×{cols} matrix has more entries than a usize can count")]
    TooManyEntries {
        /// Rows announced.
        rows: usize,
        /// Columns announced.
        cols: usize,
    },

    /// A floating-point cost is NaN or infinite.
    #[error("cost at row {row}, column {col} is {value}, but costs must be finite")]
    NotFinite {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The entry, widened to `f64`.
        value: f64,
    },

    /// A floating-point cost is so large that potentials or the total could overflow to infinity.
    #[error(
        "cost at row {row}, column {col} is {value:e}, beyond the accepted magnitude {limit:e}"
    )]
    TooLarge {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The entry, widened to `f64`.
        value: f64,
        /// The largest accepted magnitude for this cost type.
        limit: f64,
    },

    /// The caller's output slice does not have one slot per matrix row.
    #[error("the output slice has {len} entries, but the matrix has {rows} rows")]
    OutputLength {
        /// Rows of the matrix, hence the length the slice needs.
        rows: usize,
        /// Length of the slice given.
        len: usize,
    },

    /// Every row must get a column, but there are rows and no columns.
    #[error("each of the {rows} rows needs a column, but the matrix has no columns")]
    NoColumns {
        /// Rows of the matrix.
        rows: usize,
    },
}
