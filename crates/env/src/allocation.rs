//! Task allocation (SPEC section 3): which free fly each spider is assigned.
//!
//! The cost of spider `i` for free fly `j` is their Manhattan distance at the
//! start of the step. The solving itself is `pursuit-assign`'s, which knows
//! nothing about grids; this module only builds the matrix and maps columns
//! back to fly identities.

use pursuit_assign::{CostMatrix, Solver, closest_into};
use serde::{Deserialize, Serialize};

use crate::state::{Cell, State};

/// How spiders are assigned to free flies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AllocationRule {
    /// The min-cost one-to-one assignment of spiders to free flies; with more
    /// spiders than free flies, the spiders left over take their closest fly.
    Hungarian,
    /// Every spider takes its closest free fly (ties: lowest fly identity).
    Closest,
}

impl AllocationRule {
    /// The rule's name in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            AllocationRule::Hungarian => "hungarian",
            AllocationRule::Closest => "closest",
        }
    }
}

/// Reusable buffers for computing allocations without allocating per step.
#[derive(Clone, Debug, Default)]
pub struct Allocator {
    solver: Solver<i32>,
    costs: Vec<i32>,
    /// One entry per fly: the free flies' identities first.
    free: Vec<usize>,
    /// One entry per fly: the free flies' cells first, in the order of `free`.
    cells: Vec<Cell>,
    columns: Vec<usize>,
}

impl Allocator {
    /// An empty allocator; its buffers grow on first use.
    pub fn new() -> Allocator {
        Allocator::default()
    }

    /// Writes each spider's allocated fly into `out` (one entry per spider);
    /// every entry is `None` when no fly is free.
    pub fn allocate(&mut self, state: &State, rule: AllocationRule, out: &mut [Option<usize>]) {
        assert_eq!(out.len(), state.spiders.len(), "allocation buffer");
        // The free flies and their cells, compacted without a branch on
        // which flies are free (as good as random to the branch predictor):
        // every fly is written at the next place, which only a free one keeps.
        let flies = state.flies.len();
        if self.free.len() != flies {
            self.free.resize(flies, 0);
            self.cells.resize(flies, Cell::new(0, 0));
        }
        let mut count = 0;
        for (j, (&cell, &active)) in state.flies.iter().zip(&state.active).enumerate() {
            self.free[count] = j;
            self.cells[count] = cell;
            count += usize::from(active);
        }
        if count == 0 {
            out.fill(None);
            return;
        }
        let cells = &self.cells[..count];
        self.costs.resize(state.spiders.len() * count, 0);
        for (row, spider) in self.costs.chunks_exact_mut(count).zip(&state.spiders) {
            for (cost, &fly) in row.iter_mut().zip(cells) {
                *cost = spider.manhattan(fly) as i32;
            }
        }
        let matrix = CostMatrix::new(state.spiders.len(), count, &self.costs)
            .expect("the matrix is built to its shape");
        self.columns.resize(state.spiders.len(), 0);
        let solved = match rule {
            AllocationRule::Hungarian => self
                .solver
                .complete_into(&matrix, &mut self.columns)
                .map(drop),
            AllocationRule::Closest => closest_into(&matrix, &mut self.columns),
        };
        solved.expect("the matrix has a column for every free fly and a row per spider");
        for (slot, &column) in out.iter_mut().zip(&self.columns) {
            *slot = Some(self.free[column]);
        }
    }
}
