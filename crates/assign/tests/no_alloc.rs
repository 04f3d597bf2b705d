//! A warm `Solver` allocates nothing: its own binary, because it replaces the global allocator.

use pursuit_assign::{CostMatrix, OwnedCostMatrix, Solver, closest_into};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn matrix(rows: usize, cols: usize, seed: usize) -> OwnedCostMatrix<i32> {
    OwnedCostMatrix::from_fn(rows, cols, |r, c| {
        ((r * 31 + c * 17 + seed * 7) % 23) as i32
    })
    .unwrap()
}

/// One test only: the counter is global, so a second test running beside it would be counted.
#[test]
fn warm_solver_does_not_allocate() {
    // Guards against a counter that is not installed.
    let probe = Region::new(GLOBAL);
    drop(std::hint::black_box(vec![0_u8; 16]));
    assert_eq!(probe.change().allocations, 1);

    let shapes = [(4, 10), (10, 4), (7, 7), (1, 9), (9, 1), (0, 5), (5, 0)];
    let matrices: Vec<_> = shapes
        .iter()
        .zip(1..)
        .map(|(&(r, c), seed)| matrix(r, c, seed))
        .collect();
    let views: Vec<CostMatrix<'_, i32>> = matrices.iter().map(OwnedCostMatrix::view).collect();
    let mut solver = Solver::new();
    let mut one_to_one = [None; 10];
    let mut complete = [0; 10];
    // One pass over every shape sizes every buffer.
    for costs in &views {
        let rows = costs.rows();
        solver.solve_into(costs, &mut one_to_one[..rows]).unwrap();
        if costs.cols() > 0 {
            solver.complete_into(costs, &mut complete[..rows]).unwrap();
        }
    }

    let region = Region::new(GLOBAL);
    for _ in 0..3 {
        for costs in &views {
            let rows = costs.rows();
            solver.solve_into(costs, &mut one_to_one[..rows]).unwrap();
            if costs.cols() > 0 {
                solver.complete_into(costs, &mut complete[..rows]).unwrap();
                closest_into(costs, &mut complete[..rows]).unwrap();
            }
        }
    }
    let stats = region.change();
    assert_eq!(stats.allocations + stats.reallocations, 0, "{stats:?}");
}
