//! The work the criterion benchmark (`benches/vec_env.rs`) and the
//! fixed-work example (`examples/throughput.rs`) both time: the Python
//! binding's `VecEnv.step` at 4 spiders × 10 flies under the `paper` rules,
//! one thread. One vector step is `VecEnv::advance` with the shaped
//! Hungarian reward and auto-reset, then every spider's actor observation
//! written environment-major; the joint actions are drawn up front.

use pursuit_env::{Action, ObsConfig, Preset, Scenario, Status};
use pursuit_reward::RewardConfig;
use pursuit_vecenv::{EpisodeStats, Exec, Final, Layout, VecEnv, View};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Joint actions drawn up front and cycled through.
pub const TABLE: usize = 64;

/// `envs` worlds, their action table and their buffers.
pub struct Workload {
    venv: VecEnv,
    table: Vec<Vec<Action>>,
    rewards: Vec<f32>,
    status: Vec<Status>,
    /// The observations after the last vector step.
    pub obs: Vec<f32>,
    last: Vec<f32>,
    finished: Vec<EpisodeStats>,
}

impl Workload {
    /// `envs` freshly reset worlds (seed 0) and their actions (seed 0).
    pub fn new(envs: usize) -> Workload {
        let scenario = Scenario::new(Preset::Paper.rules(), 4, 10).expect("4 × 10 fits 10 × 10");
        let venv = VecEnv::new(
            scenario,
            ObsConfig::default(),
            RewardConfig::default(),
            envs,
            0,
        )
        .expect("a valid world");
        let n = scenario.spiders();
        let len = venv.view_len(View::Agent);
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let table = (0..TABLE)
            .map(|_| {
                (0..envs * n)
                    .map(|_| Action::MOVES[rng.random_range(0..4)])
                    .collect()
            })
            .collect();
        Workload {
            venv,
            table,
            rewards: vec![0.0; envs * n],
            status: vec![Status::Running; envs],
            obs: vec![0.0; envs * n * len],
            last: vec![0.0; envs * n * len],
            finished: Vec::new(),
        }
    }

    /// Vector step `k` (with the table's `k mod TABLE`-th joint action).
    pub fn step(&mut self, k: usize) {
        self.finished.clear();
        let last = Final::Spiders {
            view: View::Agent,
            layout: Layout::EnvMajor,
            out: &mut self.last,
        };
        self.venv
            .advance(
                &self.table[k % TABLE],
                &mut self.rewards,
                &mut self.status,
                last,
                &mut self.finished,
                Exec::Sequential,
            )
            .expect("valid actions");
        self.venv.write_spiders(
            View::Agent,
            Layout::EnvMajor,
            Exec::Sequential,
            &mut self.obs,
        );
    }

    /// A hash of the last observations and rewards, to check that two
    /// builds did the same work.
    pub fn checksum(&self) -> u64 {
        self.obs
            .iter()
            .chain(&self.rewards)
            .fold(0u64, |h, v| h.rotate_left(5) ^ u64::from(v.to_bits()))
    }
}
