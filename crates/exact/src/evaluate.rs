//! Exact evaluation of stationary deterministic policies, and of the optimal
//! policy of a [`Solution`].
//!
//! A policy is asked for its actions once in every stored state, which gives
//! its action table; the table fixes a Markov chain whose expected absorption
//! time is computed exactly ([`crate::chain`]). The policy is assumed to see
//! only the positions: `t` is 0 and captured flies sit on cell (0, 0) in the
//! states it is shown. Its determinism is checked (each state is asked twice,
//! with different generators), and so is every reduction in
//! [`ExactConfig::symmetry`]: a reduction is used only if the policy's action
//! in every image of every stored state is the image of its action there
//! (with interchangeable flies: the same action whatever the flies'
//! identities). A reduction the policy breaks is dropped and the evaluation
//! restarts without it; [`PolicyValue::symmetry`] says what was used.

use std::time::Instant;

use pursuit_env::{Action, Policy, Scenario, SimRng};
use rand::SeedableRng;
use serde::Serialize;

use crate::chain::Chain;
use crate::config::{ExactConfig, Horizon, Symmetry};
use crate::error::ExactError;
use crate::flies::FlyMatrix;
use crate::model::{Model, Scratch};
use crate::solve::Solution;
use crate::space::{Pieces, Space};
use crate::sweep::{layer_range, live_states};

/// The exact value of a policy, from [`evaluate_policy`] or [`Solution::evaluate`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PolicyValue {
    /// The horizon evaluated.
    pub horizon: Horizon,
    /// The reductions used (those requested that the policy respects).
    pub symmetry: Symmetry,
    /// The expected episode length from a reset: truncated at the horizon
    /// (what Monte-Carlo evaluation estimates), or the expected time to
    /// capture every fly (infinite if some reset may never finish).
    pub mean_over_resets: f64,
    /// An upper bound on the exact value. Infinite horizon:
    /// `mean / (1 − residual)`. Finite horizon: the mean plus the most the
    /// sweeps not run could add (sweeps stop once that is below the
    /// tolerance); the mean itself when all `H` sweeps ran.
    pub mean_upper_bound: f64,
    /// Finite horizon: the probability, from a reset, that flies are left
    /// after the last step (the episode is truncated); an upper bound when the
    /// sweeps stopped early. Infinite horizon: the share of reset placements
    /// from which the policy may never capture every fly.
    pub unfinished: f64,
    /// Infinite horizon: the Bellman residual of the final values; 0 for
    /// finite horizons.
    pub residual: f64,
    /// Sweeps over the state space (for a finite horizon `H`, at most `H`).
    pub sweeps: u32,
    /// Wall-clock seconds, action table included.
    pub seconds: f64,
    /// States evaluated.
    pub states: u64,
    /// Bytes of the arrays held at the peak.
    pub bytes: u64,
}

/// Evaluates a stationary deterministic `policy` on `scenario` exactly:
/// the expected episode length from a reset under `horizon`.
///
/// Under the `paper` rules some policies never capture from some states (the
/// parity trap of `docs/DECISIONS.md`); with [`Horizon::Infinite`] their value
/// is infinite there and [`PolicyValue::unfinished`] reports the share of
/// such resets, while [`Horizon::Steps`]`(max_steps)` gives the finite
/// length of the truncated episode, comparable with Monte Carlo.
pub fn evaluate_policy(
    scenario: &Scenario,
    policy: &mut dyn Policy,
    horizon: Horizon,
    config: &ExactConfig,
) -> Result<PolicyValue, ExactError> {
    config.validate()?;
    let start = Instant::now();
    let mut symmetry = config.symmetry;
    loop {
        let space = Space::new(scenario, symmetry, config.max_states)?;
        let model = Model::new(scenario, space);
        check_memory(&model, config)?;
        let (live, states) = live_states(&model);
        policy.reset(scenario);
        match policy_table(&model, &live, policy) {
            Ok(table) => {
                return finish(&model, &live, states, &table, horizon, config, start);
            }
            Err(Build::Broken(Reduction::Grid)) => symmetry.grid = false,
            Err(Build::Broken(Reduction::Flies)) => symmetry.flies = false,
            Err(Build::Failed(e)) => return Err(e),
        }
    }
}

impl Solution {
    /// The exact value of this solution's optimal policy (the greedy policy
    /// of [`Solution::policy`]) under `horizon`: with
    /// [`Horizon::Steps`]`(max_steps)`, the expected length of the truncated
    /// episodes that Monte Carlo would measure. Uses the solution's own
    /// reductions; only `tolerance`, `max_sweeps` and `max_bytes` of `config`
    /// apply.
    pub fn evaluate(
        &self,
        horizon: Horizon,
        config: &ExactConfig,
    ) -> Result<PolicyValue, ExactError> {
        config.validate()?;
        let start = Instant::now();
        let solved = &self.solved;
        let model = &solved.model;
        check_memory(model, config)?;
        finish(
            model,
            &solved.live,
            self.states,
            &solved.greedy_post,
            horizon,
            config,
            start,
        )
    }
}

fn check_memory(model: &Model, config: &ExactConfig) -> Result<(), ExactError> {
    // Values and truncation probabilities (two generations each), the table,
    // the live flags, and the fly matrix at its largest.
    let needed = model.space.total * (32 + 4 + 1) + FlyMatrix::bytes_bound(model);
    if needed > config.max_bytes {
        return Err(ExactError::TooMuchMemory {
            needed,
            limit: config.max_bytes,
        });
    }
    Ok(())
}

fn finish(
    model: &Model,
    live: &[bool],
    states: u64,
    table: &[u32],
    horizon: Horizon,
    config: &ExactConfig,
    start: Instant,
) -> Result<PolicyValue, ExactError> {
    let flies = FlyMatrix::new(model, live);
    let chain = Chain {
        flies: &flies,
        post: table,
        live,
    };
    let values = chain.evaluate(horizon, config)?;
    let ([mean, unfinished], _) = model
        .space
        .reset_mean(|s| [values.v[s as usize], values.q[s as usize]]);
    let bound = match horizon {
        Horizon::Steps(_) => mean + f64::from(values.steps_left) * unfinished,
        Horizon::Infinite => mean / (1.0 - values.residual),
    };
    Ok(PolicyValue {
        horizon,
        symmetry: model.space.symmetry,
        mean_over_resets: mean,
        mean_upper_bound: bound,
        unfinished,
        residual: values.residual,
        sweeps: values.sweeps,
        seconds: start.elapsed().as_secs_f64(),
        states,
        bytes: model.space.total * (32 + 4 + 1) + flies.bytes(),
    })
}

/// Which reduction a policy broke.
enum Reduction {
    Grid,
    Flies,
}

enum Build {
    Broken(Reduction),
    Failed(ExactError),
}

impl From<ExactError> for Build {
    fn from(e: ExactError) -> Build {
        Build::Failed(e)
    }
}

/// The post-decision index of every live state under `policy`.
fn policy_table(model: &Model, live: &[bool], policy: &mut dyn Policy) -> Result<Vec<u32>, Build> {
    let space = &model.space;
    let mut table = vec![0u32; space.total as usize];
    let mut scratch = model.scratch();
    let mut other = vec![Action::Up; space.n];
    // Asked again with a generator that runs on from state to state, a policy
    // that draws from it chooses differently somewhere.
    let mut probe = SimRng::seed_from_u64(1);
    let arrangements = arrangements(space);
    for layer in &space.layers {
        let range = layer_range(model, layer);
        for config in 0..space.configs {
            let Some(block) = model.block(config) else {
                continue;
            };
            let base = range.start + (config * layer.block) as usize;
            let mut result = Ok(());
            space.for_each_combination(layer, |j, flies| {
                let s = base + j as usize;
                if result.is_err() || !live[s] {
                    return;
                }
                let pieces = model.pieces(layer, &block, flies);
                result = (|| {
                    let actions = act(
                        model,
                        &mut scratch,
                        policy,
                        &pieces,
                        &mut SimRng::seed_from_u64(0),
                    );
                    act_into(model, &mut scratch, policy, &pieces, &mut probe, &mut other);
                    if actions != other {
                        return Err(Build::Failed(ExactError::NotDeterministic {
                            state: format!("{:?}", Model::loaded(&scratch)),
                        }));
                    }
                    check_symmetry(
                        model,
                        &mut scratch,
                        policy,
                        &pieces,
                        &actions,
                        &arrangements[pieces.k],
                    )?;
                    model.load(&mut scratch, &pieces);
                    scratch.actions.copy_from_slice(&actions);
                    table[s] = model.post(&mut scratch).map_err(ExactError::from)? as u32;
                    Ok(())
                })();
            });
            result?;
        }
    }
    Ok(table)
}

/// The policy's actions in the placement `pieces` (any frame, flies in their slots).
fn act(
    model: &Model,
    scratch: &mut Scratch,
    policy: &mut dyn Policy,
    pieces: &Pieces,
    rng: &mut SimRng,
) -> Vec<Action> {
    let mut actions = vec![Action::Up; model.space.n];
    act_into(model, scratch, policy, pieces, rng, &mut actions);
    actions
}

fn act_into(
    model: &Model,
    scratch: &mut Scratch,
    policy: &mut dyn Policy,
    pieces: &Pieces,
    rng: &mut SimRng,
    actions: &mut [Action],
) {
    model.load(scratch, pieces);
    policy.act(&model.scenario, Model::loaded(scratch), rng, actions);
}

/// Checks that the policy acts the same (up to the symmetry) in every image
/// of the stored placement `pieces`, where it chose `actions`.
fn check_symmetry(
    model: &Model,
    scratch: &mut Scratch,
    policy: &mut dyn Policy,
    pieces: &Pieces,
    actions: &[Action],
    arrangements: &[Vec<u8>],
) -> Result<(), Build> {
    let space = &model.space;
    let group = &space.group;
    // With identities kept, the flies keep their own slots.
    let own = [pieces.slots[..pieces.k].to_vec()];
    let arrangements = if arrangements.is_empty() {
        &own[..]
    } else {
        arrangements
    };
    if group.len() == 1 && arrangements.len() <= 1 {
        return Ok(());
    }
    // The grid elements that leave the placement as it is.
    let stabiliser: Vec<usize> = (0..group.len())
        .filter(|&e| space.transformed(e, pieces) == space.transformed(0, pieces))
        .collect();
    let mut seen = vec![Action::Up; space.n];
    for e in 0..group.len() {
        let allowed: Vec<Vec<Action>> = stabiliser
            .iter()
            .map(|&f| {
                actions
                    .iter()
                    .map(|&a| group.action(e, group.action(f, a)))
                    .collect()
            })
            .collect();
        let mut image = *pieces;
        for s in &mut image.spiders[..image.n] {
            *s = group.cell(e, *s);
        }
        for (i, arrangement) in arrangements.iter().enumerate() {
            if e == 0 && i == 0 {
                continue;
            }
            for (f, &slot) in arrangement.iter().enumerate() {
                image.flies[f] = group.cell(e, pieces.flies[f]);
                image.slots[f] = slot;
            }
            act_into(
                model,
                scratch,
                policy,
                &image,
                &mut SimRng::seed_from_u64(0),
                &mut seen,
            );
            if !allowed.contains(&seen) {
                return Err(Build::Broken(if e == 0 {
                    Reduction::Flies
                } else {
                    Reduction::Grid
                }));
            }
        }
    }
    Ok(())
}

/// Per free-fly count `k`, the ways to give `k` free flies identities:
/// every injective map from them to the `M` slots (identity first); none
/// when identities are kept (each layer has its own slots).
fn arrangements(space: &Space) -> Vec<Vec<Vec<u8>>> {
    (0..=space.m)
        .map(|k| {
            if !space.symmetry.flies {
                return Vec::new();
            }
            let mut all = Vec::new();
            let mut current = Vec::new();
            injections(k, space.m as u8, &mut current, &mut all);
            all
        })
        .collect()
}

fn injections(k: usize, m: u8, current: &mut Vec<u8>, all: &mut Vec<Vec<u8>>) {
    if current.len() == k {
        all.push(current.clone());
        return;
    }
    for slot in 0..m {
        if !current.contains(&slot) {
            current.push(slot);
            injections(k, m, current, all);
            current.pop();
        }
    }
}
