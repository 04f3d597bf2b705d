//! MAPPO's training loop: collect a rollout from `E` environments with the
//! current actors, estimate advantages with the centralised critic, and
//! improve both networks with PPO-clip for a few epochs of minibatches.

use std::borrow::Cow;
use std::time::Instant;

use burn::module::Module;
use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};
use pursuit_env::{Action, Scenario, SimRng, Status};
use rand::Rng;

use super::hyperparams::{Credit, ValidMappoConfig};
use super::loss::{LossWeights, Losses, losses_of};
use super::model::{MappoModel, MappoNet, ModelSpec, NetShape};
use crate::common::adam::Adam;
use crate::common::backend::{host, keep_freed_memory};
use crate::common::buffer::{BufferShape, MinibatchData, RolloutBuffer};
use crate::common::clip::clip_global_norm;
use crate::common::curve::{BestModel, CurvePoint, EarlyStopping, EpisodeWindow, Timing, Training};
use crate::common::gradient::Taped;
use crate::common::inference::HostSlotMlp;
use crate::common::network::SlotMlp;
use crate::common::seed::{Stream, rng};
use crate::common::trainer::HostTrainer;
use crate::common::vec_env::{EpisodeStats, VecEnv};
use crate::error::LearnError;

/// Trains MAPPO on `scenario` and returns the best model by the
/// early-stopping criterion, the last model and the learning curve (see
/// [`Training`]); `progress` sees every curve point as it is made (nothing
/// here prints).
///
/// The run is a pure function of `(config, scenario, seed)`: environment
/// resets and fly moves, action sampling, minibatch shuffling and network
/// initialisation all draw from generators derived from `seed`, and every
/// Burn backend used runs single-threaded. Only [`CurvePoint::timing`]
/// differs between two runs.
///
/// Training stops after `total_steps` environment steps, or earlier by
/// SPEC section 6's rule (see
/// [`EarlyStopping`]); the step count
/// is rounded up to whole updates.
pub fn train(
    config: &ValidMappoConfig,
    scenario: Scenario,
    seed: u64,
    progress: &mut dyn FnMut(&CurvePoint),
) -> Result<Training<MappoModel>, LearnError> {
    keep_freed_memory();
    let spec = ModelSpec::new(config, &scenario, seed);
    let shape = spec.shape()?;
    let device = config.backend.device();
    let train_device = device.clone().autodiff();
    let mut net = MappoNet::init(&shape, &mut rng(seed, Stream::Init, 0), &train_device);
    let mut optim = Adam::new(1e-5);
    let mut run = Run::new(config, &spec, &shape, seed, device.clone())?;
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
    let model = |net| MappoModel {
        net,
        spec: spec.clone(),
        shape: shape.clone(),
    };
    let counts = run.venv.steps_per_fly_count();
    Ok(best.into_training(net.valid(), run.steps, curve, counts, model))
}

/// Mean losses of an update's last epoch: policy, value, entropy.
type Diagnostics = [f32; 3];

/// The state of a run between updates.
struct Run<'a> {
    config: &'a ValidMappoConfig,
    shape: &'a NetShape,
    device: Device,
    venv: VecEnv,
    buffer: RolloutBuffer,
    actions: Vec<Action>,
    rewards: Vec<f32>,
    status: Vec<Status>,
    final_global: Vec<f32>,
    finished: Vec<EpisodeStats>,
    window: EpisodeWindow,
    action_rng: SimRng,
    shuffle_rng: SimRng,
    indices: Vec<usize>,
    minibatch: MinibatchData,
    steps: u64,
    updates: u64,
    timing: Timing,
}

impl<'a> Run<'a> {
    fn new(
        config: &'a ValidMappoConfig,
        spec: &ModelSpec,
        shape: &'a NetShape,
        seed: u64,
        device: Device,
    ) -> Result<Run<'a>, LearnError> {
        let scenario = spec.scenario()?;
        let venv = spec.vec_env(seed)?;
        let observer = venv.observer();
        let (n, e) = (scenario.spiders(), config.envs);
        let buffer = RolloutBuffer::new(BufferShape {
            horizon: config.horizon(),
            envs: e,
            spiders: n,
            values: shape.values(),
            agent_len: observer.agent_len(),
            global_len: observer.global_len(),
        });
        Ok(Run {
            config,
            shape,
            device,
            actions: vec![Action::Up; e * n],
            rewards: vec![0.0; e * n],
            status: vec![Status::Running; e],
            final_global: vec![0.0; e * observer.global_len()],
            finished: Vec::new(),
            window: EpisodeWindow::default(),
            action_rng: rng(seed, Stream::Actions, 0),
            shuffle_rng: rng(seed, Stream::Shuffle, 0),
            indices: (0..buffer.samples()).collect(),
            minibatch: MinibatchData::default(),
            buffer,
            venv,
            steps: 0,
            updates: 0,
            timing: Timing::default(),
        })
    }

    /// Fills the buffer with `T` steps of every environment, sampling the
    /// actors' actions, then computes next values and advantages.
    fn collect(&mut self, net: &MappoNet) -> Result<(), LearnError> {
        let s = self.buffer.shape;
        let (n, e, k, a) = (s.spiders, s.envs, s.values, self.shape.actions());
        let mut logp_row = vec![0.0f32; a];
        // The networks do not change while the buffer fills.
        let host_actor = HostSlotMlp::new(&net.actor);
        let host_critic = HostSlotMlp::new(&critic_bank(net));
        for t in 0..s.horizon {
            let (actor, global) = step_slices(&mut self.buffer, t);
            self.venv.observe(actor, global);
            let inference = Instant::now();
            let logits = forward_logits(
                net,
                host_actor.as_ref(),
                self.shape,
                actor,
                [n, e, s.agent_len],
                &self.device,
            );
            let values = forward_values(
                net,
                host_critic.as_ref(),
                self.shape,
                global,
                [e, s.global_len],
                &self.device,
            );
            self.timing.inference_secs += inference.elapsed().as_secs_f64();
            self.buffer.values[t * e * k..(t + 1) * e * k].copy_from_slice(&values);
            for env in 0..e {
                for i in 0..n {
                    let row = (i * e + env) * a;
                    log_softmax_into(&logits[row..row + a], &mut logp_row);
                    let action = sample(&logp_row, &mut self.action_rng);
                    let at = (t * e + env) * n + i;
                    self.buffer.actions[at] = action as u8;
                    self.buffer.logp[at] = logp_row[action];
                    self.actions[env * n + i] = Action::ALL[action];
                }
            }
            self.venv.step(
                &self.actions,
                &mut self.rewards,
                &mut self.status,
                &mut self.final_global,
                &mut self.finished,
            )?;
            self.record_step(t);
        }
        let mut actor = vec![0.0f32; n * e * s.agent_len];
        let mut global = vec![0.0f32; e * s.global_len];
        self.venv.observe(&mut actor, &mut global);
        let inference = Instant::now();
        let bootstrap = forward_values(
            net,
            host_critic.as_ref(),
            self.shape,
            &global,
            [e, s.global_len],
            &self.device,
        );
        self.timing.inference_secs += inference.elapsed().as_secs_f64();
        self.buffer.fill_next_values(&bootstrap);
        self.buffer
            .compute_advantages(self.config.gamma, self.config.gae_lambda);
        if self.config.normalize_advantages {
            self.buffer.normalize_advantages();
        }
        self.window.extend(&self.finished);
        self.finished.clear();
        self.steps += self.config.steps_per_update as u64;
        Ok(())
    }

    /// Copies step `t`'s rewards and statuses into the buffer.
    ///
    /// A truncated episode goes in as terminated: the critic's global state
    /// holds `t / max_steps`, so the time limit is part of the state it
    /// values and nothing follows it (Pardo et al. 2018, "Time Limits in
    /// Reinforcement Learning"). Bootstrapping from `V(s_T)` instead would
    /// ask the critic for the future of a time it never sees in training.
    fn record_step(&mut self, t: usize) {
        let s = self.buffer.shape;
        let (n, e, k) = (s.spiders, s.envs, s.values);
        let scale = self.config.reward_scale;
        for env in 0..e {
            let rewards = &self.rewards[env * n..(env + 1) * n];
            let out = &mut self.buffer.rewards[(t * e + env) * k..(t * e + env + 1) * k];
            match self.config.credit {
                Credit::Individual => out
                    .iter_mut()
                    .zip(rewards)
                    .for_each(|(o, r)| *o = r * scale),
                Credit::Team => out[0] = rewards.iter().sum::<f32>() * scale,
            }
            self.buffer.status[t * e + env] = match self.status[env] {
                Status::Truncated => Status::Terminated,
                status => status,
            };
        }
    }

    /// `epochs` passes of shuffled minibatches over the buffer.
    fn update(
        &mut self,
        mut net: MappoNet,
        optim: &mut Adam,
        device: &Device,
    ) -> (MappoNet, Diagnostics) {
        let c = self.config;
        let weights = LossWeights {
            clip: c.clip,
            value_coef: c.value_coef,
            entropy_coef: c.entropy_coef,
        };
        let mut last_epoch = Vec::new();
        // Both networks' parameters stay on the host through the update
        // (`common::trainer`) while the host trains them; Burn's copy is
        // written back at the end, or before a minibatch the host does not
        // train (Burn's bits either way).
        let mut trainers = Trainers::new(&net);
        for epoch in 0..c.epochs {
            shuffle(&mut self.indices, &mut self.shuffle_rng);
            for chunk in self.indices.chunks(c.minibatch) {
                self.buffer.gather(chunk, &mut self.minibatch);
                let batch = self.minibatch.to_tensors(device);
                let rows = chunk.len();
                let actor_rows = rows * self.shape.spiders / self.shape.actor.groups;
                let actor_dims = [rows * self.shape.spiders, self.shape.actions()];
                let critic_dims = [rows, self.shape.values()];
                let on_host = trainers.as_ref().is_some_and(|t| {
                    t.actor.host().trains(actor_rows) && t.critic.host().trains(rows)
                });
                if let Some(t) = trainers.as_mut().filter(|_| on_host) {
                    let m = &self.minibatch;
                    let actor = Taped::with(
                        Cow::Borrowed(t.actor.host()),
                        &m.actor_obs,
                        actor_rows,
                        actor_dims,
                        device,
                    );
                    let critic = Taped::with(
                        Cow::Borrowed(t.critic.host()),
                        &m.global,
                        rows,
                        critic_dims,
                        device,
                    );
                    let terms = losses_of(actor.leaf.clone(), critic.leaf.clone(), batch, weights);
                    keep_last(epoch + 1 == c.epochs, &terms, &mut last_epoch);
                    let backward = terms.total.backward();
                    let actor_grads = actor.backward(&backward, &m.actor_obs);
                    let critic_grads = critic.backward(&backward, &m.global);
                    let (lr, max_norm) = (c.learning_rate, c.max_grad_norm);
                    t.actor.step(actor_grads, max_norm, lr, optim, &self.device);
                    t.critic
                        .step(critic_grads, max_norm, lr, optim, &self.device);
                    continue;
                }
                if let Some(t) = trainers.take() {
                    net = t.write(net);
                }
                // Each network's gradient on the host where it is Burn's
                // bits (`common::gradient`): Burn differentiates the loss
                // down to leaves holding the logits and the values.
                let actor = Taped::new(
                    &net.actor,
                    &self.minibatch.actor_obs,
                    actor_rows,
                    actor_dims,
                    device,
                );
                let critic_net = critic_bank(&net);
                let critic = Taped::new(
                    &critic_net,
                    &self.minibatch.global,
                    rows,
                    critic_dims,
                    device,
                );
                let logits = Taped::leaf_or(actor.as_ref(), || {
                    net.logits(self.shape, batch.actor_obs.clone())
                });
                let values = Taped::leaf_or(critic.as_ref(), || {
                    net.values(self.shape, batch.global.clone())
                });
                let terms = losses_of(logits, values, batch, weights);
                keep_last(epoch + 1 == c.epochs, &terms, &mut last_epoch);
                let backward = terms.total.backward();
                let (actor, critic) = (
                    actor.map(|taped| taped.backward(&backward, &self.minibatch.actor_obs)),
                    critic.map(|taped| taped.backward(&backward, &self.minibatch.global)),
                );
                let mut grads = GradientsParams::from_grads(backward, &net);
                if let Some(host_grads) = actor {
                    host_grads.register(&net.actor, &self.device, &mut grads);
                }
                if let Some(host_grads) = critic {
                    host_grads.register(&critic_net, &self.device, &mut grads);
                }
                clip_global_norm(&net.actor, &mut grads, c.max_grad_norm);
                clip_global_norm(&net.critic, &mut grads, c.max_grad_norm);
                net = optim.step(c.learning_rate, net, grads);
                trainers = Trainers::new(&net);
            }
        }
        if let Some(t) = trainers {
            net = t.write(net);
        }
        self.updates += 1;
        let means = Tensor::stack::<2>(last_epoch, 0).mean_dim(0).into_data();
        let means = means.as_slice::<f32>().expect("f32 losses");
        (net, [means[0], means[1], means[2]])
    }

    fn point(&self, [policy_loss, value_loss, entropy]: Diagnostics) -> CurvePoint {
        CurvePoint {
            steps: self.steps,
            updates: self.updates,
            episodes: self.window.total(),
            mean_reward: self.window.mean_reward(),
            mean_length: self.window.mean_length(),
            capture_rate: self.window.capture_rate(),
            policy_loss,
            value_loss,
            entropy,
            timing: self.timing,
        }
    }
}

/// The actors' and the critic's parameters on the host through an update.
struct Trainers {
    actor: HostTrainer,
    critic: HostTrainer,
}

impl Trainers {
    /// Both networks' trainers, or `None` unless the host has both.
    fn new(net: &MappoNet) -> Option<Trainers> {
        Some(Trainers {
            actor: HostTrainer::new(&net.actor)?,
            critic: HostTrainer::new(&critic_bank(net))?,
        })
    }

    /// `net` with the host's parameters.
    fn write(self, net: MappoNet) -> MappoNet {
        let critic = SlotMlp {
            slots: None,
            mlp: net.critic,
        };
        MappoNet {
            actor: self.actor.write(net.actor),
            critic: self.critic.write(critic).mlp,
        }
    }
}

/// The critic as a bank without an encoder (the shape the host's networks take).
fn critic_bank(net: &MappoNet) -> SlotMlp {
    SlotMlp {
        slots: None,
        mlp: net.critic.clone(),
    }
}

/// Keeps the detached losses of a minibatch of the last epoch, for the diagnostics.
fn keep_last(last: bool, terms: &Losses, kept: &mut Vec<Tensor<1>>) {
    if last {
        kept.push(Tensor::cat(
            vec![
                terms.policy.clone().detach(),
                terms.value.clone().detach(),
                terms.entropy.clone().detach(),
            ],
            0,
        ));
    }
}

/// Step `t`'s actor observations and global states in the buffer.
fn step_slices(buffer: &mut RolloutBuffer, t: usize) -> (&mut [f32], &mut [f32]) {
    let s = buffer.shape;
    let actor = s.spiders * s.envs * s.agent_len;
    let global = s.envs * s.global_len;
    (
        &mut buffer.actor_obs[t * actor..(t + 1) * actor],
        &mut buffer.global[t * global..(t + 1) * global],
    )
}

/// Actor logits `[N · B, actions]` (agent-major) of observations `[N, B, len]`, on the host:
/// computed there by `host_actor` (the actors' [`HostSlotMlp`]) where it
/// is there, with the same bits (see [`crate::common::inference`]), through
/// Burn otherwise.
pub(crate) fn forward_logits(
    net: &MappoNet,
    host_actor: Option<&HostSlotMlp>,
    shape: &NetShape,
    obs: &[f32],
    dims: [usize; 3],
    device: &Device,
) -> Vec<f32> {
    if let Some(actor) = host_actor {
        // The rows of each actor, as `MappoNet::logits` groups them.
        return actor.forward(obs, shape.spiders * dims[1] / shape.actor.groups);
    }
    let input = Tensor::<3>::from_data(TensorData::new(obs.to_vec(), dims), device);
    host(net.logits(shape, input))
}

/// Critic values `[B, K]` of global states `[B, len]`, on the host:
/// computed there by `host_critic` (the critic as a [`HostSlotMlp`]) where
/// it is there, with the same bits, through Burn otherwise.
pub(crate) fn forward_values(
    net: &MappoNet,
    host_critic: Option<&HostSlotMlp>,
    shape: &NetShape,
    global: &[f32],
    dims: [usize; 2],
    device: &Device,
) -> Vec<f32> {
    if let Some(critic) = host_critic {
        return critic.forward(global, dims[0]);
    }
    let input = Tensor::<2>::from_data(TensorData::new(global.to_vec(), dims), device);
    host(net.values(shape, input))
}

/// `out = logits − logsumexp(logits)`, computed stably.
pub(crate) fn log_softmax_into(logits: &[f32], out: &mut [f32]) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let sum: f32 = logits.iter().map(|&l| (l - max).exp()).sum();
    let log_sum = max + sum.ln();
    for (o, &l) in out.iter_mut().zip(logits) {
        *o = l - log_sum;
    }
}

/// An index drawn with probabilities `exp(logp)`.
pub(crate) fn sample(logp: &[f32], rng: &mut SimRng) -> usize {
    let u: f32 = rng.random();
    let mut cumulative = 0.0;
    for (i, &l) in logp.iter().enumerate() {
        cumulative += l.exp();
        if u < cumulative {
            return i;
        }
    }
    // Rounding left the total just under 1: the last action takes the rest.
    logp.len() - 1
}

/// Fisher–Yates.
pub(crate) fn shuffle(indices: &mut [usize], rng: &mut SimRng) {
    for i in (1..indices.len()).rev() {
        let j = rng.random_range(0..=i);
        indices.swap(i, j);
    }
}
