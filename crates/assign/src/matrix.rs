//! Row-major cost matrices, checked once when built so that the solver can trust every entry.

use crate::{AssignError, Cost};

/// A borrowed, row-major `rows × cols` matrix of costs: entry `(r, c)` is `data[r * cols + c]`.
///
/// It can only be built through [`CostMatrix::new`], which checks the length and every entry, so
/// a solver given a `CostMatrix` never meets a NaN, an infinity or a ragged shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostMatrix<'a, C> {
    rows: usize,
    cols: usize,
    data: &'a [C],
}

impl<'a, C: Cost> CostMatrix<'a, C> {
    /// Views `data` as a `rows × cols` row-major matrix.
    ///
    /// Either dimension may be zero; the data is then empty.
    ///
    /// # Errors
    ///
    /// [`AssignError::LengthMismatch`] if `data.len() != rows * cols`,
    /// [`AssignError::TooManyEntries`] if that product overflows, and
    /// [`AssignError::NotFinite`] or [`AssignError::TooLarge`] for the first entry, in row-major
    /// order, that [`Cost::check`] rejects.
    pub fn new(rows: usize, cols: usize, data: &'a [C]) -> Result<Self, AssignError> {
        let expected = rows
            .checked_mul(cols)
            .ok_or(AssignError::TooManyEntries { rows, cols })?;
        if data.len() != expected {
            let len = data.len();
            return Err(AssignError::LengthMismatch {
                rows,
                cols,
                expected,
                len,
            });
        }
        // `cols == 0` leaves nothing to check, and `chunks_exact` needs a non-zero size.
        if cols > 0 {
            for (row, entries) in data.chunks_exact(cols).enumerate() {
                for (col, &entry) in entries.iter().enumerate() {
                    entry.check(row, col)?;
                }
            }
        }
        Ok(Self { rows, cols, data })
    }

    /// Number of rows.
    #[must_use]
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    #[must_use]
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The entries, row-major.
    #[must_use]
    pub fn data(&self) -> &'a [C] {
        self.data
    }

    /// The entries of row `row`.
    ///
    /// # Panics
    ///
    /// If `row >= self.rows()`.
    #[must_use]
    pub fn row(&self, row: usize) -> &'a [C] {
        assert!(
            row < self.rows,
            "row {row} out of a {}-row matrix",
            self.rows
        );
        &self.data[row * self.cols..(row + 1) * self.cols]
    }

    /// Entry `(row, col)`.
    ///
    /// # Panics
    ///
    /// If `row` or `col` is out of range.
    #[must_use]
    pub fn get(&self, row: usize, col: usize) -> C {
        assert!(
            col < self.cols,
            "column {col} out of a {}-column matrix",
            self.cols
        );
        self.row(row)[col]
    }

    /// `min(rows, cols)`: the number of pairs in a one-to-one assignment.
    #[must_use]
    pub fn pairs(&self) -> usize {
        self.rows.min(self.cols)
    }
}

/// An owned counterpart of [`CostMatrix`], for callers that build costs on the fly.
#[derive(Debug, Clone, PartialEq)]
pub struct OwnedCostMatrix<C> {
    rows: usize,
    cols: usize,
    data: Vec<C>,
}

impl<C: Cost> OwnedCostMatrix<C> {
    /// Takes `data` as a `rows × cols` row-major matrix, with the checks of [`CostMatrix::new`].
    ///
    /// # Errors
    ///
    /// As [`CostMatrix::new`].
    pub fn new(rows: usize, cols: usize, data: Vec<C>) -> Result<Self, AssignError> {
        CostMatrix::new(rows, cols, &data)?;
        Ok(Self { rows, cols, data })
    }

    /// Builds the matrix whose entry `(r, c)` is `cost(r, c)`, calling `cost` in row-major order.
    ///
    /// # Errors
    ///
    /// As [`CostMatrix::new`].
    pub fn from_fn(
        rows: usize,
        cols: usize,
        mut cost: impl FnMut(usize, usize) -> C,
    ) -> Result<Self, AssignError> {
        let len = rows
            .checked_mul(cols)
            .ok_or(AssignError::TooManyEntries { rows, cols })?;
        let mut data = Vec::with_capacity(len);
        for r in 0..rows {
            data.extend((0..cols).map(|c| cost(r, c)));
        }
        Self::new(rows, cols, data)
    }

    /// The borrowed view that the solvers take.
    #[must_use]
    pub fn view(&self) -> CostMatrix<'_, C> {
        // The entries were checked when `self` was built, so they are not checked again.
        CostMatrix {
            rows: self.rows,
            cols: self.cols,
            data: &self.data,
        }
    }

    /// The entries, row-major, giving the buffer back for reuse.
    #[must_use]
    pub fn into_data(self) -> Vec<C> {
        self.data
    }
}
