//! Learning curves and the early-stopping rule of SPEC section 6.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::common::vec_env::EpisodeStats;

/// Where the time of a training run went, cumulative, in seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Collecting rollouts: environment steps, observations, rewards and the
    /// policy's forward passes.
    pub rollout_secs: f64,
    /// Of `rollout_secs`, the networks' forward passes (Burn).
    pub inference_secs: f64,
    /// Updates: GAE, minibatch gathers, forward and backward passes, clipping, Adam.
    pub update_secs: f64,
    /// Environment steps per second of wall time so far.
    pub steps_per_second: f64,
}

/// One point of a learning curve, written after every update.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Environment steps so far (over all parallel environments).
    pub steps: u64,
    /// Updates so far.
    pub updates: u64,
    /// Episodes finished so far.
    pub episodes: u64,
    /// Mean team reward of the last (up to) [`EpisodeWindow::CAPACITY`]
    /// finished episodes; `None` before the first.
    pub mean_reward: Option<f32>,
    /// Mean length of the same episodes.
    pub mean_length: Option<f32>,
    /// Share of the same episodes that captured every fly.
    pub capture_rate: Option<f32>,
    /// Mean clipped surrogate loss over the update's last epoch.
    pub policy_loss: f32,
    /// Mean value loss over the update's last epoch.
    pub value_loss: f32,
    /// Mean policy entropy over the update's last epoch.
    pub entropy: f32,
    /// Wall-clock figures; the only fields that differ between two runs with
    /// one seed.
    pub timing: Timing,
}

impl CurvePoint {
    /// The point without its wall-clock figures, for comparing runs.
    pub fn without_timing(mut self) -> CurvePoint {
        self.timing = Timing::default();
        self
    }
}

/// The most recent finished episodes, the window the curve's means use.
///
/// Episodes are kept per fly count, up to [`EpisodeWindow::CAPACITY`] of
/// each, and every mean is the mean over fly counts of each count's mean.
/// With one fly count this is the plain mean of the last 100 episodes; under
/// a fly mix it keeps the share of each count fixed, so that the curve (and
/// early stopping) does not follow which counts happened to finish lately:
/// a 10-fly episode earns about ten times the reward of a 1-fly one.
#[derive(Clone, Debug, Default)]
pub struct EpisodeWindow {
    /// `(flies, most recent episodes with that many flies)`, by fly count.
    strata: Vec<(usize, VecDeque<EpisodeStats>)>,
    total: u64,
}

impl EpisodeWindow {
    /// Episodes kept per fly count (as Stable-Baselines' `ep_rew_mean`).
    pub const CAPACITY: usize = 100;

    /// Adds finished episodes.
    pub fn extend(&mut self, finished: &[EpisodeStats]) {
        for &episode in finished {
            let at = match self
                .strata
                .binary_search_by_key(&episode.flies, |(flies, _)| *flies)
            {
                Ok(at) => at,
                Err(at) => {
                    self.strata.insert(at, (episode.flies, VecDeque::new()));
                    at
                }
            };
            let recent = &mut self.strata[at].1;
            if recent.len() == Self::CAPACITY {
                recent.pop_front();
            }
            recent.push_back(episode);
            self.total += 1;
        }
    }

    /// Episodes finished so far.
    pub fn total(&self) -> u64 {
        self.total
    }

    fn mean(&self, f: impl Fn(&EpisodeStats) -> f32) -> Option<f32> {
        let means = self
            .strata
            .iter()
            .map(|(_, recent)| recent.iter().map(&f).sum::<f32>() / recent.len() as f32);
        (!self.strata.is_empty()).then(|| means.sum::<f32>() / self.strata.len() as f32)
    }

    /// Mean team reward.
    pub fn mean_reward(&self) -> Option<f32> {
        self.mean(|e| e.reward)
    }

    /// Mean length.
    pub fn mean_length(&self) -> Option<f32> {
        self.mean(|e| e.length as f32)
    }

    /// Share of episodes that captured every fly.
    pub fn capture_rate(&self) -> Option<f32> {
        self.mean(|e| f32::from(u8::from(e.terminated)))
    }
}

/// A finished training run: the model that was best by the early-stopping
/// criterion, the last model, and the learning curve.
///
/// SPEC section 6 stops a run `patience` steps after its best mean episode
/// reward, so the last model is that much training past its best; `best` is
/// the one to evaluate, `last` the one to resume from. Both carry the same
/// description (configuration, scenario, seed).
#[derive(Clone, Debug)]
pub struct Training<M> {
    /// The model right after the update whose mean episode reward (the
    /// curve's `mean_reward`, [`EarlyStopping`]'s criterion) was the
    /// highest; the last model if no episode ever finished.
    pub best: M,
    /// Environment steps at `best` (the last step when no episode finished).
    pub best_step: u64,
    /// The model at the end of the run.
    pub last: M,
    /// One point per update (MAPPO) or per `steps_per_point` (DQN).
    pub curve: Vec<CurvePoint>,
    /// Environment steps with each fly count of the training, as
    /// `(flies, steps)` (one entry without a fly mix).
    pub steps_per_fly_count: Vec<(usize, u64)>,
}

/// Tracks the best model of a run by [`EarlyStopping`]'s criterion.
#[derive(Clone, Debug)]
pub(crate) struct BestModel<N> {
    stopping: EarlyStopping,
    best: Option<N>,
}

impl<N> BestModel<N> {
    pub(crate) fn new(stopping: EarlyStopping) -> BestModel<N> {
        BestModel {
            stopping,
            best: None,
        }
    }

    /// Records the mean reward after `steps`, keeping `snapshot()` when it
    /// is a new best; returns whether to stop.
    pub(crate) fn observe(
        &mut self,
        steps: u64,
        mean_reward: Option<f32>,
        snapshot: impl FnOnce() -> N,
    ) -> bool {
        let stop = self.stopping.observe(steps, mean_reward);
        if self.stopping.best().is_some_and(|(_, at)| at == steps) {
            self.best = Some(snapshot());
        }
        stop
    }

    /// The finished run, `last` being the network after `steps` steps: the
    /// best network (`last` when no mean was measured) and `last`, each
    /// made a model by `model`.
    pub(crate) fn into_training<M>(
        self,
        last: N,
        steps: u64,
        curve: Vec<CurvePoint>,
        steps_per_fly_count: Vec<(usize, u64)>,
        model: impl Fn(N) -> M,
    ) -> Training<M>
    where
        N: Clone,
    {
        let (best, best_step) = match (self.best, self.stopping.best()) {
            (Some(best), Some((_, at))) => (best, at),
            _ => (last.clone(), steps),
        };
        Training {
            best: model(best),
            best_step,
            last: model(last),
            curve,
            steps_per_fly_count,
        }
    }
}

/// SPEC section 6's rule: stop when the mean episode reward has not
/// improved for `patience` environment steps (`0`: never), optionally not
/// counting the first `warmup` steps.
#[derive(Clone, Debug)]
pub struct EarlyStopping {
    patience: u64,
    warmup: u64,
    best: Option<(f32, u64)>,
}

impl EarlyStopping {
    /// A rule with the given patience.
    pub fn new(patience: u64) -> EarlyStopping {
        EarlyStopping::with_warmup(patience, 0)
    }

    /// A rule whose patience starts counting at `warmup` steps at the
    /// earliest: DQN's, whose rewards during the ε decay measure its
    /// exploration more than its policy (a run stopped there is one that
    /// never played greedily; docs/DECISIONS.md, "DQN's early stopping").
    pub fn with_warmup(patience: u64, warmup: u64) -> EarlyStopping {
        EarlyStopping {
            patience,
            warmup,
            best: None,
        }
    }

    /// Records the mean reward after `steps`; returns whether to stop.
    /// Patience counts from the first measured mean, so a run whose
    /// episodes take long to finish is not stopped before it starts.
    pub fn observe(&mut self, steps: u64, mean_reward: Option<f32>) -> bool {
        let Some(reward) = mean_reward else {
            return false;
        };
        match self.best {
            Some((best, _)) if reward <= best => {}
            _ => self.best = Some((reward, steps)),
        }
        let (_, since) = self.best.expect("set above");
        self.patience > 0 && steps >= self.warmup && steps - since.max(self.warmup) >= self.patience
    }

    /// The best mean reward so far and the step it was reached at.
    pub fn best(&self) -> Option<(f32, u64)> {
        self.best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(reward: f32, flies: usize) -> EpisodeStats {
        EpisodeStats {
            reward,
            length: 1,
            terminated: true,
            flies,
        }
    }

    #[test]
    fn the_window_averages_fly_counts_equally() {
        let mut window = EpisodeWindow::default();
        assert_eq!(window.mean_reward(), None);
        window.extend(&[episode(1.0, 1), episode(3.0, 1)]);
        assert_eq!(window.mean_reward(), Some(2.0));
        // Three 10-fly episodes weigh as much as the two 1-fly ones.
        window.extend(&[episode(10.0, 10), episode(20.0, 10), episode(30.0, 10)]);
        assert_eq!(window.mean_reward(), Some(11.0));
        assert_eq!(window.total(), 5);
        let many: Vec<_> = (0..150).map(|i| episode(i as f32, 1)).collect();
        let mut one = EpisodeWindow::default();
        one.extend(&many);
        // The last 100 of one count: 50..150.
        assert_eq!(one.mean_reward(), Some(99.5));
    }

    #[test]
    fn stops_after_patience_without_improvement() {
        let mut rule = EarlyStopping::new(100);
        assert!(!rule.observe(10, None));
        assert!(!rule.observe(50, Some(1.0)));
        assert!(!rule.observe(100, Some(2.0)));
        assert!(!rule.observe(150, Some(1.5)));
        assert!(!rule.observe(199, Some(2.0)), "equal is not better");
        assert!(rule.observe(200, Some(1.9)));
        assert_eq!(rule.best(), Some((2.0, 100)));
        let mut late = EarlyStopping::with_warmup(100, 1_000);
        assert!(!late.observe(50, Some(5.0)));
        assert!(!late.observe(999, Some(1.0)), "no stop during the warmup");
        assert!(
            !late.observe(1_099, Some(1.0)),
            "patience counts from the warmup's end"
        );
        assert!(late.observe(1_100, Some(1.0)));
        assert_eq!(late.best(), Some((5.0, 50)));
        let mut never = EarlyStopping::new(0);
        assert!(!never.observe(1, Some(1.0)));
        assert!(!never.observe(1_000_000, Some(0.0)));
    }
}
