//! GAE against hand-computed values, with an episode end of each kind.

use pursuit_env::Status;
use pursuit_learn::common::buffer::{BufferShape, RolloutBuffer};
use pursuit_learn::common::gae::{GaeColumn, gae};

const GAMMA: f32 = 0.5;
const LAMBDA: f32 = 0.5;
const REWARDS: [f32; 5] = [1.0, 0.0, 2.0, 1.0, 0.0];
const VALUES: [f32; 5] = [0.5, 1.0, 0.0, 1.0, 0.5];
const STATUS: [Status; 5] = [
    Status::Running,
    Status::Terminated,
    Status::Running,
    Status::Truncated,
    Status::Running,
];
/// The value of the final observation of the episode truncated at step 3.
const TRUNCATED_FINAL: f32 = 2.0;
/// The value of the observation after the rollout.
const BOOTSTRAP: f32 = 1.0;

/// By hand, backwards with γλ = 0.25:
/// - t=4: δ = 0 + 0.5·1.0 − 0.5 = 0 → A = 0
/// - t=3 (truncated: bootstrap from the final observation, no carry):
///   δ = 1 + 0.5·2.0 − 1.0 = 1 → A = 1
/// - t=2: δ = 2 + 0.5·V(s3)=0.5·1.0 − 0 = 2.5 → A = 2.5 + 0.25·1 = 2.75
/// - t=1 (terminated: no bootstrap, no carry): δ = 0 − 1.0 → A = −1
/// - t=0: δ = 1 + 0.5·1.0 − 0.5 = 1 → A = 1 + 0.25·(−1) = 0.75
const ADVANTAGES: [f32; 5] = [0.75, -1.0, 2.75, 1.0, 0.0];
const RETURNS: [f32; 5] = [1.25, 0.0, 2.75, 2.0, 0.5];

fn check(advantages: &[f32], returns: &[f32]) {
    for t in 0..5 {
        assert!(
            (advantages[t] - ADVANTAGES[t]).abs() < 1e-6,
            "A[{t}]: {advantages:?}"
        );
        assert!(
            (returns[t] - RETURNS[t]).abs() < 1e-6,
            "R[{t}]: {returns:?}"
        );
    }
}

#[test]
fn gae_matches_a_hand_computed_column() {
    // The terminated step's next value is never read: put garbage there.
    let next_values = [VALUES[1], 99.0, VALUES[3], TRUNCATED_FINAL, BOOTSTRAP];
    let column = GaeColumn {
        rewards: &REWARDS,
        values: &VALUES,
        next_values: &next_values,
        status: &STATUS,
    };
    let (mut advantages, mut returns) = ([0.0; 5], [0.0; 5]);
    gae(column, GAMMA, LAMBDA, &mut advantages, &mut returns);
    check(&advantages, &returns);
}

#[test]
fn the_buffer_fills_next_values_and_keeps_truncation_bootstraps() {
    let mut buffer = RolloutBuffer::new(BufferShape {
        horizon: 5,
        envs: 1,
        spiders: 1,
        values: 1,
        agent_len: 1,
        global_len: 1,
    });
    buffer.rewards.copy_from_slice(&REWARDS);
    buffer.values.copy_from_slice(&VALUES);
    buffer.status.copy_from_slice(&STATUS);
    // What the collector writes for a truncation, before the fill.
    buffer.next_values[3] = TRUNCATED_FINAL;
    buffer.fill_next_values(&[BOOTSTRAP]);
    buffer.compute_advantages(GAMMA, LAMBDA);
    check(&buffer.advantages, &buffer.returns);
}
