use super::*;
use pursuit_env::{Env, Preset, Rules};
use rand::{Rng, SeedableRng};

fn scenario(n: usize, m: usize) -> Scenario {
    let rules = Rules {
        width: 5,
        height: 5,
        max_steps: 30,
        ..Preset::Paper.rules()
    };
    Scenario::new(rules, n, m).unwrap()
}

const OBS: ObsConfig = ObsConfig {
    max_flies: Some(3),
    parity: true,
    blocked: true,
};

/// Everything a run of `steps` random steps writes, as bits.
fn trace(exec: Exec, layout: Layout, envs: usize, steps: usize) -> Vec<u64> {
    let s = scenario(3, 2);
    let reward = RewardConfig::default();
    let mut venv = VecEnv::with_fly_counts(s, &[1, 2], OBS, reward, envs, 5).unwrap();
    let n = s.spiders();
    let len = venv.view_len(View::Agent);
    let mut obs = vec![0.0; envs * n * len];
    let mut last = vec![0.0; envs * n * len];
    let mut global = vec![0.0; envs * venv.observer().global_len()];
    let (mut rewards, mut status) = (vec![0.0; envs * n], vec![Status::Running; envs]);
    let mut finished = Vec::new();
    let mut policy = pursuit_env::SimRng::seed_from_u64(1);
    let mut out = Vec::new();
    for _ in 0..steps {
        let actions: Vec<Action> = (0..envs * n)
            .map(|_| Action::MOVES[policy.random_range(0..4)])
            .collect();
        let final_obs = Final::Spiders {
            view: View::Agent,
            layout,
            out: &mut last,
        };
        venv.advance(
            &actions,
            &mut rewards,
            &mut status,
            final_obs,
            &mut finished,
            exec,
        )
        .unwrap();
        venv.write_spiders(View::Agent, layout, exec, &mut obs);
        venv.write_globals(exec, &mut global);
        let floats = obs.iter().chain(&rewards).chain(&global).chain(&last);
        out.extend(floats.map(|x| u64::from(x.to_bits())));
        out.extend(status.iter().map(|&s| s as u64));
    }
    let episodes = finished.iter();
    out.extend(episodes.map(|f| u64::from(f.length) ^ (u64::from(f.reward.to_bits()) << 32)));
    out
}

#[test]
fn parallel_steps_give_the_sequential_results() {
    for layout in [Layout::EnvMajor, Layout::AgentMajor] {
        let one = trace(Exec::Sequential, layout, 7, 80);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let many = pool.install(|| trace(Exec::Parallel, layout, 7, 80));
        // Episodes of 30 steps at most: 80 steps cross several resets.
        assert!(one.len() > 80 * 7, "{layout:?}");
        assert_eq!(one, many, "{layout:?}");
    }
}

#[test]
fn layouts_hold_the_same_rows() {
    let s = scenario(2, 2);
    let envs = 3;
    let venv = VecEnv::new(s, OBS, RewardConfig::default(), envs, 9).unwrap();
    let len = venv.view_len(View::Local);
    let (mut a, mut b) = (vec![0.0; envs * 2 * len], vec![0.0; envs * 2 * len]);
    venv.write_spiders(View::Local, Layout::AgentMajor, Exec::Sequential, &mut a);
    venv.write_spiders(View::Local, Layout::EnvMajor, Exec::Sequential, &mut b);
    for e in 0..envs {
        for i in 0..2 {
            let am = (i * envs + e) * len;
            let em = (e * 2 + i) * len;
            assert_eq!(a[am..am + len], b[em..em + len]);
        }
    }
}

#[test]
fn a_copy_plays_the_episodes_of_its_seeds() {
    // Copy 1's first episode is the plain world reset with its episode seed.
    let s = scenario(2, 2);
    let mut venv = VecEnv::new(s, OBS, RewardConfig::default(), 2, 4).unwrap();
    let mut env = Env::new(s, episode_seed(4, 1, 0));
    assert_eq!(venv.world(1).unwrap().state(), env.state());
    let actions = [Action::Up, Action::Right, Action::Left, Action::Down];
    let (mut rewards, mut status) = ([0.0; 4], [Status::Running; 2]);
    let mut finished = Vec::new();
    let exec = Exec::Sequential;
    venv.advance(
        &actions,
        &mut rewards,
        &mut status,
        Final::Discard,
        &mut finished,
        exec,
    )
    .unwrap();
    env.step(&actions[2..]).unwrap();
    assert_eq!(status[1], Status::Running);
    assert_eq!(venv.world(1).unwrap().state(), env.state());
}

#[test]
fn bad_batches_step_nothing() {
    let s = scenario(2, 1);
    let mut venv = VecEnv::new(s, OBS, RewardConfig::default(), 2, 0).unwrap();
    let before = venv.world(0).unwrap().state().clone();
    let (mut rewards, mut status) = ([0.0; 4], [Status::Running; 2]);
    let mut finished = Vec::new();
    let mut run = |actions: &[Action], rewards: &mut [f32]| {
        let exec = Exec::Sequential;
        venv.advance(
            actions,
            rewards,
            &mut status,
            Final::Discard,
            &mut finished,
            exec,
        )
        .unwrap_err()
        .to_string()
    };
    let err = run(&[Action::Up; 3], &mut rewards);
    assert!(
        err.contains("expected one action per spider (4), got 3"),
        "{err}"
    );
    let stay = [Action::Up, Action::Up, Action::Up, Action::Stay];
    let err = run(&stay, &mut rewards);
    assert!(
        err.contains("environment 1") && err.contains("Stay"),
        "{err}"
    );
    let err = run(&[Action::Up; 4], &mut rewards[..3]);
    assert!(err.contains("4 rewards"), "{err}");
    assert_eq!(venv.world(0).unwrap().state(), &before);
}
