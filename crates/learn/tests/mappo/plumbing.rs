//! The pieces between the environment and the networks: vectorised
//! environments reproduce hand-driven ones, and clipping is global.

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::{Tensor, TensorData};
use pursuit_env::{
    Action, AllocationRule, Allocator, ObsConfig, Observer, SimRng, State, Status, StepReport, step,
};
use pursuit_learn::Backend;
use pursuit_learn::common::clip::clip_global_norm;
use pursuit_learn::common::network::{Activation, BankShape, MlpBank};
use pursuit_learn::common::seed::episode_seed;
use pursuit_learn::common::vec_env::VecEnv;
use pursuit_reward::{RewardConfig, RewardTracker};
use rand::{Rng, SeedableRng};

use super::scenario;

/// Two environment copies stepped by `VecEnv` and by hand (the env and
/// reward crates directly, resets from the documented seeds) agree on every
/// observation, reward and status, across episode ends.
#[test]
fn vec_env_matches_hand_driven_environments() {
    let scenario = scenario(4, 2, 2);
    let obs = ObsConfig {
        max_flies: Some(3),
        parity: true,
        blocked: true,
    };
    let reward = RewardConfig::default();
    let (envs, seed) = (2, 17);
    let mut venv = VecEnv::new(scenario, obs, reward, envs, seed).unwrap();
    let observer = Observer::new(scenario, obs).unwrap();
    let (a_len, g_len) = (observer.agent_len(), observer.global_len());
    struct Hand {
        state: State,
        rng: SimRng,
        tracker: RewardTracker,
        episodes: u64,
    }
    let reset = |e: usize, episodes: u64| {
        let mut rng = SimRng::seed_from_u64(episode_seed(seed, e, episodes));
        let state = State::random(&scenario, &mut rng);
        let mut tracker = RewardTracker::new(&scenario);
        tracker.reset(&state);
        Hand {
            state,
            rng,
            tracker,
            episodes: episodes + 1,
        }
    };
    let mut hands: Vec<Hand> = (0..envs).map(|e| reset(e, 0)).collect();
    let mut allocator = Allocator::new();
    let mut report = StepReport::new(&scenario);
    let mut policy = SimRng::seed_from_u64(3);
    let (mut actor, mut global) = (vec![0.0; 2 * envs * a_len], vec![0.0; envs * g_len]);
    let (mut rewards, mut status) = (vec![0.0; 2 * envs], vec![Status::Running; envs]);
    let mut final_global = vec![0.0; envs * g_len];
    let (mut finished, mut ends) = (Vec::new(), 0);
    for _ in 0..300 {
        venv.observe(&mut actor, &mut global);
        let actions: Vec<Action> = (0..2 * envs)
            .map(|_| Action::MOVES[policy.random_range(0..4)])
            .collect();
        venv.step(
            &actions,
            &mut rewards,
            &mut status,
            &mut final_global,
            &mut finished,
        )
        .unwrap();
        for (e, hand) in hands.iter_mut().enumerate() {
            let mut allocation = vec![None; 2];
            allocator.allocate(&hand.state, AllocationRule::Hungarian, &mut allocation);
            let mut expected = vec![0.0; a_len];
            for i in 0..2 {
                observer.write_agent(&hand.state, &allocation, i, &mut expected);
                let at = (i * envs + e) * a_len;
                assert_eq!(&actor[at..at + a_len], &expected[..]);
            }
            let outcome = step(
                &scenario,
                &mut hand.state,
                &actions[e * 2..e * 2 + 2],
                &mut hand.rng,
                &mut report,
            )
            .unwrap();
            let mut expected = [0.0; 2];
            hand.tracker.reward(
                &reward,
                &scenario,
                &report,
                &hand.state,
                &allocation,
                &mut expected,
            );
            assert_eq!(&rewards[e * 2..e * 2 + 2], &expected);
            assert_eq!(status[e], outcome);
            if outcome.is_over() {
                ends += 1;
                *hand = reset(e, hand.episodes);
            }
        }
    }
    assert_eq!(finished.len(), ends);
    assert!(ends > 5, "the test should cross episode ends");
}

fn grads_of(bank: &MlpBank) -> GradientsParams {
    let device = Backend::Ndarray.device().autodiff();
    let x = Tensor::<3>::from_data(
        TensorData::new(vec![1.0f32, -2.0, 0.5, 3.0], [1, 2, 2]),
        &device,
    );
    let loss = (bank.forward(x) * 100.0).sum();
    GradientsParams::from_grads(loss.backward(), bank)
}

struct Grads<'a>(&'a GradientsParams, Vec<Vec<f32>>);

impl ModuleVisitor for Grads<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let grad = self.0.get::<D>(param.id).unwrap();
        self.1.push(grad.into_data().try_into_vec::<f32>().unwrap());
    }
}

fn flat(bank: &MlpBank, grads: &GradientsParams) -> Vec<Vec<f32>> {
    let mut visitor = Grads(grads, Vec::new());
    bank.visit(&mut visitor);
    visitor.1
}

#[test]
fn clipping_scales_every_gradient_by_one_global_factor() {
    let device = Backend::Ndarray.device().autodiff();
    let shape = BankShape {
        groups: 1,
        input: 2,
        hidden: vec![3],
        output: 2,
        activation: Activation::Tanh,
    };
    let bank = MlpBank::init(&shape, 1.0, &mut SimRng::seed_from_u64(1), &device);
    let before = flat(&bank, &grads_of(&bank));
    let norm = |g: &[Vec<f32>]| g.iter().flatten().map(|x| x * x).sum::<f32>().sqrt();
    let mut grads = grads_of(&bank);
    let measured = clip_global_norm(&bank, &mut grads, 0.5);
    assert!((measured - norm(&before)).abs() < 1e-3 * measured);
    assert!(measured > 0.5, "the example must need clipping");
    let after = flat(&bank, &grads);
    assert!((norm(&after) - 0.5).abs() < 1e-4);
    let factor = 0.5 / measured;
    for (b, a) in before.iter().flatten().zip(after.iter().flatten()) {
        assert!(
            (a - b * factor).abs() < 1e-5 * b.abs().max(1.0),
            "{a} vs {b} · {factor}"
        );
    }
    // Under the bound nothing changes.
    let mut grads = grads_of(&bank);
    clip_global_norm(&bank, &mut grads, 2.0 * measured);
    assert_eq!(flat(&bank, &grads), before);
}
