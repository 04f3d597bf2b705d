//! Per-spider rewards of SPEC section 4: the paper's seven-component shaped
//! reward and the ablation's baseline.
//!
//! A key design decision of this crate is that it derives nothing about what
//! happened in a step: moves, blocks and captures come from the environment's
//! [`StepReport`], and the allocation from the caller (who computes it on the
//! state at the start of the step, where the observation needs it too). The
//! only memory a reward needs, the cells each spider has visited and where it
//! stood two steps ago, lives in a [`RewardTracker`] reset with each episode.
//!
//! ```
//! use pursuit_env::{AllocationRule, Allocator, Action, Env, Scenario};
//! use pursuit_reward::{RewardConfig, RewardTracker};
//!
//! let scenario = Scenario::paper(2, 2)?;
//! let mut env = Env::new(scenario, 1);
//! let config = RewardConfig::default(); // shaped, Hungarian allocation
//! let mut tracker = RewardTracker::new(&scenario);
//! tracker.reset(env.state());
//! let mut allocation = vec![None; 2];
//! Allocator::new().allocate(env.state(), AllocationRule::Hungarian, &mut allocation);
//! env.step(&[Action::Up, Action::Up])?;
//! let mut rewards = [0.0; 2];
//! tracker.reward(&config, env.scenario(), env.report(), env.state(), &allocation, &mut rewards);
//! # Ok::<(), pursuit_env::EnvError>(())
//! ```

use pursuit_env::{AllocationRule, Cell, MoveOutcome, Scenario, State, StepReport};
use serde::{Deserialize, Serialize};

/// Version of this crate's semantics: what each component computes and when
/// (the weights are configuration, not semantics).
///
/// Bump it with any change that gives a different reward for the same step
/// under the same configuration. Trained models record it beside
/// `pursuit_env::SEMANTICS_VERSION`, so a model trained on another reward is
/// refused rather than reused.
pub const SEMANTICS_VERSION: u32 = 1;

/// The weight of every component. Each is added as given, so penalties are
/// negative numbers.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardWeights {
    /// Scale of `capture · c · (1 − t/max_steps)²`.
    pub capture: f32,
    /// Per unit of distance closed to the allocated fly.
    pub proximity: f32,
    /// On entering a cell not occupied before in the episode.
    pub exploration: f32,
    /// When another spider blocked the move.
    pub collision: f32,
    /// Every step.
    pub step: f32,
    /// When the grid edge blocked the move.
    pub boundary: f32,
    /// On an A→B→A move.
    pub oscillation: f32,
    /// Count every fly captured in a step instead of the paper's indicator.
    pub count_each_fly: bool,
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            capture: 50.0,
            proximity: 0.3,
            exploration: 0.2,
            collision: -10.0,
            step: -0.1,
            boundary: -0.2,
            oscillation: -0.1,
            count_each_fly: false,
        }
    }
}

/// The three reward schemes of the ablation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Shaped reward with the Hungarian allocation (the paper's method).
    #[default]
    Hungarian,
    /// Shaped reward with every spider allocated its closest fly.
    Closest,
    /// `baseline_step` per spider per step and nothing else.
    Baseline,
}

impl Scheme {
    /// Every scheme.
    pub const ALL: [Scheme; 3] = [Scheme::Hungarian, Scheme::Closest, Scheme::Baseline];

    /// The allocation the scheme's proximity term uses (`Baseline` has none,
    /// but a learner's observation still shows the Hungarian one).
    pub fn allocation(self) -> AllocationRule {
        match self {
            Scheme::Closest => AllocationRule::Closest,
            Scheme::Hungarian | Scheme::Baseline => AllocationRule::Hungarian,
        }
    }

    /// The scheme's name in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Hungarian => "hungarian",
            Scheme::Closest => "closest",
            Scheme::Baseline => "baseline",
        }
    }
}

/// A complete reward definition.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// Which scheme.
    pub scheme: Scheme,
    /// The shaped components' weights.
    pub weights: RewardWeights,
    /// The baseline scheme's per-spider, per-step reward.
    pub baseline_step: f32,
}

impl Default for RewardConfig {
    fn default() -> Self {
        RewardConfig {
            scheme: Scheme::Hungarian,
            weights: RewardWeights::default(),
            baseline_step: -1.0,
        }
    }
}

impl RewardConfig {
    /// The default weights under `scheme`.
    pub fn with_scheme(scheme: Scheme) -> RewardConfig {
        RewardConfig {
            scheme,
            ..RewardConfig::default()
        }
    }
}

/// One spider's reward in one step, component by component.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[allow(missing_docs)] // Each field is the component of the same name in SPEC section 4.
pub struct Components {
    pub capture: f32,
    pub proximity: f32,
    pub exploration: f32,
    pub collision: f32,
    pub step: f32,
    pub boundary: f32,
    pub oscillation: f32,
}

impl Components {
    /// The spider's reward: the sum of its components.
    pub fn total(&self) -> f32 {
        self.capture
            + self.proximity
            + self.exploration
            + self.collision
            + self.step
            + self.boundary
            + self.oscillation
    }
}

/// The episode memory the shaped reward needs: visited cells and each
/// spider's cell at the start of the previous step.
#[derive(Clone, Debug)]
pub struct RewardTracker {
    width: usize,
    cells: usize,
    visited: Vec<bool>,
    earlier: Vec<Option<Cell>>,
}

impl RewardTracker {
    /// A tracker for `scenario`; call [`RewardTracker::reset`] before each episode.
    pub fn new(scenario: &Scenario) -> RewardTracker {
        let rules = scenario.rules();
        RewardTracker {
            width: usize::from(rules.width),
            cells: rules.cells(),
            visited: vec![false; rules.cells() * scenario.spiders()],
            earlier: vec![None; scenario.spiders()],
        }
    }

    /// Starts an episode at `state`: each spider has occupied only its start cell.
    pub fn reset(&mut self, state: &State) {
        self.visited.fill(false);
        self.earlier.fill(None);
        for (i, &cell) in state.spiders.iter().enumerate() {
            let at = self.at(i, cell);
            self.visited[at] = true;
        }
    }

    fn at(&self, spider: usize, cell: Cell) -> usize {
        spider * self.cells + usize::from(cell.y) * self.width + usize::from(cell.x)
    }

    /// Writes every spider's reward for the step that `report` describes into
    /// `out`. `after` is the state after the step and `allocation` the one
    /// computed at its start; the tracker advances by one step.
    pub fn reward(
        &mut self,
        config: &RewardConfig,
        scenario: &Scenario,
        report: &StepReport,
        after: &State,
        allocation: &[Option<usize>],
        out: &mut [f32],
    ) {
        if config.scheme == Scheme::Baseline {
            self.advance(report);
            out.fill(config.baseline_step);
            return;
        }
        for (i, reward) in out.iter_mut().enumerate() {
            *reward = self
                .components(&config.weights, scenario, report, after, allocation, i)
                .total();
        }
        self.advance(report);
    }

    /// The shaped components of spider `spider`'s reward for the step in
    /// `report`, without advancing the tracker (so it can be inspected).
    // Inlined into `reward`'s loop, the components stay in registers
    // instead of going through memory (4% fewer instructions per step).
    #[inline(always)]
    pub fn components(
        &self,
        weights: &RewardWeights,
        scenario: &Scenario,
        report: &StepReport,
        after: &State,
        allocation: &[Option<usize>],
        spider: usize,
    ) -> Components {
        let event = &report.spiders[spider];
        let remaining = 1.0 - after.t as f32 / scenario.rules().max_steps as f32;
        let caught = if weights.count_each_fly {
            f32::from(event.captures)
        } else {
            f32::from(u8::from(event.captures > 0))
        };
        let proximity = allocation[spider].map_or(0.0, |fly| {
            // The fly stood at `flies_before` while the spiders moved; a fly
            // captured in this step is measured at its capture cell instead.
            let target = if report.captured_by[fly].is_some() {
                after.flies[fly]
            } else {
                report.flies_before[fly]
            };
            let before = event.from.manhattan(report.flies_before[fly]) as f32;
            let after = event.to.manhattan(target) as f32;
            weights.proximity * (before - after)
        });
        // (`event.to` is on the grid whatever the outcome, so the visited
        // flag can be read without testing the outcome first.)
        let moved = event.outcome == MoveOutcome::Moved;
        let new_cell = moved & !self.visited[self.at(spider, event.to)];
        let oscillated = moved & (self.earlier[spider] == Some(event.to));
        // `weight` where it happened, `+0.0` where not, in arithmetic rather
        // than a branch: whether a spider was blocked, found a new cell or
        // stepped back is as good as random to the branch predictor, and
        // LLVM may not turn a product into a branch. (`+ 0.0` makes the
        // product's `-0.0`, for a negative weight, the `+0.0` written
        // before; it changes no other value but a weight of `-0.0`.)
        let when = |happened: bool, weight: f32| weight * f32::from(u8::from(happened)) + 0.0;
        Components {
            capture: weights.capture * caught * remaining * remaining,
            proximity,
            exploration: when(new_cell, weights.exploration),
            collision: when(
                event.outcome == MoveOutcome::BlockedBySpider,
                weights.collision,
            ),
            step: weights.step,
            boundary: when(
                event.outcome == MoveOutcome::BlockedByEdge,
                weights.boundary,
            ),
            oscillation: when(oscillated, weights.oscillation),
        }
    }

    fn advance(&mut self, report: &StepReport) {
        for (i, event) in report.spiders.iter().enumerate() {
            let at = self.at(i, event.to);
            self.visited[at] = true;
            self.earlier[i] = Some(event.from);
        }
    }
}

#[cfg(test)]
mod tests;
