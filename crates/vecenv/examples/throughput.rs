//! A fixed amount of the criterion benchmark's work (`benches/workload`,
//! which both share), timed and printed as million environment steps per
//! second, with a checksum of the last observations and rewards so that two
//! builds can be checked to do the same work.
//!
//! For A/B comparisons on a noisy host: build the example from each
//! revision, then run the two binaries alternately and compare the best and
//! the median of each.
//!
//! `cargo run --release -p pursuit-vecenv --example throughput -- \
//!     [--worlds 64] [--steps 4000000] [--repeats 3]`

use std::time::Instant;

#[path = "../benches/workload/mod.rs"]
mod workload;

use workload::Workload;

fn main() {
    let (mut worlds, mut steps, mut repeats) = (64usize, 4_000_000usize, 3usize);
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let value = args.next().and_then(|v| v.parse().ok());
        let Some(value) = value else {
            eprintln!("{flag} needs a whole number");
            std::process::exit(2);
        };
        match flag.as_str() {
            "--worlds" => worlds = value,
            "--steps" => steps = value,
            "--repeats" => repeats = value,
            other => {
                eprintln!("unknown flag {other}: --worlds N, --steps N, --repeats N");
                std::process::exit(2);
            }
        }
    }
    if worlds == 0 || repeats == 0 {
        eprintln!("--worlds and --repeats must be at least 1");
        std::process::exit(2);
    }
    let vector_steps = steps.div_ceil(worlds);
    for repeat in 0..repeats {
        let mut work = Workload::new(worlds);
        let started = Instant::now();
        for k in 0..vector_steps {
            work.step(k);
        }
        let seconds = started.elapsed().as_secs_f64();
        println!(
            "repeat {repeat}: {worlds} worlds, {} steps in {seconds:.3} s: {:.3} M steps/s (checksum {:016x})",
            vector_steps * worlds,
            (vector_steps * worlds) as f64 / seconds / 1e6,
            work.checksum(),
        );
    }
}
