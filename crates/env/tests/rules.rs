//! The step rules of SPEC section 2 on constructed situations.

use pursuit_env::{
    Action, Cell, EnvError, MoveOutcome, Preset, Rules, Scenario, SimRng, State, StepReport, step,
};
use rand::SeedableRng;

use Action::*;

fn cells(v: &[(u16, u16)]) -> Vec<Cell> {
    v.iter().map(|&(x, y)| Cell::new(x, y)).collect()
}

struct Case {
    scenario: Scenario,
    state: State,
    report: StepReport,
    rng: SimRng,
}

impl Case {
    fn new(rules: Rules, spiders: &[(u16, u16)], flies: &[(u16, u16)]) -> Case {
        let scenario = Scenario::new(rules, spiders.len(), flies.len()).unwrap();
        let state = State::from_cells(&scenario, cells(spiders), cells(flies)).unwrap();
        Case {
            report: StepReport::new(&scenario),
            scenario,
            state,
            rng: SimRng::seed_from_u64(1),
        }
    }

    fn step(&mut self, actions: &[Action]) -> Result<&StepReport, EnvError> {
        step(
            &self.scenario,
            &mut self.state,
            actions,
            &mut self.rng,
            &mut self.report,
        )?;
        Ok(&self.report)
    }

    fn outcomes(&mut self, actions: &[Action]) -> Vec<MoveOutcome> {
        self.step(actions)
            .unwrap()
            .spiders
            .iter()
            .map(|e| e.outcome)
            .collect()
    }
}

fn paper() -> Rules {
    Preset::Paper.rules()
}

#[test]
fn a_lower_identity_blocks_with_its_new_cell() {
    let mut case = Case::new(paper(), &[(0, 0), (2, 0)], &[(9, 9)]);
    assert_eq!(
        case.outcomes(&[Right, Left]),
        [MoveOutcome::Moved, MoveOutcome::BlockedBySpider]
    );
    assert_eq!(case.state.spiders, cells(&[(1, 0), (2, 0)]));
}

#[test]
fn a_higher_identity_blocks_with_its_old_cell() {
    // Spider 1 would vacate (1, 0), but spider 0 acts first.
    let mut case = Case::new(paper(), &[(0, 0), (1, 0)], &[(9, 9)]);
    assert_eq!(
        case.outcomes(&[Right, Right]),
        [MoveOutcome::BlockedBySpider, MoveOutcome::Moved]
    );
}

#[test]
fn the_edge_blocks() {
    let mut case = Case::new(paper(), &[(0, 9), (9, 0)], &[(5, 5)]);
    assert_eq!(
        case.outcomes(&[Up, Down]),
        [MoveOutcome::BlockedByEdge, MoveOutcome::BlockedByEdge]
    );
    assert_eq!(
        case.outcomes(&[Left, Right]),
        [MoveOutcome::BlockedByEdge; 2]
    );
}

#[test]
fn a_move_captures_every_fly_on_the_cell() {
    let mut case = Case::new(paper(), &[(0, 0)], &[(1, 0), (1, 0), (7, 7)]);
    let report = case.step(&[Right]).unwrap();
    assert_eq!(report.spiders[0].captures, 2);
    assert_eq!(report.captured_by, [Some(0), Some(0), None]);
    assert_eq!(case.state.active, [false, false, true]);
}

#[test]
fn under_paper_a_landing_fly_is_not_captured_but_under_contact_it_is() {
    // A 3 × 1 corridor: the fly at the end can only step onto the spider.
    let corridor = |preset: Preset| Rules {
        width: 3,
        height: 1,
        ..preset.rules()
    };
    let mut case = Case::new(corridor(Preset::Paper), &[(0, 0)], &[(2, 0)]);
    case.step(&[Right]).unwrap();
    assert_eq!(case.state.flies[0], Cell::new(1, 0));
    assert!(case.state.active[0]);
    // Blocked and staying on the fly's new cell captures nothing either.
    let mut case = Case::new(corridor(Preset::Paper), &[(1, 0)], &[(0, 0)]);
    case.step(&[Up]).unwrap();
    assert!(case.state.active[0]);

    let mut case = Case::new(corridor(Preset::Contact), &[(0, 0)], &[(2, 0)]);
    let report = case.step(&[Right]).unwrap();
    assert_eq!(report.captured_by[0], Some(0));
    assert_eq!(report.spiders[0].captures, 1);
}

#[test]
fn under_ma_gym_stepping_onto_a_fly_captures_only_if_it_stays() {
    let rules = Preset::MaGym.rules();
    let mut captured = 0;
    let trials = 20_000;
    for k in 0..trials {
        let mut case = Case::new(rules, &[(4, 4)], &[(5, 4)]);
        case.rng = SimRng::seed_from_u64(k);
        let report = case.step(&[Right]).unwrap();
        if report.captured_by[0].is_some() {
            captured += 1;
            assert_eq!(case.state.flies[0], Cell::new(5, 4));
        }
    }
    // The fly stays with probability 1/5.
    let rate = f64::from(captured) / f64::from(trials as u32);
    assert!((rate - 0.2).abs() < 0.01, "capture rate {rate}");
}

#[test]
fn under_ma_gym_spiders_share_cells_and_the_lowest_identity_is_credited() {
    let rules = Preset::MaGym.rules();
    let mut case = Case::new(rules, &[(3, 3), (5, 3)], &[(8, 8)]);
    assert_eq!(case.outcomes(&[Right, Left]), [MoveOutcome::Moved; 2]);
    assert_eq!(case.state.spiders, cells(&[(4, 3), (4, 3)]));
    // Stay is an action of its own, not a block.
    assert_eq!(case.outcomes(&[Stay, Stay]), [MoveOutcome::Stayed; 2]);
    let mut hits = 0;
    for k in 0..200 {
        let mut case = Case::new(rules, &[(4, 3), (4, 3)], &[(4, 4)]);
        case.rng = SimRng::seed_from_u64(k);
        let report = case.step(&[Stay, Stay]).unwrap();
        if let Some(by) = report.captured_by[0] {
            assert_eq!(by, 0);
            hits += 1;
        }
    }
    // The fly lands on the spiders' cell when it picks Down, with probability
    // 0.2: hits are Binomial(200, 0.2), mean 40 and standard deviation 5.7,
    // so 15..=65 holds but for a chance below 1e-4 (the seeds are fixed, so
    // the outcome is too), and fails if captures never or always happen.
    assert!((15..=65).contains(&hits), "{hits} captures in 200 steps");
}

#[test]
fn a_paper_fly_never_stays_and_picks_neighbours_uniformly() {
    let mut from_corner = [0u32; 2];
    for k in 0..4000 {
        let mut case = Case::new(paper(), &[(5, 5)], &[(0, 0)]);
        case.rng = SimRng::seed_from_u64(k);
        case.step(&[Up]).unwrap();
        match case.state.flies[0] {
            c if c == Cell::new(0, 1) => from_corner[0] += 1,
            c if c == Cell::new(1, 0) => from_corner[1] += 1,
            c => panic!("fly moved from the corner to {c:?}"),
        }
    }
    assert!(
        from_corner.iter().all(|&n| (1900..2100).contains(&n)),
        "{from_corner:?}"
    );
}

#[test]
fn episodes_end_by_termination_or_truncation() {
    let rules = Rules {
        max_steps: 2,
        ..paper()
    };
    let mut case = Case::new(rules, &[(0, 0)], &[(1, 0)]);
    let report = case.step(&[Right]).unwrap();
    assert_eq!(report.status, pursuit_env::Status::Terminated);
    assert!(matches!(
        case.step(&[Up]),
        Err(EnvError::EpisodeOver { t: 1 })
    ));

    let mut case = Case::new(rules, &[(0, 0)], &[(9, 9)]);
    assert_eq!(
        case.step(&[Up]).unwrap().status,
        pursuit_env::Status::Running
    );
    assert_eq!(
        case.step(&[Up]).unwrap().status,
        pursuit_env::Status::Truncated
    );
}

#[test]
fn bad_actions_are_errors() {
    let mut case = Case::new(paper(), &[(0, 0), (5, 5)], &[(9, 9)]);
    assert_eq!(
        case.step(&[Up]).unwrap_err(),
        EnvError::ActionCount {
            expected: 2,
            got: 1
        }
    );
    assert_eq!(
        case.step(&[Up, Stay]).unwrap_err(),
        EnvError::StayNotAllowed { spider: 1 }
    );
    assert_eq!(case.state.t, 0);
}

#[test]
fn states_that_do_not_fit_are_errors() {
    let scenario = Scenario::paper(2, 1).unwrap();
    let err = State::from_cells(&scenario, cells(&[(1, 1), (1, 1)]), cells(&[(3, 3)]));
    assert!(err.unwrap_err().to_string().contains("share"));
    let err = State::from_cells(&scenario, cells(&[(1, 1), (10, 1)]), cells(&[(3, 3)]));
    assert!(err.unwrap_err().to_string().contains("off the grid"));
    let err = State::from_cells(&scenario, cells(&[(1, 1)]), cells(&[(3, 3)]));
    assert!(err.is_err());
}

#[test]
fn the_preset_files_in_configs_are_the_presets() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/rules");
    for preset in Preset::ALL {
        let path = dir.join(format!("{preset}.toml"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(Rules::from_toml(&text).unwrap(), preset.rules(), "{path:?}");
    }
}
