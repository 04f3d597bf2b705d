//! Every error the crate reports, and what its message says.

use pursuit_assign::{
    AssignError, CostMatrix, OwnedCostMatrix, Solver, assign_with_completion, closest, closest_into,
};

/// Checks the error and that its message contains `words`.
fn check(result: Result<impl std::fmt::Debug, AssignError>, expected: &AssignError, words: &str) {
    let error = result.expect_err("should fail");
    assert_eq!(error.to_string(), expected.to_string());
    assert!(error.to_string().contains(words), "{error} lacks {words:?}");
    assert_eq!(
        std::mem::discriminant(&error),
        std::mem::discriminant(expected)
    );
}

#[test]
fn nan_and_infinities() {
    let nan = [0.0, 1.0, 2.0, 3.0, 4.0, f64::NAN];
    check(
        CostMatrix::new(2, 3, &nan),
        &AssignError::NotFinite {
            row: 1,
            col: 2,
            value: f64::NAN,
        },
        "row 1, column 2 is NaN",
    );
    let inf = [0.0, f32::INFINITY];
    check(
        CostMatrix::new(2, 1, &inf),
        &AssignError::NotFinite {
            row: 1,
            col: 0,
            value: f64::INFINITY,
        },
        "row 1, column 0 is inf",
    );
    let neg_inf = [f64::NEG_INFINITY];
    check(
        OwnedCostMatrix::new(1, 1, neg_inf.to_vec()),
        &AssignError::NotFinite {
            row: 0,
            col: 0,
            value: f64::NEG_INFINITY,
        },
        "is -inf",
    );
    check(
        OwnedCostMatrix::from_fn(3, 3, |r, c| if (r, c) == (2, 1) { f32::NAN } else { 0.0 }),
        &AssignError::NotFinite {
            row: 2,
            col: 1,
            value: f64::NAN,
        },
        "row 2, column 1",
    );
}

#[test]
fn huge_floats() {
    let data = [1.0, -1e301];
    check(
        CostMatrix::new(1, 2, &data),
        &AssignError::TooLarge {
            row: 0,
            col: 1,
            value: -1e301,
            limit: 1e300,
        },
        "beyond the accepted magnitude 1e300",
    );
    // The same magnitude is harmless in `f32`'s wider `f64` arithmetic.
    assert!(CostMatrix::new(1, 1, &[f32::MAX]).is_ok());
}

#[test]
fn length_mismatch() {
    let data = [1, 2, 3, 4, 5];
    check(
        CostMatrix::new(2, 3, &data),
        &AssignError::LengthMismatch {
            rows: 2,
            cols: 3,
            expected: 6,
            len: 5,
        },
        "a 2×3 matrix needs 6",
    );
    check(
        CostMatrix::<i32>::new(0, 3, &data),
        &AssignError::LengthMismatch {
            rows: 0,
            cols: 3,
            expected: 0,
            len: 5,
        },
        "has 5 entries",
    );
    check(
        CostMatrix::<i32>::new(usize::MAX, 2, &[]),
        &AssignError::TooManyEntries {
            rows: usize::MAX,
            cols: 2,
        },
        "more entries than a usize",
    );
}

#[test]
fn output_length() {
    let data = [1, 2, 3, 4, 5, 6];
    let costs = CostMatrix::new(3, 2, &data).unwrap();
    let expected = AssignError::OutputLength { rows: 3, len: 2 };
    check(
        Solver::new().solve_into(&costs, &mut [None; 2]),
        &expected,
        "has 3 rows",
    );
    check(
        Solver::new().complete_into(&costs, &mut [0; 2]),
        &expected,
        "has 3 rows",
    );
    check(
        closest_into(&costs, &mut [0; 2]),
        &expected,
        "output slice has 2 entries",
    );
}

#[test]
fn rows_without_columns() {
    let costs = CostMatrix::<i32>::new(2, 0, &[]).unwrap();
    let expected = AssignError::NoColumns { rows: 2 };
    check(
        assign_with_completion(&costs),
        &expected,
        "2 rows needs a column",
    );
    check(closest(&costs), &expected, "no columns");
    check(
        Solver::new().complete_into(&costs, &mut [0; 2]),
        &expected,
        "no columns",
    );
}
