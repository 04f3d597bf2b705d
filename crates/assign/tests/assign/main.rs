//! Integration tests, in one binary so that the dependencies are linked once.

mod brute_force;
mod errors;
mod pathfinding;
mod table;

use pursuit_assign::{Cost, CostMatrix};

/// Test matrices are written as rows; an empty list of rows is a `0 × cols` matrix.
pub fn flatten<C: Cost>(rows: &[&[C]], cols: usize) -> Vec<C> {
    assert!(
        rows.iter().all(|row| row.len() == cols),
        "ragged test matrix"
    );
    rows.concat()
}

/// Checks that `row_to_col` is an injective partial map with exactly `min(rows, cols)` pairs, and
/// returns the sum of its entries computed independently of the solver.
pub fn checked_total<C: Cost>(costs: &CostMatrix<'_, C>, row_to_col: &[Option<usize>]) -> C::Wide {
    assert_eq!(row_to_col.len(), costs.rows());
    let mut taken = vec![false; costs.cols()];
    let mut total = C::ZERO;
    let mut pairs = 0;
    for (row, col) in row_to_col.iter().enumerate() {
        if let Some(col) = *col {
            assert!(
                col < costs.cols(),
                "row {row} got column {col}, out of range"
            );
            assert!(!taken[col], "column {col} is used twice");
            taken[col] = true;
            total += costs.get(row, col).widen();
            pairs += 1;
        }
    }
    assert_eq!(
        pairs,
        costs.rows().min(costs.cols()),
        "wrong number of pairs"
    );
    total
}
