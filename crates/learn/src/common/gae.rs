//! Generalised advantage estimation (Schulman et al., 2016) over one column
//! of a rollout: one critic output of one environment, in time order.

use pursuit_env::Status;

/// One column of a rollout, every slice in time order and of equal length.
#[derive(Clone, Copy, Debug)]
pub struct GaeColumn<'a> {
    /// Reward of each step.
    pub rewards: &'a [f32],
    /// `V(s_t)`: the critic's value of the observation the step acted on.
    pub values: &'a [f32],
    /// The value of the observation that followed each step: `V(s_{t+1})`
    /// while the episode runs, `V` of the final observation where it was
    /// truncated, anything where it terminated (never read).
    pub next_values: &'a [f32],
    /// How the episode stood after each step.
    pub status: &'a [Status],
}

/// Writes `advantages[t] = Σ_k (γλ)^k δ_{t+k}` and `returns = advantages + values`,
/// with `δ_t = r_t + γ·V(next)·[not terminated] − V(s_t)`.
///
/// The recursion stops at every episode end: after a termination the next
/// value is zero (the episode has no future), after a truncation it is the
/// final observation's value (the episode had a future the time limit cut
/// off), and in both cases no advantage flows back from the next episode.
pub fn gae(
    column: GaeColumn<'_>,
    gamma: f32,
    lambda: f32,
    advantages: &mut [f32],
    returns: &mut [f32],
) {
    let n = column.rewards.len();
    assert!(
        column.values.len() == n
            && column.next_values.len() == n
            && column.status.len() == n
            && advantages.len() == n
            && returns.len() == n,
        "GAE columns of unequal length"
    );
    let mut running = 0.0f32;
    for t in (0..n).rev() {
        let status = column.status[t];
        let next = match status {
            Status::Terminated => 0.0,
            Status::Running | Status::Truncated => column.next_values[t],
        };
        let delta = column.rewards[t] + gamma * next - column.values[t];
        let carry = if status.is_over() { 0.0 } else { running };
        running = delta + gamma * lambda * carry;
        advantages[t] = running;
        returns[t] = running + column.values[t];
    }
}
