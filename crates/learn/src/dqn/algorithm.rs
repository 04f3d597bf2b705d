//! DQN's training loop: step `E` environments with ε-greedy actions from
//! the online networks, store every spider's transition in the replay
//! buffer, and every `train_every` environment steps take one gradient step
//! on a sampled minibatch against the target networks, which copy the
//! online networks every `target_update` environment steps.

use std::borrow::Cow;
use std::time::Instant;

use burn::module::Module;
use burn::optim::GradientsParams;
use burn::tensor::{Device, Int, Tensor, TensorData};
use pursuit_env::{Action, Scenario, SimRng, Status};
use rand::Rng;

use super::hyperparams::ValidDqnConfig;
use super::loss::{TdInputs, huber, td_targets};
use super::model::{DqnModel, ModelSpec, QShape};
use crate::common::adam::Adam;
use crate::common::backend::keep_freed_memory;
use crate::common::clip::clip_global_norm;
use crate::common::curve::{BestModel, CurvePoint, EarlyStopping, EpisodeWindow, Timing, Training};
use crate::common::gradient::Taped;
use crate::common::inference::{HostSlotMlp, forward_either};
use crate::common::network::{SlotMlp, argmax};
use crate::common::replay::{ReplayBatch, ReplayBuffer, ReplayShape, StepBatch};
use crate::common::seed::{Stream, rng};
use crate::common::trainer::Trained;
use crate::common::vec_env::{EpisodeStats, VecEnv};
use crate::error::LearnError;

/// Trains independent DQN learners on `scenario` and returns the best
/// (online) networks by the early-stopping criterion, the last ones and the
/// learning curve (see [`Training`]); `progress` sees every curve point as
/// it is made (nothing here prints).
///
/// The run is a pure function of `(config, scenario, seed)`: environment
/// resets and fly moves, ε-greedy draws, replay sampling and network
/// initialisation all draw from generators derived from `seed`. Only
/// [`CurvePoint::timing`] differs between two runs.
///
/// A curve point is made every `steps_per_point` environment steps and at
/// the end. Its `policy_loss` and `value_loss` both hold the mean Huber TD
/// loss of the gradient steps since the previous point (0 before learning
/// starts), its `entropy` holds ε, and `updates` counts gradient steps.
/// Training stops after `total_steps` environment steps (rounded up to a
/// multiple of `envs`), or earlier by MAPPO's early-stopping rule, whose
/// patience starts counting once ε has decayed ([`EarlyStopping::with_warmup`]).
pub fn train(
    config: &ValidDqnConfig,
    scenario: Scenario,
    seed: u64,
    progress: &mut dyn FnMut(&CurvePoint),
) -> Result<Training<DqnModel>, LearnError> {
    keep_freed_memory();
    let spec = ModelSpec::new(config, &scenario, seed);
    let shape = spec.shape()?;
    let device = config.backend.device();
    let train_device = device.clone().autodiff();
    // The online networks' parameters stay on the host through the run
    // where the host trains them (`common::trainer`).
    let mut online = Trained::new(SlotMlp::init(
        shape.slots,
        &shape.bank,
        1.0,
        &mut rng(seed, Stream::Init, 0),
        &train_device,
    ));
    let mut target = Target::new(online.net().valid());
    let mut optim = Adam::new(1e-5);
    let mut run = Run::new(config, &spec, &shape, seed, device)?;
    let mut curve = Vec::new();
    let mut best = BestModel::new(EarlyStopping::with_warmup(
        config.patience,
        config.exploration_steps(),
    ));
    let start = Instant::now();
    while run.steps < config.total_steps {
        let acting = Instant::now();
        run.act_and_step(&mut online)?;
        run.timing.rollout_secs += acting.elapsed().as_secs_f64();
        let updating = Instant::now();
        for _ in 0..run.gradient_steps_due() {
            run.update(&mut online, &target, &mut optim, &train_device);
        }
        if run.crossed(config.target_update) {
            target = Target::new(online.net().valid());
        }
        run.timing.update_secs += updating.elapsed().as_secs_f64();
        if run.crossed(config.steps_per_point) || run.steps >= config.total_steps {
            run.timing.steps_per_second = run.steps as f64 / start.elapsed().as_secs_f64();
            let point = run.point();
            progress(&point);
            curve.push(point);
            if best.observe(run.steps, point.mean_reward, || online.net().valid()) {
                break;
            }
        }
    }
    let model = |net| DqnModel {
        net,
        spec: spec.clone(),
        shape: shape.clone(),
    };
    let counts = run.venv.steps_per_fly_count();
    Ok(best.into_training(online.net().valid(), run.steps, curve, counts, model))
}

/// The target networks, with their host copy where it computes their
/// values (see [`crate::common::inference`]): they change only every
/// `target_update` steps, so the copy is made once per change.
struct Target {
    net: SlotMlp,
    host: Option<HostSlotMlp>,
}

impl Target {
    fn new(net: SlotMlp) -> Target {
        let host = HostSlotMlp::new(&net);
        Target { net, host }
    }
}

/// The state of a run between environment steps.
struct Run<'a> {
    config: &'a ValidDqnConfig,
    shape: &'a QShape,
    device: Device,
    venv: VecEnv,
    replay: ReplayBuffer,
    /// Local observations `[N, E, len]` before the step.
    obs: Vec<f32>,
    /// After the step and any reset: the next step's `obs`.
    next_obs: Vec<f32>,
    /// Where an episode ended, the observations it ended in.
    final_obs: Vec<f32>,
    /// The transitions' next observations: `next_obs`, except where an
    /// episode ended (`final_obs` there).
    transition_next: Vec<f32>,
    actions: Vec<Action>,
    action_index: Vec<u8>,
    rewards: Vec<f32>,
    scaled: Vec<f32>,
    status: Vec<Status>,
    terminal: Vec<bool>,
    finished: Vec<EpisodeStats>,
    window: EpisodeWindow,
    action_rng: SimRng,
    replay_rng: SimRng,
    batch: ReplayBatch,
    targets: Vec<f32>,
    /// Detached losses of the gradient steps since the last curve point.
    losses: Vec<Tensor<1>>,
    steps: u64,
    updates: u64,
    timing: Timing,
}

impl<'a> Run<'a> {
    fn new(
        config: &'a ValidDqnConfig,
        spec: &ModelSpec,
        shape: &'a QShape,
        seed: u64,
        device: Device,
    ) -> Result<Run<'a>, LearnError> {
        let scenario = spec.scenario()?;
        let venv = spec.vec_env(seed)?;
        let (n, e, len) = (scenario.spiders(), config.envs, shape.obs_len);
        let replay = ReplayBuffer::new(ReplayShape {
            capacity: config.buffer_size,
            groups: n,
            obs_len: len,
        });
        let mut obs = vec![0.0; n * e * len];
        venv.observe_local(&mut obs);
        Ok(Run {
            config,
            shape,
            device,
            venv,
            replay,
            next_obs: obs.clone(),
            final_obs: obs.clone(),
            transition_next: obs.clone(),
            obs,
            actions: vec![Action::Up; e * n],
            action_index: vec![0; e * n],
            rewards: vec![0.0; e * n],
            scaled: vec![0.0; e * n],
            status: vec![Status::Running; e],
            terminal: vec![false; e],
            finished: Vec::new(),
            window: EpisodeWindow::default(),
            action_rng: rng(seed, Stream::Actions, 0),
            replay_rng: rng(seed, Stream::Replay, 0),
            batch: ReplayBatch::default(),
            targets: Vec::new(),
            losses: Vec::new(),
            steps: 0,
            updates: 0,
            timing: Timing::default(),
        })
    }

    /// One ε-greedy step of every environment, stored in the replay buffer.
    fn act_and_step(&mut self, online: &mut Trained) -> Result<(), LearnError> {
        let (n, e, a, len) = (
            self.shape.spiders(),
            self.config.envs,
            self.shape.actions(),
            self.shape.obs_len,
        );
        let epsilon = self.config.epsilon(self.steps);
        // Under pure exploration no action needs the network.
        let q = (epsilon < 1.0).then(|| {
            let inference = Instant::now();
            let q = online.forward(&self.obs, [n, e, len], &self.device);
            self.timing.inference_secs += inference.elapsed().as_secs_f64();
            q
        });
        for env in 0..e {
            for i in 0..n {
                let explore = self.action_rng.random::<f32>() < epsilon;
                let index = match &q {
                    Some(q) if !explore => argmax(&q[(i * e + env) * a..(i * e + env + 1) * a]),
                    _ => self.action_rng.random_range(0..a),
                };
                self.action_index[env * n + i] = index as u8;
                self.actions[env * n + i] = Action::ALL[index];
            }
        }
        self.venv.step_local(
            &self.actions,
            &mut self.rewards,
            &mut self.status,
            &mut self.final_obs,
            &mut self.finished,
        )?;
        self.venv.observe_local(&mut self.next_obs);
        self.transition_next.copy_from_slice(&self.next_obs);
        for env in 0..e {
            self.terminal[env] = self.status[env] == Status::Terminated;
            if self.status[env].is_over() {
                for i in 0..n {
                    let at = (i * e + env) * len;
                    self.transition_next[at..at + len]
                        .copy_from_slice(&self.final_obs[at..at + len]);
                }
            }
        }
        let scale = self.config.reward_scale;
        for (s, r) in self.scaled.iter_mut().zip(&self.rewards) {
            *s = r * scale;
        }
        self.replay.push(StepBatch {
            obs: &self.obs,
            actions: &self.action_index,
            rewards: &self.scaled,
            next_obs: &self.transition_next,
            terminal: &self.terminal,
        });
        std::mem::swap(&mut self.obs, &mut self.next_obs);
        self.window.extend(&self.finished);
        self.finished.clear();
        self.steps += e as u64;
        Ok(())
    }

    /// Whether the last environment step crossed a multiple of `every`.
    fn crossed(&self, every: u64) -> bool {
        let before = self.steps - self.config.envs as u64;
        self.steps / every > before / every
    }

    /// Gradient steps owed for the last environment step: one per multiple
    /// of `train_every` crossed after `learning_starts`.
    fn gradient_steps_due(&self) -> u64 {
        let c = self.config;
        if self.steps <= c.learning_starts {
            return 0;
        }
        let before = (self.steps - c.envs as u64).max(c.learning_starts);
        self.steps / c.train_every - before / c.train_every
    }

    /// One gradient step of every spider's network on its own minibatch.
    fn update(&mut self, online: &mut Trained, target: &Target, optim: &mut Adam, device: &Device) {
        let c = self.config;
        let (n, b, a, len) = (
            self.shape.spiders(),
            c.batch_size,
            self.shape.actions(),
            self.shape.obs_len,
        );
        self.replay.sample(b, &mut self.replay_rng, &mut self.batch);
        let dims = [n, b, len];
        let next = |net: &SlotMlp, host_net: Option<&HostSlotMlp>| {
            forward_either(net, host_net, &self.batch.next_obs, dims, &self.device)
        };
        let next_target = next(&target.net, target.host.as_ref());
        let next_online = c
            .double
            .then(|| online.forward(&self.batch.next_obs, dims, &self.device));
        td_targets(
            TdInputs {
                rewards: &self.batch.rewards,
                terminal: &self.batch.terminal,
                next_target: &next_target,
                next_online: next_online.as_deref(),
                actions: a,
                gamma: c.gamma,
            },
            &mut self.targets,
        );
        let targets =
            Tensor::<1>::from_data(TensorData::new(self.targets.clone(), [n * b]), device);
        let actions = Tensor::<2, Int>::from_data(
            TensorData::new(self.batch.actions.clone(), [n * b, 1]),
            device,
        );
        // Each spider's network gets the gradient of its own mean loss, as
        // an independent learner would, not a 1/N share of the bank's mean.
        let loss_of = |values: Tensor<2>| {
            let predicted = values.gather(1, actions).reshape([n * b]);
            huber(predicted, targets, c.huber_delta)
        };
        self.updates += 1;
        // The network's gradient and step on the host where they are Burn's
        // bits (`common::gradient`, `common::trainer`): Burn differentiates
        // the loss down to a leaf holding the action values.
        if let Some(trainer) = online.trainer_for(b) {
            let taped = Taped::with(
                Cow::Borrowed(trainer.host()),
                &self.batch.obs,
                b,
                [n * b, a],
                device,
            );
            let loss = loss_of(taped.leaf.clone());
            self.losses.push(loss.clone().detach());
            let grads = taped.backward(&loss.mul_scalar(n as f32).backward(), &self.batch.obs);
            trainer.step(grads, c.max_grad_norm, c.learning_rate, optim, &self.device);
            return;
        }
        let net = online.net().clone();
        let obs = Tensor::<3>::from_data(TensorData::new(self.batch.obs.clone(), dims), device);
        let loss = loss_of(net.forward(obs).reshape([n * b, a]));
        self.losses.push(loss.clone().detach());
        let backward = loss.mul_scalar(n as f32).backward();
        let mut grads = GradientsParams::from_grads(backward, &net);
        clip_global_norm(&net, &mut grads, c.max_grad_norm);
        online.replace(optim.step(c.learning_rate, net, grads));
    }

    fn point(&mut self) -> CurvePoint {
        let loss = if self.losses.is_empty() {
            0.0
        } else {
            Tensor::cat(std::mem::take(&mut self.losses), 0)
                .mean()
                .into_scalar::<f32>()
        };
        CurvePoint {
            steps: self.steps,
            updates: self.updates,
            episodes: self.window.total(),
            mean_reward: self.window.mean_reward(),
            mean_length: self.window.mean_length(),
            capture_rate: self.window.capture_rate(),
            policy_loss: loss,
            value_loss: loss,
            entropy: self.config.epsilon(self.steps),
            timing: self.timing,
        }
    }
}
