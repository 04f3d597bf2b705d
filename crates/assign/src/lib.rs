//! Min-cost one-to-one assignment for rectangular cost matrices of any shape.
//!
//! The crate knows nothing about grids or agents: it takes a row-major matrix of costs and pairs
//! rows with columns. A key design decision is the algorithm and its workspace: a
//! shortest-augmenting-path Hungarian algorithm with dual potentials (the Jonker–Volgenant
//! formulation, without its initialisation heuristics), O(n²m) for an `n × m` problem with
//! `n <= m`, whose buffers live in a reusable [`Solver`] so that a hot loop solving many small
//! problems never allocates. Taller matrices are solved through their transpose, read in place.
//!
//! Costs are checked once, when a [`CostMatrix`] is built: NaN, infinities and a wrong length are
//! errors there, never a panic or a silent wrong answer later. Potentials and totals are computed
//! in a wider signed type ([`Cost::Wide`]), so integer entries cannot overflow. There is no
//! hashing and no randomness: equal inputs give equal outputs, also among ties.
//!
//! ```
//! use pursuit_assign::{CostMatrix, solve};
//!
//! let costs = [4_i32, 1, 3, 2, 3, 5];
//! let matrix = CostMatrix::new(2, 3, &costs)?;
//! let assignment = solve(&matrix);
//! assert_eq!(assignment.row_to_col, [Some(1), Some(0)]);
//! assert_eq!(assignment.total, 3_i64); // Totals of `i32` costs are `i64`.
//! # Ok::<(), pursuit_assign::AssignError>(())
//! ```

mod cost;
mod error;
mod matrix;
mod rules;
mod search;
mod solver;

pub use cost::Cost;
pub use error::AssignError;
pub use matrix::{CostMatrix, OwnedCostMatrix};
pub use rules::{Completion, assign_with_completion, closest, closest_into};
pub use solver::{Assignment, Solver, solve};
