//! The record of an episode (schema in `docs/replay-schema.md`), made by
//! observing the evaluation's own episode loop.

use pursuit_env::{Action, Cell, MoveOutcome, Policy, Scenario};
use pursuit_experiments::{Method, StepView, episode_seed, run_episode_observed};
use pursuit_reward::{Components, RewardConfig, Scheme};
use serde::{Deserialize, Serialize};

use crate::ReplayError;

/// The version of the record's JSON schema. Bump it on any change that a
/// reader of an older record could misread.
pub const SCHEMA_VERSION: u32 = 1;

/// A cell as `[x, y]`.
pub type Xy = [u16; 2];

fn xy(cell: Cell) -> Xy {
    [cell.x, cell.y]
}

/// One episode (one initial state) played by one or more methods.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Replay {
    /// [`SCHEMA_VERSION`] of the writer.
    pub schema_version: u32,
    /// The rules' name: a preset, a rules file, or `custom`.
    pub rules: String,
    /// Grid width.
    pub width: u16,
    /// Grid height.
    pub height: u16,
    /// The step limit.
    pub max_steps: u32,
    /// Spiders.
    pub spiders: usize,
    /// Flies.
    pub flies: usize,
    /// The evaluation seed.
    pub seed: u64,
    /// The episode's index in that evaluation.
    pub episode: u64,
    /// The episode's own seed, `episode_seed(seed, episode)`.
    pub episode_seed: u64,
    /// The reward scheme that scored the steps (hungarian, closest, baseline).
    pub reward: String,
    /// One track per method, all from the same initial state.
    pub tracks: Vec<Track>,
}

/// One method's play of the episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Track {
    /// The method's name.
    pub method: String,
    /// Steps taken: `steps.len()`.
    pub length: u32,
    /// Flies captured.
    pub captured: u32,
    /// Whether every fly was captured before the step limit.
    pub terminated: bool,
    /// The episode's team reward, as evaluation counts it.
    pub team_reward: f64,
    /// The initial state.
    pub start: Frame,
    /// Every step, in order.
    pub steps: Vec<StepRecord>,
}

/// Where the pieces stand.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frame {
    /// Every spider's cell, by identity.
    pub spiders: Vec<Xy>,
    /// Every fly's cell, by identity.
    pub flies: Vec<Xy>,
}

/// What became of a spider's action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Event {
    /// It moved.
    Moved,
    /// It chose to stay.
    Stayed,
    /// The grid's edge blocked it.
    BlockedByEdge,
    /// Another spider blocked it.
    BlockedBySpider,
}

impl From<MoveOutcome> for Event {
    fn from(outcome: MoveOutcome) -> Event {
        match outcome {
            MoveOutcome::Moved => Event::Moved,
            MoveOutcome::Stayed => Event::Stayed,
            MoveOutcome::BlockedByEdge => Event::BlockedByEdge,
            MoveOutcome::BlockedBySpider => Event::BlockedBySpider,
        }
    }
}

/// One spider's reward in one step, by component (SPEC section 4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)] // Each field is the component of the same name in SPEC section 4.
pub struct Reward {
    /// The sum of the components: what the spider was paid.
    pub total: f32,
    pub capture: f32,
    pub proximity: f32,
    pub exploration: f32,
    pub collision: f32,
    pub step: f32,
    pub boundary: f32,
    pub oscillation: f32,
}

impl From<Components> for Reward {
    fn from(c: Components) -> Reward {
        Reward {
            total: c.total(),
            capture: c.capture,
            proximity: c.proximity,
            exploration: c.exploration,
            collision: c.collision,
            step: c.step,
            boundary: c.boundary,
            oscillation: c.oscillation,
        }
    }
}

/// One step: what was chosen, what happened, and where the pieces ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepRecord {
    /// Every spider's action.
    pub actions: Vec<Action>,
    /// What became of each action.
    pub events: Vec<Event>,
    /// Per fly, the spider that captured it in this step.
    pub captured_by: Vec<Option<u16>>,
    /// Per spider, the fly the allocation (computed at the start of the
    /// step) assigned it.
    pub allocation: Vec<Option<usize>>,
    /// Per spider, its reward for the step.
    pub rewards: Vec<Reward>,
    /// The pieces after the step; a captured fly stays where it was caught.
    pub after: Frame,
}

/// Records one episode of `policy` from the reset drawn from `seed` (an
/// episode seed), through the evaluation's own loop.
pub fn record_track(
    method: &str,
    scenario: &Scenario,
    policy: &mut dyn Policy,
    reward: &RewardConfig,
    seed: u64,
) -> Track {
    let mut start = None;
    let mut steps = Vec::new();
    let result = run_episode_observed(scenario, policy, reward, seed, &mut |view| {
        start.get_or_insert_with(|| Frame {
            spiders: view.report.spiders.iter().map(|e| xy(e.from)).collect(),
            flies: view.report.flies_before.iter().copied().map(xy).collect(),
        });
        steps.push(step_record(scenario, reward, view));
    });
    Track {
        method: method.to_owned(),
        length: result.length,
        captured: result.captured,
        terminated: result.terminated,
        team_reward: result.team_reward,
        start: start.expect("an episode has at least one step"),
        steps,
    }
}

fn step_record(scenario: &Scenario, reward: &RewardConfig, view: &StepView<'_>) -> StepRecord {
    let spiders = scenario.spiders();
    let rewards = (0..spiders)
        .map(|i| match reward.scheme {
            // The baseline pays a flat per-step amount: its step component.
            Scheme::Baseline => Reward {
                total: reward.baseline_step,
                step: reward.baseline_step,
                ..Reward::default()
            },
            Scheme::Hungarian | Scheme::Closest => Reward::from(view.tracker.components(
                &reward.weights,
                scenario,
                view.report,
                view.state,
                view.allocation,
                i,
            )),
        })
        .collect();
    StepRecord {
        actions: view.actions.to_vec(),
        events: view
            .report
            .spiders
            .iter()
            .map(|e| e.outcome.into())
            .collect(),
        captured_by: view.report.captured_by.clone(),
        allocation: view.allocation.to_vec(),
        rewards,
        after: Frame {
            spiders: view.state.spiders.iter().copied().map(xy).collect(),
            flies: view.state.flies.iter().copied().map(xy).collect(),
        },
    }
}

/// Which episode to record, and how it is scored.
#[derive(Clone, Debug)]
pub struct EpisodeSpec {
    /// The rules' name for the record.
    pub rules: String,
    /// The reward that scores the steps (evaluation's default: shaped, Hungarian).
    pub reward: RewardConfig,
    /// The evaluation seed.
    pub seed: u64,
    /// The episode's index in the evaluation.
    pub episode: u64,
    /// Episodes in the evaluation: `episode` must be below it.
    pub episodes: u64,
}

/// Records episode `spec.episode` of an evaluation seeded `spec.seed` for
/// every method, side by side from the same initial state.
pub fn record(
    scenario: &Scenario,
    methods: &[&dyn Method],
    spec: &EpisodeSpec,
) -> Result<Replay, ReplayError> {
    if spec.episode >= spec.episodes {
        return Err(ReplayError::EpisodePastRun {
            episode: spec.episode,
            episodes: spec.episodes,
        });
    }
    if methods.is_empty() {
        return Err(ReplayError::NoMethod);
    }
    let seed = episode_seed(spec.seed, spec.episode);
    let tracks = methods
        .iter()
        .map(|method| {
            let mut policy = method.policy(scenario)?;
            Ok(record_track(
                &method.name(),
                scenario,
                policy.as_mut(),
                &spec.reward,
                seed,
            ))
        })
        .collect::<Result<Vec<_>, ReplayError>>()?;
    let rules = scenario.rules();
    Ok(Replay {
        schema_version: SCHEMA_VERSION,
        rules: spec.rules.clone(),
        width: rules.width,
        height: rules.height,
        max_steps: rules.max_steps,
        spiders: scenario.spiders(),
        flies: scenario.flies(),
        seed: spec.seed,
        episode: spec.episode,
        episode_seed: seed,
        reward: spec.reward.scheme.name().to_owned(),
        tracks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_experiments::evaluate;
    use pursuit_heuristics::Heuristic;

    fn spec(episode: u64) -> EpisodeSpec {
        EpisodeSpec {
            rules: "paper".into(),
            reward: RewardConfig::default(),
            seed: 11,
            episode,
            episodes: 8,
        }
    }

    #[test]
    fn a_record_has_the_length_evaluation_counts() {
        for (spiders, flies) in [(1, 1), (2, 3), (4, 10)] {
            let scenario = Scenario::paper(spiders, flies).unwrap();
            let methods: [&dyn Method; 2] = [&Heuristic::Closest, &Heuristic::Random];
            for (m, method) in methods.iter().enumerate() {
                let evaluated = evaluate(
                    &scenario,
                    || method.policy(&scenario).unwrap(),
                    &RewardConfig::default(),
                    8,
                    11,
                    &|| {},
                );
                for (k, result) in evaluated.iter().enumerate() {
                    let replay = record(&scenario, &methods, &spec(k as u64)).unwrap();
                    let track = &replay.tracks[m];
                    assert_eq!(track.length, result.length, "{spiders}×{flies} episode {k}");
                    assert_eq!(track.steps.len(), result.length as usize);
                    assert_eq!(track.captured, result.captured);
                    let captures = track.steps.iter().flat_map(|s| &s.captured_by);
                    assert_eq!(captures.flatten().count(), result.captured as usize);
                    // The recorded components add up to the evaluated reward,
                    // summed in the evaluation's order.
                    let summed: f64 = track
                        .steps
                        .iter()
                        .map(|s| s.rewards.iter().map(|r| f64::from(r.total)).sum::<f64>())
                        .sum();
                    assert!((summed - result.team_reward).abs() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn tracks_start_from_the_same_state_and_chain_their_frames() {
        let scenario = Scenario::paper(3, 5).unwrap();
        let methods: [&dyn Method; 2] = [&Heuristic::Closest, &Heuristic::HungarianGreedy];
        let replay = record(&scenario, &methods, &spec(3)).unwrap();
        assert_eq!(replay.tracks[0].start, replay.tracks[1].start);
        for track in &replay.tracks {
            let mut before = &track.start;
            for step in &track.steps {
                for (i, event) in step.events.iter().enumerate() {
                    let moved = before.spiders[i] != step.after.spiders[i];
                    assert_eq!(moved, *event == Event::Moved);
                }
                before = &step.after;
            }
        }
    }

    #[test]
    fn the_baseline_pays_its_step_component() {
        let scenario = Scenario::paper(2, 2).unwrap();
        let spec = EpisodeSpec {
            reward: RewardConfig::with_scheme(Scheme::Baseline),
            ..spec(0)
        };
        let replay = record(&scenario, &[&Heuristic::Closest], &spec).unwrap();
        let reward = replay.tracks[0].steps[0].rewards[1];
        assert_eq!(
            (reward.total, reward.step, reward.capture),
            (-1.0, -1.0, 0.0)
        );
        assert_eq!(replay.tracks[0].steps[0].allocation, [None, None]);
    }

    #[test]
    fn bad_requests_are_refused() {
        let scenario = Scenario::paper(1, 1).unwrap();
        let past = record(&scenario, &[&Heuristic::Closest], &spec(8)).unwrap_err();
        assert!(past.to_string().contains("episode 8"), "{past}");
        assert!(matches!(
            record(&scenario, &[], &spec(0)),
            Err(ReplayError::NoMethod)
        ));
    }

    #[test]
    fn a_record_round_trips_through_json() {
        let scenario = Scenario::paper(2, 2).unwrap();
        let replay = record(&scenario, &[&Heuristic::Closest], &spec(1)).unwrap();
        let text = serde_json::to_string(&replay).unwrap();
        assert!(text.starts_with("{\"schema_version\":1,"));
        let mut back: Replay = serde_json::from_str(&text).unwrap();
        // serde_json's default float parser may be an ulp off in an f64.
        let (got, want) = (back.tracks[0].team_reward, replay.tracks[0].team_reward);
        assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0));
        back.tracks[0].team_reward = want;
        assert_eq!(back, replay);
    }
}
