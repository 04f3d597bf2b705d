//! The reusable workspace and the entry points that solve a whole matrix.

use crate::search::{FREE, Search};
use crate::{AssignError, Cost, CostMatrix, rules};

/// A min-cost one-to-one assignment of a cost matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment<C: Cost> {
    /// For each row, its column, or `None` for the `rows - cols` rows left out when the matrix
    /// is taller than wide. Exactly `min(rows, cols)` entries are `Some`, all distinct.
    pub row_to_col: Vec<Option<usize>>,
    /// Sum of the chosen entries, in row order.
    pub total: C::Wide,
}

impl<C: Cost> Assignment<C> {
    /// The `(row, col)` pairs, by increasing row.
    pub fn pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.row_to_col
            .iter()
            .enumerate()
            .filter_map(|(row, col)| col.map(|col| (row, col)))
    }
}

/// The min-cost one-to-one assignment of `costs`, for a matrix of any shape.
///
/// Allocates a fresh [`Solver`]; a loop that solves many problems should keep one and call
/// [`Solver::solve_into`].
#[must_use]
pub fn solve<C: Cost>(costs: &CostMatrix<'_, C>) -> Assignment<C> {
    let mut row_to_col = vec![None; costs.rows()];
    let total = Solver::new()
        .solve_into(costs, &mut row_to_col)
        .expect("the output has one slot per row");
    Assignment { row_to_col, total }
}

/// A reusable workspace for min-cost assignment.
///
/// Its buffers grow to the largest problem seen and are then reused: once warm, neither
/// [`Solver::solve_into`] nor [`Solver::complete_into`] allocates.
#[derive(Debug, Clone)]
pub struct Solver<C: Cost> {
    search: Search<C::Wide>,
}

impl<C: Cost> Default for Solver<C> {
    fn default() -> Self {
        Self::new()
    }
}

impl<C: Cost> Solver<C> {
    /// An empty workspace; the first solve sizes it.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            search: Search::new(),
        }
    }

    /// Writes into `row_to_col` a min-cost one-to-one assignment of `costs` and returns its total.
    ///
    /// Exactly `min(rows, cols)` rows get a distinct column; the others get `None`. Among
    /// optimal assignments the choice depends only on the input.
    ///
    /// # Errors
    ///
    /// [`AssignError::OutputLength`] if `row_to_col.len() != costs.rows()`.
    pub fn solve_into(
        &mut self,
        costs: &CostMatrix<'_, C>,
        row_to_col: &mut [Option<usize>],
    ) -> Result<C::Wide, AssignError> {
        check_output(costs, row_to_col.len())?;
        row_to_col.fill(None);
        self.for_each_pair(costs, |row, col| row_to_col[row] = Some(col));
        let chosen = row_to_col
            .iter()
            .enumerate()
            .filter_map(|(row, col)| col.map(|col| costs.get(row, col)));
        Ok(sum(chosen))
    }

    /// Writes into `row_to_col` a column for every row and returns the total: a min-cost
    /// one-to-one assignment first and then, when rows outnumber columns, each row left out takes
    /// its own cheapest column (the lowest index on ties), shared with whoever else holds it.
    ///
    /// # Errors
    ///
    /// [`AssignError::OutputLength`] if `row_to_col.len() != costs.rows()`, and
    /// [`AssignError::NoColumns`] if the matrix has rows but no columns.
    pub fn complete_into(
        &mut self,
        costs: &CostMatrix<'_, C>,
        row_to_col: &mut [usize],
    ) -> Result<C::Wide, AssignError> {
        check_output(costs, row_to_col.len())?;
        if costs.cols() == 0 && costs.rows() > 0 {
            return Err(AssignError::NoColumns { rows: costs.rows() });
        }
        row_to_col.fill(FREE);
        self.for_each_pair(costs, |row, col| row_to_col[row] = col);
        if costs.rows() > costs.cols() {
            for (row, col) in row_to_col.iter_mut().enumerate() {
                if *col == FREE {
                    *col = rules::cheapest(costs.row(row));
                }
            }
        }
        // Every column written above is one of the matrix's.
        let (data, cols) = (costs.data(), costs.cols());
        let chosen = row_to_col
            .iter()
            .enumerate()
            .map(|(row, &col)| data[row * cols + col]);
        Ok(sum(chosen))
    }

    /// Solves `costs` with the shorter side as the algorithm's rows and reports each pair.
    ///
    /// The pairs are read off the algorithm's rows, which all hold a column, rather than off
    /// its columns, some of which are free: which ones is as good as random to the branch
    /// predictor.
    fn for_each_pair(&mut self, costs: &CostMatrix<'_, C>, mut pair: impl FnMut(usize, usize)) {
        let (rows, cols) = (costs.rows(), costs.cols());
        if costs.pairs() == 0 {
            return;
        }
        let data = costs.data();
        if rows <= cols {
            self.search
                .run(rows, cols, |row, col| data[row * cols + col]);
            for (row, col) in self.search.row_cols().enumerate() {
                pair(row, col);
            }
        } else {
            // The algorithm's rows are then the matrix's columns, and the reverse.
            self.search
                .run(cols, rows, |col, row| data[row * cols + col]);
            for (col, row) in self.search.row_cols().enumerate() {
                pair(row, col);
            }
        }
    }
}

fn check_output<C: Cost>(costs: &CostMatrix<'_, C>, len: usize) -> Result<(), AssignError> {
    if len == costs.rows() {
        Ok(())
    } else {
        Err(AssignError::OutputLength {
            rows: costs.rows(),
            len,
        })
    }
}

/// The sum in `C::Wide`, in iteration order, so that equal inputs give bitwise-equal float totals.
fn sum<C: Cost>(entries: impl Iterator<Item = C>) -> C::Wide {
    entries.fold(C::ZERO, |total, entry| total + entry.widen())
}
