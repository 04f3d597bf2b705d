//! The replay buffer: layout, wraparound and per-learner sampling.

use pursuit_env::SimRng;
use pursuit_learn::common::replay::{ReplayBatch, ReplayBuffer, ReplayShape, StepBatch};
use rand::SeedableRng;

/// Pushes one step of one environment for two learners whose transition is
/// tagged `tag` (learner `g`'s reward is `tag + 100 g`, its observation
/// `[tag, g]`, its next observation `[−tag, g]`).
fn push(buffer: &mut ReplayBuffer, tag: f32, terminal: bool) {
    let obs = [tag, 0.0, tag, 1.0];
    let next = [-tag, 0.0, -tag, 1.0];
    buffer.push(StepBatch {
        obs: &obs,
        actions: &[tag as u8 % 4, (tag as u8 + 1) % 4],
        rewards: &[tag, tag + 100.0],
        next_obs: &next,
        terminal: &[terminal],
    });
}

fn buffer(capacity: usize) -> ReplayBuffer {
    ReplayBuffer::new(ReplayShape {
        capacity,
        groups: 2,
        obs_len: 2,
    })
}

#[test]
fn a_full_buffer_overwrites_its_oldest_transitions() {
    let mut buffer = buffer(3);
    assert!(buffer.is_empty());
    for tag in 1..=5 {
        push(&mut buffer, tag as f32, tag == 4);
    }
    assert_eq!(buffer.len(), 3);
    let mut batch = ReplayBatch::default();
    buffer.sample(200, &mut SimRng::seed_from_u64(1), &mut batch);
    let mut seen: Vec<f32> = batch.rewards[..200].to_vec();
    seen.sort_by(f32::total_cmp);
    seen.dedup();
    assert_eq!(seen, [3.0, 4.0, 5.0], "only the newest three remain");
}

#[test]
fn every_sampled_row_is_one_consistent_transition() {
    let mut buffer = buffer(8);
    for tag in 1..=6 {
        push(&mut buffer, tag as f32, tag % 3 == 0);
    }
    let mut batch = ReplayBatch::default();
    buffer.sample(50, &mut SimRng::seed_from_u64(2), &mut batch);
    assert_eq!(batch.size, 50);
    for g in 0..2 {
        for b in 0..50 {
            let row = g * 50 + b;
            let tag = batch.obs[row * 2];
            assert_eq!(batch.obs[row * 2 + 1], g as f32, "learner {g}'s own rows");
            assert_eq!(batch.next_obs[row * 2], -tag);
            assert_eq!(batch.rewards[row], tag + 100.0 * g as f32);
            assert_eq!(batch.actions[row], i64::from((tag as u8 + g as u8) % 4));
            assert_eq!(batch.terminal[row], (tag as u32).is_multiple_of(3));
        }
    }
    // The learners draw their rows independently.
    let tags = |g: usize| {
        (0..50)
            .map(|b| batch.obs[(g * 50 + b) * 2])
            .collect::<Vec<_>>()
    };
    assert_ne!(tags(0), tags(1));
}

#[test]
fn several_environments_per_step_are_stored_in_order() {
    let mut buffer = ReplayBuffer::new(ReplayShape {
        capacity: 4,
        groups: 1,
        obs_len: 1,
    });
    // One learner, three environments: observations [G = 1, R = 3, 1].
    buffer.push(StepBatch {
        obs: &[1.0, 2.0, 3.0],
        actions: &[0, 1, 2],
        rewards: &[10.0, 20.0, 30.0],
        next_obs: &[1.5, 2.5, 3.5],
        terminal: &[false, true, false],
    });
    assert_eq!(buffer.len(), 3);
    let mut batch = ReplayBatch::default();
    buffer.sample(100, &mut SimRng::seed_from_u64(3), &mut batch);
    for b in 0..100 {
        let obs = batch.obs[b];
        assert_eq!(batch.rewards[b], obs * 10.0);
        assert_eq!(batch.next_obs[b], obs + 0.5);
        assert_eq!(batch.actions[b], obs as i64 - 1);
        assert_eq!(batch.terminal[b], obs == 2.0);
    }
}
