//! Properties against brute force over all injective maps, for every shape up to 7×7.

use proptest::prelude::*;
use pursuit_assign::{Cost, CostMatrix, Solver, assign_with_completion, closest, solve};

use crate::checked_total;

/// The least total over all injective maps from the shorter side into the longer one.
fn brute_force<C: Cost>(costs: &CostMatrix<'_, C>) -> C::Wide {
    let (rows, cols) = (costs.rows(), costs.cols());
    // Enumerating maps from the shorter side keeps 7×1 as cheap as 1×7.
    let entry = |short: usize, long: usize| {
        if rows <= cols {
            costs.get(short, long)
        } else {
            costs.get(long, short)
        }
    };
    let mut taken = vec![false; rows.max(cols)];
    best_from(0, rows.min(cols), &entry, &mut taken).expect("at least one map")
}

fn best_from<C: Cost>(
    short: usize,
    shorts: usize,
    entry: &impl Fn(usize, usize) -> C,
    taken: &mut [bool],
) -> Option<C::Wide> {
    if short == shorts {
        return Some(C::ZERO);
    }
    let mut best: Option<C::Wide> = None;
    for long in 0..taken.len() {
        if taken[long] {
            continue;
        }
        taken[long] = true;
        if let Some(rest) = best_from(short + 1, shorts, entry, taken) {
            let total = entry(short, long).widen() + rest;
            if best.is_none_or(|b| total < b) {
                best = Some(total);
            }
        }
        taken[long] = false;
    }
    best
}

/// A shape from 1×1 to 7×7 with entries drawn from `entry`.
fn matrix<C: Cost>(
    entry: impl Strategy<Value = C> + Clone,
) -> impl Strategy<Value = (usize, usize, Vec<C>)> {
    (1..=7_usize, 1..=7_usize).prop_flat_map(move |(rows, cols)| {
        (
            Just(rows),
            Just(cols),
            proptest::collection::vec(entry.clone(), rows * cols),
        )
    })
}

/// Integer entries: few distinct values, for many ties, and the full `i32` range, for overflow.
fn int_entry() -> impl Strategy<Value = i32> + Clone {
    prop_oneof![0..4_i32, -20..20_i32, any::<i32>()]
}

/// Float entries: ordinary values, ties, and magnitudes up to the accepted limit.
fn float_entry() -> impl Strategy<Value = f64> + Clone {
    prop_oneof![
        -100.0..100.0_f64,
        (0..4_i32).prop_map(f64::from),
        -1e300..1e300_f64
    ]
}

/// Checks the one-to-one solution of an exact (integer) problem.
fn check_exact<C: Cost>(costs: &CostMatrix<'_, C>)
where
    C::Wide: PartialEq,
{
    let assignment = solve(costs);
    assert_eq!(
        checked_total(costs, &assignment.row_to_col),
        assignment.total
    );
    assert_eq!(assignment.total, brute_force(costs));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn integer_solution_is_optimal((rows, cols, data) in matrix(int_entry())) {
        check_exact(&CostMatrix::new(rows, cols, &data).unwrap());
    }

    #[test]
    fn i64_solution_is_optimal((rows, cols, data) in matrix(any::<i64>())) {
        check_exact(&CostMatrix::new(rows, cols, &data).unwrap());
    }

    #[test]
    fn float_solution_is_optimal((rows, cols, data) in matrix(float_entry())) {
        let costs = CostMatrix::new(rows, cols, &data).unwrap();
        let assignment = solve(&costs);
        // The same entries summed in the same order: the totals agree to the bit.
        prop_assert_eq!(checked_total(&costs, &assignment.row_to_col), assignment.total);
        let best = brute_force(&costs);
        // Rounding is relative to the entries, which may be far larger than the total.
        let scale: f64 = data.iter().map(|c| c.abs()).sum();
        prop_assert!((assignment.total - best).abs() <= 1e-9 * (1.0 + scale),
            "solver {} against brute force {}", assignment.total, best);
    }

    #[test]
    fn solver_is_deterministic((rows, cols, data) in matrix(int_entry())) {
        let costs = CostMatrix::new(rows, cols, &data).unwrap();
        let fresh = solve(&costs);
        // A warm workspace that just solved something else must give the same answer.
        let mut solver = Solver::new();
        let other: Vec<i32> = data.iter().rev().copied().collect();
        let mut row_to_col = vec![None; rows];
        solver.solve_into(&CostMatrix::new(rows, cols, &other).unwrap(), &mut row_to_col).unwrap();
        let total = solver.solve_into(&costs, &mut row_to_col).unwrap();
        prop_assert_eq!(row_to_col, fresh.row_to_col);
        prop_assert_eq!(total, fresh.total);
    }

    #[test]
    fn completion_follows_the_rule((rows, cols, data) in matrix(int_entry())) {
        let costs = CostMatrix::new(rows, cols, &data).unwrap();
        let one_to_one = solve(&costs);
        let completion = assign_with_completion(&costs).unwrap();
        prop_assert_eq!(completion.row_to_col.len(), rows);
        let mut total = 0_i64;
        for (row, &col) in completion.row_to_col.iter().enumerate() {
            prop_assert!(col < cols);
            match one_to_one.row_to_col[row] {
                // The one-to-one part is the optimal assignment, checked above by brute force.
                Some(assigned) => prop_assert_eq!(col, assigned),
                // A leftover row sits at the first minimum of its own row.
                None => {
                    let entries = costs.row(row);
                    prop_assert!(entries.iter().all(|&c| entries[col] <= c));
                    prop_assert!(entries[..col].iter().all(|&c| entries[col] < c));
                }
            }
            total += i64::from(costs.get(row, col));
        }
        prop_assert_eq!(completion.total, total);
        if rows <= cols {
            prop_assert_eq!(completion.total, one_to_one.total);
        }
    }

    #[test]
    fn closest_is_first_row_minimum((rows, cols, data) in matrix(float_entry())) {
        let costs = CostMatrix::new(rows, cols, &data).unwrap();
        let chosen = closest(&costs).unwrap();
        prop_assert_eq!(chosen.len(), rows);
        for (row, &col) in chosen.iter().enumerate() {
            let entries = costs.row(row);
            prop_assert!(entries.iter().all(|&c| entries[col] <= c));
            prop_assert!(entries[..col].iter().all(|&c| entries[col] < c));
        }
    }
}
