//! Assignment rules built on the solver: completion of leftover rows, and the greedy closest.

use crate::{AssignError, Cost, CostMatrix, Solver};

/// An assignment in which every row has a column, as made by [`assign_with_completion`].
#[derive(Debug, Clone, PartialEq)]
pub struct Completion<C: Cost> {
    /// For each row, its column.
    pub row_to_col: Vec<usize>,
    /// Sum of the chosen entries, in row order.
    pub total: C::Wide,
}

/// Gives every row a column: a min-cost one-to-one assignment, then each row it leaves out
/// (only when rows outnumber columns) takes its own cheapest column, the lowest index on ties.
///
/// A loop should keep a [`Solver`] and call [`Solver::complete_into`], which does not allocate.
///
/// # Errors
///
/// [`AssignError::NoColumns`] if the matrix has rows but no columns.
pub fn assign_with_completion<C: Cost>(
    costs: &CostMatrix<'_, C>,
) -> Result<Completion<C>, AssignError> {
    let mut row_to_col = vec![0; costs.rows()];
    let total = Solver::new().complete_into(costs, &mut row_to_col)?;
    Ok(Completion { row_to_col, total })
}

/// Writes every row's cheapest column into `row_to_col`, the lowest index on ties; rows may share.
///
/// # Errors
///
/// [`AssignError::OutputLength`] if `row_to_col.len() != costs.rows()`, and
/// [`AssignError::NoColumns`] if the matrix has rows but no columns.
pub fn closest_into<C: Cost>(
    costs: &CostMatrix<'_, C>,
    row_to_col: &mut [usize],
) -> Result<(), AssignError> {
    let rows = costs.rows();
    if row_to_col.len() != rows {
        return Err(AssignError::OutputLength {
            rows,
            len: row_to_col.len(),
        });
    }
    if costs.cols() == 0 && rows > 0 {
        return Err(AssignError::NoColumns { rows });
    }
    for (row, col) in row_to_col.iter_mut().enumerate() {
        *col = cheapest(costs.row(row));
    }
    Ok(())
}

/// Every row's cheapest column, the lowest index on ties; rows may share a column.
///
/// # Errors
///
/// [`AssignError::NoColumns`] if the matrix has rows but no columns.
pub fn closest<C: Cost>(costs: &CostMatrix<'_, C>) -> Result<Vec<usize>, AssignError> {
    let mut row_to_col = vec![0; costs.rows()];
    closest_into(costs, &mut row_to_col)?;
    Ok(row_to_col)
}

/// Index of the first minimum of a non-empty row.
pub(crate) fn cheapest<C: Cost>(row: &[C]) -> usize {
    debug_assert!(!row.is_empty());
    let mut best = 0;
    for (col, &cost) in row.iter().enumerate().skip(1) {
        // Strictly smaller, so that ties stay with the lowest index; entries are never NaN.
        if cost < row[best] {
            best = col;
        }
    }
    best
}
