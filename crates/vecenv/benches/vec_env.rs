//! Environment steps per second of [`pursuit_vecenv::VecEnv`] at 4 spiders ×
//! 10 flies under the `paper` rules, as the Python binding's `VecEnv.step`
//! runs it (see `workload`). One thread; the throughput is environment
//! steps (one per world per vector step).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

mod workload;

use workload::{TABLE, Workload};

fn bench_vec_env(c: &mut Criterion) {
    let mut group = c.benchmark_group("vec_env_4x10");
    for envs in [64, 1024] {
        let mut work = Workload::new(envs);
        group.throughput(Throughput::Elements((TABLE * envs) as u64));
        group.bench_function(format!("{envs}_worlds"), |b| {
            b.iter(|| {
                for k in 0..TABLE {
                    work.step(k);
                }
                black_box(&work.obs);
            });
        });
        // Read once, outside the timing: the same figure as the example's.
        black_box(work.checksum());
    }
    group.finish();
}

criterion_group!(benches, bench_vec_env);
criterion_main!(benches);
