//! The allocation of SPEC section 3 names fly identities, not matrix columns:
//! captured flies between free ones must not shift the mapping. Hand-made
//! cases first, then random states against a brute force over identities.

use proptest::prelude::*;
use pursuit_env::{AllocationRule, Allocator, Cell, Preset, Rules, Scenario, SimRng, State};
use rand::{Rng, SeedableRng};

/// A state with these spiders and flies, `active` saying which flies are free.
fn state(spiders: &[(u16, u16)], flies: &[(u16, u16)], active: &[bool]) -> State {
    let cells = |c: &[(u16, u16)]| c.iter().map(|&(x, y)| Cell::new(x, y)).collect();
    State {
        t: 0,
        spiders: cells(spiders),
        flies: cells(flies),
        active: active.to_vec(),
    }
}

fn allocate(state: &State, rule: AllocationRule) -> Vec<Option<usize>> {
    let mut out = vec![Some(usize::MAX); state.spiders.len()];
    Allocator::new().allocate(state, rule, &mut out);
    out
}

/// `spiders`, `flies` and `active` allocated by `hungarian` and `closest`.
type Case<'a> = (
    &'a [(u16, u16)],
    &'a [(u16, u16)],
    &'a [bool],
    &'a [Option<usize>],
    &'a [Option<usize>],
);

fn check((spiders, flies, active, hungarian, closest): Case<'_>) {
    let s = state(spiders, flies, active);
    assert_eq!(
        allocate(&s, AllocationRule::Hungarian),
        hungarian,
        "hungarian, {s:?}"
    );
    assert_eq!(
        allocate(&s, AllocationRule::Closest),
        closest,
        "closest, {s:?}"
    );
}

#[test]
fn allocations_name_fly_identities_when_captured_flies_sit_between_free_ones() {
    // The captured flies sit right next to the spiders, so a mapping that
    // read matrix columns as identities, or forgot the active flags, would
    // name flies 0 and 2.
    let next_to_spiders = [(0, 1), (2, 0), (4, 1), (9, 0)];
    let cases: [Case<'_>; 6] = [
        // Flies 0 and 2 captured, 1 and 3 free. Both spiders are two cells
        // from fly 1; the assignment sends spider 1 on to fly 3 (2 + 5 < 9 + 2),
        // `closest` sends both to fly 1.
        (
            &[(0, 0), (4, 0)],
            &next_to_spiders,
            &[false, true, false, true],
            &[Some(1), Some(3)],
            &[Some(1), Some(1)],
        ),
        // The same with the spiders swapped: the identities follow.
        (
            &[(4, 0), (0, 0)],
            &next_to_spiders,
            &[false, true, false, true],
            &[Some(3), Some(1)],
            &[Some(1), Some(1)],
        ),
        // Only the last fly is free: everyone takes it.
        (
            &[(0, 0), (4, 0)],
            &next_to_spiders,
            &[false, false, false, true],
            &[Some(3), Some(3)],
            &[Some(3), Some(3)],
        ),
        // Every fly captured: nobody is assigned.
        (
            &[(0, 0), (4, 0)],
            &next_to_spiders,
            &[false; 4],
            &[None, None],
            &[None, None],
        ),
        // Three spiders, two free flies (1 at (2, 5), 3 at (8, 5)): the
        // assignment pairs spider 0 with fly 1 and spider 2 with fly 3; spider
        // 1, left over, takes its closest free fly, 3 (three cells against seven).
        (
            &[(2, 4), (7, 3), (8, 6)],
            &[(2, 3), (2, 5), (7, 4), (8, 5)],
            &[false, true, false, true],
            &[Some(1), Some(3), Some(3)],
            &[Some(1), Some(3), Some(3)],
        ),
        // A tie for `closest`: flies 1 and 3 are both three cells from
        // spider 0, and the lowest identity wins, whatever sits in the
        // captured slots. Spider 1, next to fly 3, makes the assignment unique.
        (
            &[(5, 5), (9, 5)],
            &[(5, 6), (2, 5), (5, 4), (8, 5)],
            &[false, true, false, true],
            &[Some(1), Some(3)],
            &[Some(1), Some(3)],
        ),
    ];
    for case in cases {
        check(case);
    }
}

/// Every completed min-cost allocation of SPEC section 3, by brute force over
/// fly identities: the one-to-one pairings of minimum total distance (every
/// spider paired when there are enough free flies, else every free fly), and
/// each spider left over on its closest free fly, the lowest identity on ties.
fn optimal_hungarian(state: &State) -> Vec<Vec<Option<usize>>> {
    let free: Vec<usize> = (0..state.flies.len())
        .filter(|&j| state.active[j])
        .collect();
    let n = state.spiders.len();
    if free.is_empty() {
        return vec![vec![None; n]];
    }
    let d = |i: usize, j: usize| state.spiders[i].manhattan(state.flies[j]);
    let pairs = n.min(free.len());
    let mut best = (u32::MAX, Vec::new());
    let mut pairing = vec![None; n];
    let mut used = vec![false; free.len()];
    pair_up(0, pairs, &free, &d, &mut pairing, &mut used, &mut best);
    best.1
        .into_iter()
        .map(|pairing: Vec<Option<usize>>| {
            (0..n)
                .map(|i| pairing[i].or_else(|| closest_fly(state, i)))
                .collect()
        })
        .collect()
}

/// Extends `pairing` (spiders `0..i` decided) to every pairing of exactly
/// `pairs` spiders with distinct free flies, keeping the cheapest ones.
fn pair_up(
    i: usize,
    pairs: usize,
    free: &[usize],
    d: &impl Fn(usize, usize) -> u32,
    pairing: &mut Vec<Option<usize>>,
    used: &mut [bool],
    best: &mut (u32, Vec<Vec<Option<usize>>>),
) {
    let paired = pairing[..i].iter().flatten().count();
    if i == pairing.len() {
        if paired < pairs {
            return;
        }
        let total = (0..i).filter_map(|s| pairing[s].map(|j| d(s, j))).sum();
        if total < best.0 {
            *best = (total, Vec::new());
        }
        if total == best.0 {
            best.1.push(pairing.clone());
        }
        return;
    }
    // Spider `i` sits out, if enough spiders remain to fill the pairs.
    if pairing.len() - i > pairs - paired {
        pairing[i] = None;
        pair_up(i + 1, pairs, free, d, pairing, used, best);
    }
    for k in 0..free.len() {
        if !used[k] && paired < pairs {
            used[k] = true;
            pairing[i] = Some(free[k]);
            pair_up(i + 1, pairs, free, d, pairing, used, best);
            used[k] = false;
        }
    }
    pairing[i] = None;
}

/// Spider `i`'s closest free fly, the lowest identity on ties.
fn closest_fly(state: &State, i: usize) -> Option<usize> {
    let mut best: Option<(u32, usize)> = None;
    for j in 0..state.flies.len() {
        if !state.active[j] {
            continue;
        }
        let d = state.spiders[i].manhattan(state.flies[j]);
        if best.is_none_or(|(b, _)| d < b) {
            best = Some((d, j));
        }
    }
    best.map(|(_, j)| j)
}

proptest! {
    #[test]
    fn allocations_match_a_brute_force_over_fly_identities(
        preset in 0..3usize,
        side in 2..7u16,
        n in 1..5usize,
        m in 1..7usize,
        seed in any::<u64>(),
    ) {
        let rules = Rules { width: side, height: side, reset_margin: 0, ..Preset::ALL[preset].rules() };
        let Ok(scenario) = Scenario::new(rules, n, m) else { return Ok(()) };
        let mut rng = SimRng::seed_from_u64(seed);
        let mut s = State::random(&scenario, &mut rng);
        for active in &mut s.active {
            *active = rng.random_bool(0.6);
        }
        let optimal = optimal_hungarian(&s);
        let hungarian = allocate(&s, AllocationRule::Hungarian);
        prop_assert!(optimal.contains(&hungarian), "{hungarian:?} is not among {optimal:?} for {s:?}");
        let closest: Vec<_> = (0..n).map(|i| closest_fly(&s, i)).collect();
        prop_assert_eq!(allocate(&s, AllocationRule::Closest), closest, "{:?}", s);
    }
}

#[test]
fn the_brute_force_reference_is_not_vacuous() {
    // Three spiders, two free flies among four: the optimum is unique, and a
    // spider is left over.
    let s = state(
        &[(2, 4), (7, 3), (8, 6)],
        &[(2, 3), (2, 5), (7, 4), (8, 5)],
        &[false, true, false, true],
    );
    assert_eq!(optimal_hungarian(&s), [vec![Some(1), Some(3), Some(3)]]);
    // Two spiders equally far from two flies: both pairings are optimal.
    let s = state(&[(0, 0), (2, 2)], &[(0, 2), (2, 0)], &[true, true]);
    assert_eq!(
        optimal_hungarian(&s),
        [vec![Some(0), Some(1)], vec![Some(1), Some(0)]]
    );
}
