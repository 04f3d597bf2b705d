//! The planner against an independent reference: the algorithm of the crate
//! documentation written plainly (no pruning, no reuse of scores, no
//! deduplication of first steps, the heuristic's own `closest_action` as the
//! base policy) over the same sampled fly futures, on many random states of
//! tiny grids with two and three spiders.

use pursuit_env::{
    Action, FlyMoves, Policy, Preset, Rules, Scenario, SimRng, State, Status, StepReport, step,
};
use pursuit_heuristics::closest_action;
use pursuit_rollout::{Horizon, Rollout, RolloutConfig, Search};
use rand::{Rng, RngCore, SeedableRng};

/// The `K` fly futures of one decision, as the crate documents them: `K`
/// seeds drawn from the policy's generator, each seeding a ChaCha8 generator
/// whose first `u32` is drawn (priming) before any simulation.
fn sample_generators(rng: &mut SimRng, samples: u32) -> Vec<SimRng> {
    (0..samples)
        .map(|_| {
            let mut sample = SimRng::seed_from_u64(rng.next_u64());
            sample.next_u32();
            sample
        })
        .collect()
}

/// The default terminal estimate (`sum-min`, `parity = "wall"`): for each
/// free fly, the nearest spider's distance, plus its distance to the nearest
/// edge plus one when the distance is even under rules that keep parity.
fn terminal_estimate(rules: &Rules, state: &State) -> u32 {
    let keeps_parity =
        rules.fly_moves == FlyMoves::Neighbours && !rules.stay && !rules.capture_on_fly_landing;
    let mut total = 0;
    for j in 0..state.flies.len() {
        if !state.active[j] {
            continue;
        }
        let mut nearest = u32::MAX;
        for &spider in &state.spiders {
            let d = spider.manhattan(state.flies[j]);
            let wall = [
                spider.x,
                spider.y,
                rules.width - 1 - spider.x,
                rules.height - 1 - spider.y,
            ]
            .into_iter()
            .min()
            .unwrap();
            let penalty = if keeps_parity && d % 2 == 0 {
                u32::from(wall) + 1
            } else {
                0
            };
            nearest = nearest.min(d + penalty);
        }
        total += nearest;
    }
    total
}

/// One sample's cost: `first`, then `closest` for every spider until every
/// fly is captured, the episode ends, or (with `depth`) `1 + depth` steps
/// are taken; then the terminal estimate, capped by the steps left.
fn simulate(
    scenario: &Scenario,
    start: &State,
    first: &[Action],
    mut rng: SimRng,
    depth: Option<u32>,
) -> u64 {
    let rules = scenario.rules();
    let mut state = start.clone();
    let mut report = StepReport::new(scenario);
    let mut actions = first.to_vec();
    let mut steps = 0;
    loop {
        let status = step(scenario, &mut state, &actions, &mut rng, &mut report).unwrap();
        steps += 1;
        if status != Status::Running {
            return steps;
        }
        if depth.is_some_and(|depth| steps == u64::from(depth) + 1) {
            let left = rules.max_steps - state.t;
            return steps + u64::from(terminal_estimate(rules, &state).min(left));
        }
        for (i, action) in actions.iter_mut().enumerate() {
            *action = closest_action(rules, &state, i);
        }
    }
}

/// One decision: the state, its sampled fly futures and the horizon.
struct Decision<'a> {
    scenario: &'a Scenario,
    state: &'a State,
    samples: &'a [SimRng],
    depth: Option<u32>,
}

impl Decision<'_> {
    /// Every spider's `closest` action.
    fn base(&self) -> Vec<Action> {
        (0..self.state.spiders.len())
            .map(|i| closest_action(self.scenario.rules(), self.state, i))
            .collect()
    }

    /// A candidate first step's score: its cost summed over the samples,
    /// each sample replayed from the same point.
    fn score(&self, first: &[Action]) -> u64 {
        self.samples
            .iter()
            .map(|sample| simulate(self.scenario, self.state, first, sample.clone(), self.depth))
            .sum()
    }
}

/// Agent-by-agent rollout: spiders in identity order, each trying every
/// available action with the earlier choices fixed and the later spiders on
/// their base actions; ties keep the base action, then the lowest index.
fn reference_agent_by_agent(d: &Decision<'_>) -> Vec<Action> {
    let base = d.base();
    let mut joint = base.clone();
    for i in 0..joint.len() {
        let mut best = (d.score(&joint), base[i]);
        for &action in Action::available(d.scenario.rules()) {
            joint[i] = action;
            let s = d.score(&joint);
            if s < best.0 {
                best = (s, action);
            }
        }
        joint[i] = best.1;
    }
    joint
}

/// Joint rollout: every joint first step in lexicographic order (spider 0
/// most significant); ties keep the base joint action, then the first.
fn reference_joint(d: &Decision<'_>) -> Vec<Action> {
    let available = Action::available(d.scenario.rules());
    let n = d.state.spiders.len();
    let base = d.base();
    let mut best = (d.score(&base), base);
    for index in 0..available.len().pow(n as u32) {
        let joint: Vec<Action> = (0..n)
            .map(|i| available[index / available.len().pow((n - 1 - i) as u32) % available.len()])
            .collect();
        let s = d.score(&joint);
        if s < best.0 {
            best = (s, joint);
        }
    }
    best.1
}

/// Random running states of tiny grids: two or three spiders, up to three
/// flies, some captured, at random times (so that `max_steps` caps some
/// simulations).
fn random_states(rules: Rules, count: usize, seed: u64) -> Vec<(Scenario, State)> {
    let mut rng = SimRng::seed_from_u64(seed);
    let mut states = Vec::new();
    while states.len() < count {
        let scenario =
            Scenario::new(rules, rng.random_range(2..4), rng.random_range(1..4)).unwrap();
        let mut state = State::random(&scenario, &mut rng);
        for active in &mut state.active {
            *active = rng.random_bool(0.7);
        }
        state.t = rng.random_range(0..rules.max_steps);
        if !state.is_over(&rules) {
            states.push((scenario, state));
        }
    }
    states
}

fn tiny(preset: Preset) -> Rules {
    Rules {
        width: 5,
        height: 4,
        reset_margin: 0,
        max_steps: 20,
        ..preset.rules()
    }
}

/// Checks the planner against `reference` on random states of every preset,
/// and that the comparison is not vacuous: the planner overrides the base
/// policy often enough (about 200 of the 450 decisions at these settings) to
/// test the search, not just the base policy.
fn check(config: RolloutConfig, reference: fn(&Decision<'_>) -> Vec<Action>) {
    let depth = (config.horizon == Horizon::Fixed).then_some(config.depth);
    let valid = config.validate().unwrap();
    let mut improved = 0;
    for (p, preset) in Preset::ALL.into_iter().enumerate() {
        for (k, (scenario, state)) in random_states(tiny(preset), 150, p as u64)
            .into_iter()
            .enumerate()
        {
            let mut rng = SimRng::seed_from_u64(1000 + k as u64);
            let samples = sample_generators(&mut rng.clone(), config.samples);
            let decision = Decision {
                scenario: &scenario,
                state: &state,
                samples: &samples,
                depth,
            };
            let expected = reference(&decision);
            let mut planner = Rollout::new(valid, &scenario).unwrap();
            let mut actions = vec![Action::Up; scenario.spiders()];
            planner.act(&scenario, &state, &mut rng, &mut actions);
            assert_eq!(actions, expected, "{preset}, state {k}: {state:?}");
            improved += usize::from(actions != decision.base());
        }
    }
    assert!(
        improved > 50,
        "only {improved} decisions differ from the base policy"
    );
}

#[test]
fn agent_by_agent_rollout_matches_a_plain_reference_over_the_same_futures() {
    let config = RolloutConfig {
        samples: 5,
        depth: 4,
        ..RolloutConfig::default()
    };
    check(config, reference_agent_by_agent);
    let to_the_end = RolloutConfig {
        samples: 3,
        horizon: Horizon::Episode,
        ..RolloutConfig::default()
    };
    check(to_the_end, reference_agent_by_agent);
}

#[test]
fn joint_rollout_matches_an_exhaustive_reference_over_the_same_futures() {
    let config = RolloutConfig {
        samples: 4,
        depth: 3,
        search: Search::Joint,
        ..RolloutConfig::default()
    };
    check(config, reference_joint);
}
