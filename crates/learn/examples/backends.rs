//! Trains the same fixed small budget on every backend and reports
//! environment steps per second for each (wall clock and, on Linux, this
//! thread's CPU time, which is steadier on a shared machine), for MAPPO or
//! DQN.
//!
//! ```text
//! cargo run --release -p pursuit-learn --example backends -- [steps=40960] [spiders=4] [flies=10] [backend=ndarray|flex] [method=mappo|dqn]
//! ```

use std::time::Instant;

use pursuit_env::Scenario;
use pursuit_learn::dqn::{self, DqnConfig};
use pursuit_learn::mappo::{self, MappoConfig};
use pursuit_learn::{Backend, CurvePoint, LearnError};

/// This thread's CPU time in seconds (`/proc/thread-self/schedstat`), if readable.
fn cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut steps = 40_960u64;
    let mut spiders = 4;
    let mut flies = 10;
    let mut method = String::from("mappo");
    for arg in std::env::args().skip(1) {
        let (key, value) = arg.split_once('=').ok_or("arguments are key=value")?;
        match key {
            "steps" => steps = value.parse()?,
            "spiders" => spiders = value.parse()?,
            "flies" => flies = value.parse()?,
            "method" => method = value.to_string(),
            _ => return Err(format!("unknown argument {key}").into()),
        }
    }
    if method != "mappo" && method != "dqn" {
        return Err(format!("method is mappo or dqn, not {method}").into());
    }
    let scenario = Scenario::paper(spiders, flies)?;
    println!(
        "{method}: {spiders} spiders x {flies} flies, {steps} steps, default hyper-parameters"
    );
    for backend in Backend::ALL {
        let train = |scenario| -> Result<Vec<CurvePoint>, LearnError> {
            Ok(match method.as_str() {
                "dqn" => {
                    let config = DqnConfig {
                        backend,
                        total_steps: steps,
                        patience: 0,
                        ..DqnConfig::default()
                    }
                    .check()?;
                    dqn::train(&config, scenario, 1, &mut |_| {})?.curve
                }
                _ => {
                    let config = MappoConfig {
                        backend,
                        total_steps: steps,
                        patience: 0,
                        ..MappoConfig::default()
                    }
                    .check()?;
                    mappo::train(&config, scenario, 1, &mut |_| {})?.curve
                }
            })
        };
        let (wall, cpu) = (Instant::now(), cpu_seconds());
        let curve = train(scenario)?;
        let wall = wall.elapsed().as_secs_f64();
        let cpu = cpu.and_then(|start| Some(cpu_seconds()? - start));
        let last = curve.last().expect("at least one update");
        let t = last.timing;
        let per_cpu = cpu.map_or(String::from("n/a"), |c| {
            format!("{:.0}", last.steps as f64 / c)
        });
        println!(
            "{:8} {:7.0} steps/s wall, {per_cpu:>7} steps/s CPU | rollout {:5.2} s (inference {:5.2} s), update {:6.2} s",
            backend.name(),
            last.steps as f64 / wall,
            t.rollout_secs,
            t.inference_secs,
            t.update_secs,
        );
    }
    Ok(())
}
