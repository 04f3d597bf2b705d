//! The set architecture's training loop: MAPPO's, over a mix of spider
//! counts. Each spider count of `spider_mix` has its own vectorised
//! environment (with the fly mix inside it) and an equal share of `envs`;
//! every spider of every world is one row of the rollout, so one step of
//! all worlds is one actor and one critic forward pass, and a minibatch
//! mixes rows of every size.

use std::time::Instant;

use burn::module::Module;
use burn::optim::GradientsParams;
use burn::tensor::{Device, Int, Tensor, TensorData};
use pursuit_env::{Action, Scenario, SimRng, Status};
use pursuit_vecenv::{Exec, Final};

use super::SetModel;
use super::net::SetNet;
use super::tokens::TokenLayout;
use crate::common::adam::Adam;
use crate::common::backend::{host, keep_freed_memory};
use crate::common::clip::clip_global_norm;
use crate::common::curve::{BestModel, CurvePoint, EarlyStopping, EpisodeWindow, Timing, Training};
use crate::common::gae::{GaeColumn, gae};
use crate::common::seed::{Stream, derive, rng};
use crate::common::vec_env::{EpisodeStats, VecEnv};
use crate::error::LearnError;
use crate::mappo::algorithm::{log_softmax_into, sample, shuffle};
use crate::mappo::hyperparams::{Credit, ValidMappoConfig};
use crate::mappo::loss::{clipped_surrogate, entropy, log_probs};
use crate::mappo::model::ModelSpec;

/// Trains one set-architecture model on `spider_mix` × `fly_mix` (each
/// empty list meaning `scenario`'s count) under `scenario`'s rules, and
/// returns the best model by the early-stopping criterion, the last and
/// the learning curve, exactly as [`crate::mappo::train`] does; the run is
/// a pure function of `(config, scenario, seed)`.
///
/// The early-stopping criterion is the mean over spider counts of each
/// count's windowed mean episode reward (itself a mean over fly counts),
/// so every cell of the mix weighs the same.
pub fn train(
    config: &ValidMappoConfig,
    scenario: Scenario,
    seed: u64,
    progress: &mut dyn FnMut(&CurvePoint),
) -> Result<Training<SetModel>, LearnError> {
    keep_freed_memory();
    let spiders = match config.spider_mix.as_slice() {
        [] => vec![scenario.spiders()],
        mix => mix.to_vec(),
    };
    let most = *spiders.iter().max().expect("at least one count");
    let flies = config.obs.slots_for(scenario.flies(), &config.fly_mix);
    let largest = Scenario::new(*scenario.rules(), most, flies)?;
    let mut spec = ModelSpec::new(config, &largest, seed);
    spec.config.architecture = super::Architecture::Set;
    let shape = spec.set_shape();
    let device = config.backend.device();
    let train_device = device.clone().autodiff();
    let mut net = SetNet::init(&shape, &mut rng(seed, Stream::Init, 0), &train_device);
    let mut optim = Adam::new(1e-5);
    let mut run = Run::new(config, &spec, &spiders, seed, device)?;
    let mut curve = Vec::new();
    let mut best = BestModel::new(EarlyStopping::new(config.patience));
    let start = Instant::now();
    while run.steps < config.total_steps {
        let rollout_start = Instant::now();
        run.collect(&net.valid())?;
        run.timing.rollout_secs += rollout_start.elapsed().as_secs_f64();
        let update_start = Instant::now();
        let diagnostics;
        (net, diagnostics) = run.update(net, &mut optim, &train_device);
        run.timing.update_secs += update_start.elapsed().as_secs_f64();
        run.timing.steps_per_second = run.steps as f64 / start.elapsed().as_secs_f64();
        let point = run.point(diagnostics);
        progress(&point);
        curve.push(point);
        if best.observe(run.steps, point.mean_reward, || net.valid()) {
            break;
        }
    }
    let counts = run.steps_per_fly_count();
    let model = |net| SetModel {
        net,
        spec: spec.clone(),
    };
    Ok(best.into_training(net.valid(), run.steps, curve, counts, model))
}

/// Mean losses of an update's last epoch: policy, value, entropy.
type Diagnostics = [f32; 3];

/// The worlds of one spider count.
struct Group {
    spiders: usize,
    venv: VecEnv,
    /// First row of the group in a step's rows (its rows are agent-major:
    /// `first + i · E + e`).
    first: usize,
    actor: Vec<f32>,
    global: Vec<f32>,
    actions: Vec<Action>,
    rewards: Vec<f32>,
    status: Vec<Status>,
    finished: Vec<EpisodeStats>,
    window: EpisodeWindow,
}

impl Group {
    fn envs(&self) -> usize {
        self.venv.len()
    }

    /// Writes the group's token rows of the current states into `rows`
    /// (a whole step's rows).
    fn write_tokens(&mut self, layout: &TokenLayout, rows: &mut [f32]) {
        self.venv.observe(&mut self.actor, &mut self.global);
        let (n, e) = (self.spiders, self.envs());
        let agent_len = self.actor.len() / (n * e);
        let global_len = self.global.len() / e;
        let width = layout.len();
        for i in 0..n {
            for env in 0..e {
                let obs = &self.actor[(i * e + env) * agent_len..][..agent_len];
                let global = &self.global[env * global_len..][..global_len];
                let row = self.first + i * e + env;
                layout.write_row(n, i, obs, Some(global), &mut rows[row * width..][..width]);
            }
        }
    }
}

/// The state of a run between updates; per-row arrays are `[T, R]`.
struct Run<'a> {
    config: &'a ValidMappoConfig,
    device: Device,
    layout: TokenLayout,
    /// Actions of the rules, the actor's outputs per row.
    action_count: usize,
    groups: Vec<Group>,
    /// Rows per step `R`: every spider of every world.
    rows: usize,
    horizon: usize,
    tokens: Vec<f32>,
    actions: Vec<u8>,
    logp: Vec<f32>,
    values: Vec<f32>,
    rewards: Vec<f32>,
    status: Vec<Status>,
    advantages: Vec<f32>,
    returns: Vec<f32>,
    bootstrap: Vec<f32>,
    action_rng: SimRng,
    shuffle_rng: SimRng,
    indices: Vec<usize>,
    steps: u64,
    updates: u64,
    timing: Timing,
}

impl<'a> Run<'a> {
    fn new(
        config: &'a ValidMappoConfig,
        spec: &ModelSpec,
        spiders: &[usize],
        seed: u64,
        device: Device,
    ) -> Result<Run<'a>, LearnError> {
        let envs = config.envs / spiders.len();
        let most = *spiders.iter().max().expect("at least one count");
        let layout = spec.token_layout(most - 1, spec.max_flies);
        let obs = config.obs.to_obs_config();
        let obs = pursuit_env::ObsConfig {
            max_flies: Some(spec.max_flies),
            ..obs
        };
        let mut groups = Vec::with_capacity(spiders.len());
        let mut rows = 0;
        for (g, &n) in spiders.iter().enumerate() {
            let scenario = Scenario::new(spec.rules, n, spec.max_flies)?;
            // The first group keeps the run's own episode stream, so a
            // one-count run steps the episodes a slots run would.
            let group_seed = match g {
                0 => seed,
                g => derive(seed, Stream::Episode, u64::MAX - g as u64),
            };
            let venv = VecEnv::with_fly_counts(
                scenario,
                &config.fly_mix,
                obs,
                config.reward,
                envs,
                group_seed,
            )?;
            let observer = venv.observer();
            groups.push(Group {
                spiders: n,
                first: rows,
                actor: vec![0.0; n * envs * observer.agent_len()],
                global: vec![0.0; envs * observer.global_len()],
                actions: vec![Action::Stay; envs * n],
                rewards: vec![0.0; envs * n],
                status: vec![Status::Running; envs],
                finished: Vec::new(),
                window: EpisodeWindow::default(),
                venv,
            });
            rows += n * envs;
        }
        let horizon = config.horizon();
        let samples = horizon * rows;
        Ok(Run {
            config,
            device,
            layout,
            action_count: spec.rules.action_count(),
            groups,
            rows,
            horizon,
            tokens: vec![0.0; samples * layout.len()],
            actions: vec![0; samples],
            logp: vec![0.0; samples],
            values: vec![0.0; samples],
            rewards: vec![0.0; samples],
            status: vec![Status::Running; samples],
            advantages: vec![0.0; samples],
            returns: vec![0.0; samples],
            bootstrap: vec![0.0; rows],
            action_rng: rng(seed, Stream::Actions, 0),
            shuffle_rng: rng(seed, Stream::Shuffle, 0),
            indices: (0..samples).collect(),
            steps: 0,
            updates: 0,
            timing: Timing::default(),
        })
    }

    /// Fills the rollout with `T` steps of every world, then computes the
    /// advantages.
    fn collect(&mut self, net: &SetNet) -> Result<(), LearnError> {
        let (r, width) = (self.rows, self.layout.len());
        let a = self.action_count;
        let mut logp_row = vec![0.0f32; a];
        for t in 0..self.horizon {
            let step_tokens = &mut self.tokens[t * r * width..(t + 1) * r * width];
            for group in &mut self.groups {
                group.write_tokens(&self.layout, step_tokens);
            }
            let inference = Instant::now();
            let input = Tensor::<2>::from_data(
                TensorData::new(step_tokens.to_vec(), [r, width]),
                &self.device,
            );
            let logits = host(net.actor.forward(input.clone(), &self.layout));
            let values = host(net.critic.forward(input, &self.layout));
            self.timing.inference_secs += inference.elapsed().as_secs_f64();
            self.values[t * r..(t + 1) * r].copy_from_slice(&values);
            for row in 0..r {
                log_softmax_into(&logits[row * a..(row + 1) * a], &mut logp_row);
                let action = sample(&logp_row, &mut self.action_rng);
                self.actions[t * r + row] = action as u8;
                self.logp[t * r + row] = logp_row[action];
            }
            for group in &mut self.groups {
                let (n, e) = (group.spiders, group.envs());
                for i in 0..n {
                    for env in 0..e {
                        let action = self.actions[t * r + group.first + i * e + env];
                        group.actions[env * n + i] = Action::ALL[usize::from(action)];
                    }
                }
                group.venv.advance(
                    &group.actions,
                    &mut group.rewards,
                    &mut group.status,
                    Final::Discard,
                    &mut group.finished,
                    Exec::Sequential,
                )?;
            }
            self.record_step(t);
        }
        let mut last = vec![0.0f32; r * width];
        for group in &mut self.groups {
            group.write_tokens(&self.layout, &mut last);
        }
        let inference = Instant::now();
        let input = Tensor::<2>::from_data(TensorData::new(last, [r, width]), &self.device);
        self.bootstrap = host(net.critic.forward(input, &self.layout));
        self.timing.inference_secs += inference.elapsed().as_secs_f64();
        self.compute_advantages();
        for group in &mut self.groups {
            group.window.extend(&group.finished);
            group.finished.clear();
        }
        self.steps += self.config.steps_per_update as u64;
        Ok(())
    }

    /// Copies step `t`'s rewards and statuses into the rollout. A
    /// truncated episode goes in as terminated, as in the slots loop: the
    /// critic sees `t / max_steps`, so nothing follows the time limit.
    fn record_step(&mut self, t: usize) {
        let r = self.rows;
        let scale = self.config.reward_scale;
        for group in &self.groups {
            let (n, e) = (group.spiders, group.envs());
            for env in 0..e {
                let rewards = &group.rewards[env * n..(env + 1) * n];
                let team: f32 = rewards.iter().sum();
                let status = match group.status[env] {
                    Status::Truncated => Status::Terminated,
                    status => status,
                };
                for (i, &own) in rewards.iter().enumerate() {
                    let at = t * r + group.first + i * e + env;
                    self.rewards[at] = scale
                        * match self.config.credit {
                            Credit::Individual => own,
                            Credit::Team => team,
                        };
                    self.status[at] = status;
                }
            }
        }
    }

    /// GAE along each row's column, then (if configured) normalisation.
    fn compute_advantages(&mut self) {
        let (r, h) = (self.rows, self.horizon);
        let mut column: [Vec<f32>; 5] = std::array::from_fn(|_| vec![0.0; h]);
        let mut status = vec![Status::Running; h];
        for row in 0..r {
            let [rewards, values, next, advantages, returns] = &mut column;
            for t in 0..h {
                rewards[t] = self.rewards[t * r + row];
                values[t] = self.values[t * r + row];
                next[t] = if t + 1 < h {
                    self.values[(t + 1) * r + row]
                } else {
                    self.bootstrap[row]
                };
                status[t] = self.status[t * r + row];
            }
            let gamma = self.config.gamma;
            let lambda = self.config.gae_lambda;
            let col = GaeColumn {
                rewards,
                values,
                next_values: next,
                status: &status,
            };
            gae(col, gamma, lambda, advantages, returns);
            for t in 0..h {
                self.advantages[t * r + row] = advantages[t];
                self.returns[t * r + row] = returns[t];
            }
        }
        if self.config.normalize_advantages {
            let n = self.advantages.len() as f64;
            let mean = self.advantages.iter().map(|&a| f64::from(a)).sum::<f64>() / n;
            let var = self
                .advantages
                .iter()
                .map(|&a| (f64::from(a) - mean).powi(2))
                .sum::<f64>()
                / n;
            let std = var.sqrt() + 1e-8;
            for a in &mut self.advantages {
                *a = ((f64::from(*a) - mean) / std) as f32;
            }
        }
    }

    /// `epochs` passes of shuffled minibatches over the rollout: as many
    /// minibatches per pass as the slots loop makes (`steps_per_update /
    /// minibatch`), each of rows of every size.
    fn update(
        &mut self,
        mut net: SetNet,
        optim: &mut Adam,
        device: &Device,
    ) -> (SetNet, Diagnostics) {
        let c = self.config;
        let per_pass = (c.steps_per_update / c.minibatch).max(1);
        let chunk = self.indices.len().div_ceil(per_pass);
        let width = self.layout.len();
        let mut last_epoch = Vec::new();
        for epoch in 0..c.epochs {
            shuffle(&mut self.indices, &mut self.shuffle_rng);
            for batch in self.indices.chunks(chunk) {
                let b = batch.len();
                // Gathered straight into the tensor's buffer, sized once: one
                // copy per row.
                let mut tokens = Vec::with_capacity(b * width);
                for &i in batch {
                    tokens.extend_from_slice(&self.tokens[i * width..(i + 1) * width]);
                }
                let pick =
                    |values: &[f32]| -> Vec<f32> { batch.iter().map(|&i| values[i]).collect() };
                let input = Tensor::<2>::from_data(TensorData::new(tokens, [b, width]), device);
                let actions: Vec<i64> = batch.iter().map(|&i| i64::from(self.actions[i])).collect();
                let actions = Tensor::<2, Int>::from_data(TensorData::new(actions, [b, 1]), device);
                let old_logp =
                    Tensor::<1>::from_data(TensorData::new(pick(&self.logp), [b]), device);
                let advantages =
                    Tensor::<1>::from_data(TensorData::new(pick(&self.advantages), [b]), device);
                let returns =
                    Tensor::<2>::from_data(TensorData::new(pick(&self.returns), [b, 1]), device);
                let logits = net.actor.forward(input.clone(), &self.layout);
                let (logp, logp_all) = log_probs(logits, actions);
                let policy = clipped_surrogate(logp, old_logp, advantages, c.clip);
                let entropy = entropy(logp_all);
                let values = net.critic.forward(input, &self.layout);
                let value = (values - returns).square().mean();
                let total = policy.clone() + value.clone().mul_scalar(c.value_coef)
                    - entropy.clone().mul_scalar(c.entropy_coef);
                if epoch + 1 == c.epochs {
                    last_epoch.push(Tensor::cat(
                        vec![policy.detach(), value.detach(), entropy.detach()],
                        0,
                    ));
                }
                let mut grads = GradientsParams::from_grads(total.backward(), &net);
                clip_global_norm(&net.actor, &mut grads, c.max_grad_norm);
                clip_global_norm(&net.critic, &mut grads, c.max_grad_norm);
                net = optim.step(c.learning_rate, net, grads);
            }
        }
        self.updates += 1;
        let means = Tensor::stack::<2>(last_epoch, 0).mean_dim(0).into_data();
        let means = means.as_slice::<f32>().expect("f32 losses");
        (net, [means[0], means[1], means[2]])
    }

    /// The mean over spider counts of each count's windowed mean (counts
    /// with no finished episode yet left out).
    fn mean(&self, f: impl Fn(&EpisodeWindow) -> Option<f32>) -> Option<f32> {
        let means: Vec<f32> = self.groups.iter().filter_map(|g| f(&g.window)).collect();
        (!means.is_empty()).then(|| means.iter().sum::<f32>() / means.len() as f32)
    }

    fn point(&self, [policy_loss, value_loss, entropy]: Diagnostics) -> CurvePoint {
        CurvePoint {
            steps: self.steps,
            updates: self.updates,
            episodes: self.groups.iter().map(|g| g.window.total()).sum(),
            mean_reward: self.mean(EpisodeWindow::mean_reward),
            mean_length: self.mean(EpisodeWindow::mean_length),
            capture_rate: self.mean(EpisodeWindow::capture_rate),
            policy_loss,
            value_loss,
            entropy,
            timing: self.timing,
        }
    }

    /// Steps of each fly count over every spider count, by fly count.
    fn steps_per_fly_count(&self) -> Vec<(usize, u64)> {
        let mut counts: Vec<(usize, u64)> = Vec::new();
        for group in &self.groups {
            for (flies, steps) in group.venv.steps_per_fly_count() {
                match counts.iter_mut().find(|(f, _)| *f == flies) {
                    Some((_, total)) => *total += steps,
                    None => counts.push((flies, steps)),
                }
            }
        }
        counts
    }
}
