//! Cross-check against the established `pathfinding::kuhn_munkres`.

use pathfinding::kuhn_munkres::kuhn_munkres;
use pathfinding::matrix::Matrix;
use proptest::prelude::*;
use pursuit_assign::{CostMatrix, solve};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::checked_total;

/// The least total by `kuhn_munkres`, which maximises weights and needs rows ≤ cols: costs are
/// negated, and a tall matrix is given transposed.
fn reference(rows: usize, cols: usize, data: &[i32]) -> i64 {
    let negated = |r: usize, c: usize| -i64::from(data[r * cols + c]);
    let weights = if rows <= cols {
        Matrix::from_fn(rows, cols, |(r, c)| negated(r, c))
    } else {
        Matrix::from_fn(cols, rows, |(c, r)| negated(r, c))
    };
    -kuhn_munkres(&weights).0
}

fn check(rows: usize, cols: usize, data: &[i32]) {
    let costs = CostMatrix::new(rows, cols, data).unwrap();
    let assignment = solve(&costs);
    assert_eq!(
        checked_total(&costs, &assignment.row_to_col),
        assignment.total
    );
    assert_eq!(
        assignment.total,
        reference(rows, cols, data),
        "{rows}×{cols}: {data:?}"
    );
}

proptest! {
    #[test]
    fn matches_kuhn_munkres(
        (rows, cols, data) in (1..=12_usize, 1..=12_usize).prop_flat_map(|(rows, cols)| {
            (Just(rows), Just(cols), proptest::collection::vec(-1000..1000_i32, rows * cols))
        })
    ) {
        check(rows, cols, &data);
    }
}

#[test]
fn matches_kuhn_munkres_on_benchmark_shapes() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (rows, cols, range) in [
        (4, 10, 20),
        (10, 4, 20),
        (30, 50, 1000),
        (50, 30, 1000),
        (50, 50, 1000),
        (60, 60, 3),
    ] {
        for _ in 0..20 {
            let data: Vec<i32> = (0..rows * cols)
                .map(|_| rng.random_range(0..range))
                .collect();
            check(rows, cols, &data);
        }
    }
}
