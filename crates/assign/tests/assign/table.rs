//! Hand-made cases with known answers.

use pursuit_assign::{
    Cost, CostMatrix, OwnedCostMatrix, Solver, assign_with_completion, closest, solve,
};

use crate::{checked_total, flatten};

/// Solves `rows` (all of length `cols`) and checks the total, the validity of the map, and that
/// the reusable solver agrees with the allocating wrapper.
fn check<C: Cost>(rows: &[&[C]], cols: usize, expected_total: C::Wide) {
    let data = flatten(rows, cols);
    let costs = CostMatrix::new(rows.len(), cols, &data).unwrap();
    let assignment = solve(&costs);
    assert_eq!(assignment.total, expected_total, "total of {rows:?}");
    assert_eq!(
        checked_total(&costs, &assignment.row_to_col),
        expected_total
    );

    let mut row_to_col = vec![Some(usize::MAX); rows.len()];
    let total = Solver::new().solve_into(&costs, &mut row_to_col).unwrap();
    assert_eq!(total, expected_total);
    assert_eq!(
        row_to_col, assignment.row_to_col,
        "solver and wrapper disagree"
    );
}

#[test]
fn square() {
    check::<i32>(&[&[7]], 1, 7);
    check::<i32>(&[&[1, 2], &[3, 4]], 2, 5);
    check::<i32>(&[&[4, 1, 3], &[2, 0, 5], &[3, 2, 2]], 3, 5);
    // The greedy choice (row 0 takes its 1) is wrong here: it costs 1 + 100.
    check::<i32>(&[&[1, 2], &[1, 100]], 2, 3);
    check::<i64>(
        &[&[9, 2, 7, 8], &[6, 4, 3, 7], &[5, 8, 1, 8], &[7, 6, 9, 4]],
        4,
        13,
    );
}

#[test]
fn wide() {
    check::<i32>(&[&[4, 1, 3], &[2, 3, 5]], 3, 3);
    check::<i32>(&[&[5, 5, 5, 0]], 4, 0);
    check::<u32>(&[&[10, 20, 30, 1, 40], &[10, 20, 30, 1, 40]], 5, 11);
}

#[test]
fn tall() {
    check::<i32>(&[&[4, 2], &[1, 3], &[3, 3]], 2, 3);
    check::<i32>(&[&[5], &[0], &[5]], 1, 0);
    check::<u8>(&[&[9, 9], &[9, 1], &[0, 9], &[9, 9]], 2, 1);
}

#[test]
fn negative() {
    check::<i32>(&[&[-1, -2], &[-3, -4]], 2, -5);
    check::<i32>(&[&[-5, 3, 0], &[2, -7, 1]], 3, -12);
    check::<i64>(&[&[0, -1], &[-1, 0], &[-9, -9]], 2, -10);
}

#[test]
fn extreme_integers() {
    // Potentials and totals are wider than the entries, so the full range is exact.
    check::<i32>(
        &[&[i32::MAX, i32::MIN], &[i32::MIN, i32::MAX]],
        2,
        2 * i64::from(i32::MIN),
    );
    check::<i32>(
        &[&[i32::MAX, i32::MAX], &[i32::MAX, i32::MAX]],
        2,
        2 * i64::from(i32::MAX),
    );
    check::<u64>(
        &[&[u64::MAX, 0], &[u64::MAX, u64::MAX]],
        2,
        i128::from(u64::MAX),
    );
    check::<i64>(
        &[&[i64::MIN, i64::MAX], &[i64::MAX, i64::MIN]],
        2,
        2 * i128::from(i64::MIN),
    );
}

#[test]
fn floats() {
    check::<f64>(&[&[0.5, 1.5], &[1.25, 0.25]], 2, 0.75);
    check::<f64>(&[&[-0.5, 2.0, 1.0], &[3.0, -1.5, 0.0]], 3, -2.0);
    check::<f32>(&[&[1.5], &[0.5], &[2.5]], 1, 0.5);
    check::<f64>(&[&[1e300, -1e300], &[-1e300, 1e300]], 2, -2e300);
}

#[test]
fn empty() {
    check::<i32>(&[], 0, 0);
    check::<i32>(&[], 4, 0);
    check::<f64>(&[&[], &[], &[]], 0, 0.0);
    let costs = CostMatrix::<i32>::new(3, 0, &[]).unwrap();
    assert_eq!(solve(&costs).row_to_col, [None, None, None]);
}

#[test]
fn ties_are_deterministic() {
    // Every assignment of an all-equal matrix is optimal; the solver must still repeat itself.
    let data = vec![3_i32; 5 * 7];
    let costs = CostMatrix::new(5, 7, &data).unwrap();
    let first = solve(&costs);
    let mut solver = Solver::new();
    let mut row_to_col = vec![None; 5];
    for _ in 0..3 {
        solver.solve_into(&costs, &mut row_to_col).unwrap();
        assert_eq!(row_to_col, first.row_to_col);
    }
}

#[test]
fn solver_reuse_across_shapes() {
    // A warm workspace must not leak state from a larger or differently shaped problem.
    let mut solver = Solver::new();
    for (rows, cols) in [(6, 6), (2, 5), (5, 2), (1, 1), (0, 3), (6, 6), (3, 4)] {
        let owned =
            OwnedCostMatrix::from_fn(rows, cols, |r, c| ((r * 7 + c * 3) % 5) as i32).unwrap();
        let costs = owned.view();
        let mut row_to_col = vec![None; rows];
        let total = solver.solve_into(&costs, &mut row_to_col).unwrap();
        assert_eq!(row_to_col, solve(&costs).row_to_col, "{rows}×{cols}");
        assert_eq!(total, checked_total(&costs, &row_to_col));
    }
}

/// Completes `rows` and checks every row's column.
fn check_completion(rows: &[&[i32]], cols: usize, expected: &[usize]) {
    let data = flatten(rows, cols);
    let costs = CostMatrix::new(rows.len(), cols, &data).unwrap();
    let completion = assign_with_completion(&costs).unwrap();
    assert_eq!(completion.row_to_col, expected, "completion of {rows:?}");
    let total: i64 = expected
        .iter()
        .enumerate()
        .map(|(r, &c)| i64::from(costs.get(r, c)))
        .sum();
    assert_eq!(completion.total, total);
}

#[test]
fn completion() {
    check_completion(&[&[4, 1, 3], &[2, 3, 5]], 3, &[1, 0]);
    // Rows 0 and 2 both want column 0; row 2 wins it, row 0 falls back to its own cheapest.
    check_completion(&[&[1, 5], &[5, 2], &[0, 9]], 2, &[0, 1, 0]);
    // A leftover row takes the lowest of its tied minima.
    check_completion(&[&[0, 9], &[9, 0], &[4, 4]], 2, &[0, 1, 0]);
    check_completion(&[&[3], &[1], &[2]], 1, &[0, 0, 0]);
    check_completion(&[], 0, &[]);
}

#[test]
fn closest_rows() {
    let data = [3, 1, 1, 0, 5, 0, 2, 2, 2];
    let costs = CostMatrix::new(3, 3, &data).unwrap();
    assert_eq!(closest(&costs).unwrap(), [1, 0, 0]);
    let floats = [0.5, -0.5, -0.5];
    assert_eq!(
        closest(&CostMatrix::new(1, 3, &floats).unwrap()).unwrap(),
        [1]
    );
}
