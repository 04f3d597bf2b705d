//! Time per solve of our reusable solver, our allocating `solve`, and `pathfinding::kuhn_munkres`,
//! one criterion group per shape so that the three read side by side.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pathfinding::kuhn_munkres::kuhn_munkres;
use pathfinding::matrix::Matrix;
use pursuit_assign::{CostMatrix, Solver, solve};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Distinct matrices cycled through, so that no single lucky instance sets the time.
const POOL: usize = 64;

struct Shape {
    rows: usize,
    cols: usize,
    /// Costs are drawn from `0..range`: Manhattan-like distances for the small shapes.
    range: i32,
}

fn pool(shape: &Shape, seed: u64) -> Vec<Vec<i32>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..POOL)
        .map(|_| {
            (0..shape.rows * shape.cols)
                .map(|_| rng.random_range(0..shape.range))
                .collect()
        })
        .collect()
}

/// The same problem as `kuhn_munkres` wants it: negated costs, since it maximises, and rows ≤ cols,
/// so a tall matrix (10×4) is handed over transposed (4×10); that transpose is done here, outside
/// the timing, while our solver transposes inside it.
fn weights(shape: &Shape, data: &[i32]) -> Matrix<i64> {
    let negated = |r: usize, c: usize| -i64::from(data[r * shape.cols + c]);
    if shape.rows <= shape.cols {
        Matrix::from_fn(shape.rows, shape.cols, |(r, c)| negated(r, c))
    } else {
        Matrix::from_fn(shape.cols, shape.rows, |(c, r)| negated(r, c))
    }
}

fn bench(c: &mut Criterion) {
    let shapes = [
        Shape {
            rows: 4,
            cols: 10,
            range: 20,
        },
        Shape {
            rows: 10,
            cols: 4,
            range: 20,
        },
        Shape {
            rows: 50,
            cols: 50,
            range: 1000,
        },
    ];
    for (seed, shape) in (1..).zip(&shapes) {
        let data = pool(shape, seed);
        let matrices: Vec<CostMatrix<'_, i32>> = data
            .iter()
            .map(|d| CostMatrix::new(shape.rows, shape.cols, d).unwrap())
            .collect();
        let reference: Vec<Matrix<i64>> = data.iter().map(|d| weights(shape, d)).collect();

        let mut group = c.benchmark_group(format!("{}x{}", shape.rows, shape.cols));
        let mut solver = Solver::new();
        let mut row_to_col = vec![None; shape.rows];
        let mut next = 0;
        group.bench_function("solver_solve_into", |b| {
            b.iter(|| {
                next = (next + 1) % POOL;
                solver
                    .solve_into(black_box(&matrices[next]), &mut row_to_col)
                    .unwrap()
            });
        });
        group.bench_function("solve", |b| {
            b.iter(|| {
                next = (next + 1) % POOL;
                solve(black_box(&matrices[next]))
            });
        });
        group.bench_function("pathfinding_kuhn_munkres", |b| {
            b.iter(|| {
                next = (next + 1) % POOL;
                kuhn_munkres(black_box(&reference[next]))
            });
        });
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
