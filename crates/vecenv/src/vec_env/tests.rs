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

/// Steps `venv` `steps` times with uniformly random actions.
fn drive(venv: &mut VecEnv, steps: usize) {
    let (n, e) = (venv.scenario().spiders(), venv.len());
    let mut rng = pursuit_env::SimRng::seed_from_u64(7);
    let mut actions = vec![Action::Up; n * e];
    let (mut rewards, mut status) = (vec![0.0; n * e], vec![Status::Running; e]);
    let mut last = vec![0.0; n * e * venv.observer().local_len()];
    let mut finished = Vec::new();
    for _ in 0..steps {
        for a in &mut actions {
            *a = Action::ALL[rng.random_range(0..4)];
        }
        venv.step_local(
            &actions,
            &mut rewards,
            &mut status,
            &mut last,
            &mut finished,
        )
        .unwrap();
    }
}

/// 16 copies and ten fly counts: the old rule (copy `e` has count `e % 10`)
/// gave counts 1–6 two copies each and 7–10 one, 12.5% and 6.25% of the
/// steps, and a count beyond the number of copies none at all.
#[test]
fn every_count_of_a_mix_gets_an_equal_share_of_the_steps() {
    let rules = Rules {
        max_steps: 20,
        ..Rules::default()
    };
    let scenario = Scenario::new(rules, 1, 10).unwrap();
    let mix: Vec<usize> = (1..=10).collect();
    let obs = ObsConfig::default();
    for (envs, per_env) in [(16, 5000), (4, 20_000)] {
        let mut venv =
            VecEnv::with_fly_counts(scenario, &mix, obs, RewardConfig::default(), envs, 3).unwrap();
        drive(&mut venv, per_env);
        let shares = venv.steps_per_fly_count();
        let total: u64 = shares.iter().map(|(_, s)| s).sum();
        assert_eq!(total, (envs * per_env) as u64);
        assert_eq!(
            shares.iter().map(|(f, _)| *f).collect::<Vec<_>>(),
            mix,
            "in the mix's order"
        );
        // A count is chosen only while it has the fewest steps, so no count
        // leads the least-trained one by more than the episodes under way:
        // `envs · max_steps` steps, here at most 0.4% of the run.
        let bound = envs as u64 * u64::from(rules.max_steps);
        let (least, most) = shares
            .iter()
            .fold((u64::MAX, 0), |(lo, hi), &(_, s)| (lo.min(s), hi.max(s)));
        assert!(
            least > 0 && most - least <= bound,
            "{envs} copies: {shares:?}"
        );
    }
}

#[test]
fn without_a_mix_every_copy_has_the_scenarios_count() {
    let scenario = Scenario::new(Rules::default(), 2, 3).unwrap();
    let obs = ObsConfig::default();
    let mut venv = VecEnv::new(scenario, obs, RewardConfig::default(), 4, 1).unwrap();
    drive(&mut venv, 100);
    assert_eq!(venv.steps_per_fly_count(), [(3, 400)]);
}
