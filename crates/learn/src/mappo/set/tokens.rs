//! Entity tokens: an actor observation (SPEC section 5,
//! `Observer::write_agent`) and, for the critic, the global state
//! (`Observer::write_global`) re-packed as one fixed-width row per spider
//! that holds three sets: the spider itself, the other spiders and the fly
//! slots. Nothing is computed here that the observer did not write; the
//! identity one-hot and the order of spiders and flies are dropped, which
//! is what makes the network that reads the sets permutation invariant.
//!
//! A row is laid out as [`TokenLayout`] says: the own token, `others`
//! spider tokens, then `flies` fly tokens. Rows of scenarios with fewer
//! spiders or flies than the layout holds are padded with zero tokens,
//! which the network masks (a spider token's `present` entry, a fly
//! token's `active` entry), so worlds of several sizes share one batch.

/// Entries of another spider's token: `dx, dy, present`.
pub const OTHER_LEN: usize = 3;
/// The entry of a spider token that is 1 for a spider and 0 for padding.
pub const PRESENT: usize = 2;
/// The entry of a fly token that is 1 for an active fly and 0 for a
/// captured one or padding.
pub const ACTIVE: usize = 2;

/// The widths of a token row; see the module documentation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TokenLayout {
    /// Other-spider tokens per row (the largest spider count, minus one).
    pub others: usize,
    /// Fly tokens per row (the largest fly count).
    pub flies: usize,
    /// Whether fly tokens carry the parity of the spider–fly distance.
    pub parity: bool,
    /// Blocked flags in the own token (the action count, or 0 when off).
    pub blocked: usize,
}

impl TokenLayout {
    /// The own token: `x, y`, the blocked flags, `t / max_steps` (critic only).
    pub fn own_len(&self) -> usize {
        self.actor_own_len() + 1
    }

    /// The part of the own token an actor reads: `x, y` and the blocked flags.
    pub fn actor_own_len(&self) -> usize {
        2 + self.blocked
    }

    /// A fly token: `dx, dy, active, mine`, the parity if on, and
    /// `claimed` (allocated to another spider; critic only).
    pub fn fly_len(&self) -> usize {
        self.actor_fly_len() + 1
    }

    /// The part of a fly token an actor reads (all but `claimed`).
    pub fn actor_fly_len(&self) -> usize {
        4 + usize::from(self.parity)
    }

    /// Where the other-spider tokens start.
    pub fn others_start(&self) -> usize {
        self.own_len()
    }

    /// Where the fly tokens start.
    pub fn flies_start(&self) -> usize {
        self.own_len() + self.others * OTHER_LEN
    }

    /// Entries of a row.
    pub fn len(&self) -> usize {
        self.flies_start() + self.flies * self.fly_len()
    }

    /// Whether a row is empty (never: the own token is not).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Writes the row of spider `agent` of a world with `spiders` spiders
    /// from its actor observation `obs` (written with `self.flies` fly
    /// slots) and, for the critic's entries, the world's global state
    /// (`None` leaves them zero: an actor never reads them).
    ///
    /// # Panics
    ///
    /// If the world does not fit the layout (more spiders or other fly
    /// slots) or a slice has the wrong length: callers size both from the
    /// same observer, so a mismatch is a bug.
    pub fn write_row(
        &self,
        spiders: usize,
        agent: usize,
        obs: &[f32],
        global: Option<&[f32]>,
        out: &mut [f32],
    ) {
        let n = spiders;
        assert!(n >= 1 && n - 1 <= self.others, "spiders beyond the layout");
        assert_eq!(out.len(), self.len(), "token row buffer");
        let slot = self.actor_fly_len();
        let head = 2 + n + 2 * (n - 1);
        assert_eq!(
            obs.len(),
            head + self.flies * slot + self.blocked,
            "actor observation of another layout"
        );
        out.fill(0.0);
        let blocked = &obs[head + self.flies * slot..];
        out[..2].copy_from_slice(&obs[..2]);
        out[2..2 + self.blocked].copy_from_slice(blocked);
        let others = &obs[2 + n..head];
        for (k, pair) in others.chunks_exact(2).enumerate() {
            let at = self.others_start() + k * OTHER_LEN;
            out[at..at + 2].copy_from_slice(pair);
            out[at + PRESENT] = 1.0;
        }
        let flies = &obs[head..head + self.flies * slot];
        for (j, fly) in flies.chunks_exact(slot).enumerate() {
            let at = self.flies_start() + j * self.fly_len();
            out[at..at + slot].copy_from_slice(fly);
        }
        if let Some(global) = global {
            self.write_critic_entries(n, agent, global, out);
        }
    }

    /// The critic's entries of a row: `t / max_steps` and, per fly, whether
    /// another spider's allocation holds it (`Observer::write_global`'s
    /// layout: spiders, flies, allocation rows, parities, time).
    fn write_critic_entries(&self, n: usize, agent: usize, global: &[f32], out: &mut [f32]) {
        let f = self.flies;
        let pairs = n * f;
        let expected = 2 * n + 3 * f + pairs + usize::from(self.parity) * pairs + 1;
        assert_eq!(global.len(), expected, "global state of another layout");
        out[self.actor_own_len()] = global[expected - 1];
        let allocation = &global[2 * n + 3 * f..2 * n + 3 * f + pairs];
        for (k, row) in allocation.chunks_exact(f).enumerate() {
            if k == agent {
                continue;
            }
            for (j, &held) in row.iter().enumerate() {
                if held > 0.0 {
                    out[self.flies_start() + j * self.fly_len() + self.actor_fly_len()] = 1.0;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_env::{AllocationRule, Allocator, ObsConfig, Observer, Scenario, SimRng, State};
    use rand::SeedableRng;

    #[test]
    fn rows_hold_the_observation_and_the_critic_entries() {
        let scenario = Scenario::paper(3, 4).unwrap();
        let config = ObsConfig {
            max_flies: None,
            parity: true,
            blocked: true,
        };
        let observer = Observer::new(scenario, config).unwrap();
        let mut rng = SimRng::seed_from_u64(3);
        let mut state = State::random(&scenario, &mut rng);
        state.active[1] = false;
        let mut allocation = vec![None; 3];
        Allocator::new().allocate(&state, AllocationRule::Hungarian, &mut allocation);
        let layout = TokenLayout {
            others: 3,
            flies: 4,
            parity: true,
            blocked: scenario.rules().action_count(),
        };
        let mut obs = vec![0.0; observer.agent_len()];
        let mut global = vec![0.0; observer.global_len()];
        observer.write_agent(&state, &allocation, 0, &mut obs);
        observer.write_global(&state, &allocation, &mut global);
        let mut row = vec![9.0; layout.len()];
        layout.write_row(3, 0, &obs, Some(&global), &mut row);
        assert_eq!(&row[..2], &obs[..2]);
        // Two other spiders present, the third slot padding.
        let presents: Vec<f32> = (0..3)
            .map(|k| row[layout.others_start() + k * OTHER_LEN + PRESENT])
            .collect();
        assert_eq!(presents, [1.0, 1.0, 0.0]);
        let fly =
            |j: usize| &row[layout.flies_start() + j * layout.fly_len()..][..layout.fly_len()];
        assert_eq!(fly(1), &[0.0; 6], "a captured fly is a zero token");
        assert_eq!(fly(0)[ACTIVE], 1.0);
        let claimed: usize = (0..4).map(|j| fly(j)[5] as usize).sum();
        let others_hold = allocation[1..]
            .iter()
            .flatten()
            .collect::<std::collections::BTreeSet<_>>()
            .len();
        assert_eq!(claimed, others_hold);
        assert_eq!(row[layout.actor_own_len()], 0.0, "t = 0 at the start");
    }
}
