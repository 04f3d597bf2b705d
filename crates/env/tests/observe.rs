//! The encodings of SPEC section 5 on a constructed state.

use pursuit_env::{Cell, ObsConfig, Observer, Rules, Scenario, State};

fn setup(config: ObsConfig) -> (Observer, State) {
    let scenario = Scenario::paper(2, 2).unwrap();
    let mut state = State::from_cells(
        &scenario,
        vec![Cell::new(0, 0), Cell::new(1, 0)],
        vec![Cell::new(5, 2), Cell::new(3, 3)],
    )
    .unwrap();
    state.active[1] = false;
    state.t = 50;
    (Observer::new(scenario, config).unwrap(), state)
}

#[test]
fn the_actor_view_lists_own_cell_identity_spiders_and_fly_slots() {
    let config = ObsConfig {
        max_flies: Some(3),
        parity: true,
        blocked: true,
    };
    let (observer, state) = setup(config);
    let mut out = vec![f32::NAN; observer.agent_len()];
    observer.write_agent(&state, &[Some(0), Some(0)], 0, &mut out);
    #[rustfmt::skip]
    let expected = [
        0.0, 0.0,                       // own cell / size
        1.0, 0.0,                       // identity one-hot
        0.1, 0.0,                       // spider 1, relative
        0.5, 0.2, 1.0, 1.0, 1.0,        // fly 0: dx, dy, active, assigned, parity (7: odd)
        0.0, 0.0, 0.0, 0.0, 0.0,        // fly 1: captured
        0.0, 0.0, 0.0, 0.0, 0.0,        // fly slot 2: absent
        0.0, 1.0, 1.0, 1.0,             // blocked: Up free, Left edge, Down edge, Right spider
    ];
    assert_eq!(out, expected);
}

#[test]
fn the_local_view_has_no_other_spiders_and_no_allocation() {
    let (observer, state) = setup(ObsConfig::default());
    let mut out = vec![f32::NAN; observer.local_len()];
    observer.write_local(&state, 1, &mut out);
    assert_eq!(out, [0.1, 0.0, 0.4, 0.2, 1.0, 0.0, 0.0, 0.0]);
}

#[test]
fn the_global_state_has_everything_and_the_time() {
    let (observer, state) = setup(ObsConfig::default());
    let mut out = vec![f32::NAN; observer.global_len()];
    observer.write_global(&state, &[Some(0), None], &mut out);
    #[rustfmt::skip]
    let expected = [
        0.0, 0.0, 0.1, 0.0,             // spiders
        0.5, 0.2, 1.0, 0.0, 0.0, 0.0,   // flies with active flags
        1.0, 0.0, 0.0, 0.0,             // allocation rows
        0.1,                            // t / max_steps
    ];
    assert_eq!(out, expected);
}

#[test]
fn too_few_fly_slots_are_an_error() {
    let scenario = Scenario::new(Rules::default(), 1, 4).unwrap();
    let config = ObsConfig {
        max_flies: Some(3),
        ..ObsConfig::default()
    };
    assert!(Observer::new(scenario, config).is_err());
}
