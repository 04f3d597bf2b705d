//! The base policy inside simulations.
//!
//! `closest` is the inner loop of every simulation, so it is computed here by
//! [`closest_into`], an exact re-statement of
//! `pursuit_heuristics::closest_action` for all spiders at once: the free
//! flies are gathered once per step, and one pass over them gives every
//! action's distance to the nearest fly. A test checks it against the
//! heuristic on random states of every preset.

use pursuit_env::{Action, Policy, Rules, Scenario, SimRng, State};
use pursuit_heuristics::HungarianGreedy;
use rand::SeedableRng;

use crate::config::BasePolicy;

/// The base policy with whatever buffers it needs.
#[derive(Clone, Debug)]
pub(crate) enum Base {
    /// The free flies' columns and rows, reused from step to step.
    Closest(Free),
    /// The allocation's buffers, and a generator the heuristic never reads
    /// (the `Policy` trait asks for one).
    HungarianGreedy(Box<(HungarianGreedy, SimRng)>),
}

impl Base {
    pub(crate) fn new(base: BasePolicy) -> Base {
        match base {
            BasePolicy::Closest => Base::Closest(Free::default()),
            BasePolicy::HungarianGreedy => Base::HungarianGreedy(Box::new((
                HungarianGreedy::default(),
                SimRng::seed_from_u64(0),
            ))),
        }
    }

    /// Every spider's base action in `state`.
    #[inline]
    pub(crate) fn act(&mut self, scenario: &Scenario, state: &State, actions: &mut [Action]) {
        match self {
            Base::Closest(free) => closest_into(scenario.rules(), state, free, actions),
            Base::HungarianGreedy(inner) => {
                let (policy, rng) = &mut **inner;
                policy.act(scenario, state, rng, actions);
            }
        }
    }
}

/// A distance beyond any grid's ([`pursuit_env::MAX_SIDE`] is 1024).
const FAR: i16 = 1 << 12;
/// The key distance of a move off the grid, beyond `FAR`.
const CLOSED: i16 = FAR + 2;

/// The free flies of one state, columns and rows apart.
#[derive(Clone, Debug, Default)]
pub(crate) struct Free {
    x: Vec<i16>,
    y: Vec<i16>,
}

/// `pursuit_heuristics::closest_action` for every spider: for each available
/// action in index order, the distance from the cell it leads to (off the
/// grid: never chosen) to the nearest free fly; the smallest wins, ties to
/// the lowest index; with no free fly, `Up`.
#[inline]
pub(crate) fn closest_into(rules: &Rules, state: &State, free: &mut Free, actions: &mut [Action]) {
    free.x.clear();
    free.y.clear();
    for (fly, _) in state.flies.iter().zip(&state.active).filter(|(_, a)| **a) {
        // Sides are at most `MAX_SIDE` = 1024, so cells and distances fit.
        free.x.push(fly.x as i16);
        free.y.push(fly.y as i16);
    }
    if free.x.is_empty() {
        actions.fill(Action::Up);
        return;
    }
    let stay = rules.stay;
    let (width, height) = (rules.width, rules.height);
    for (spider, action) in state.spiders.iter().zip(actions.iter_mut()) {
        let (x, y) = (spider.x as i16, spider.y as i16);
        // The nearest fly's distance after Up, Left, Down, Right, Stay: a
        // move changes each distance by exactly one.
        let mut nearest = [FAR; 5];
        // Columns and rows in separate arrays of 16-bit lanes, so that the
        // minima vectorise even on baseline x86-64 (SSE2 has `pminsw`).
        for (&fx, &fy) in free.x.iter().zip(&free.y) {
            let (dx, dy) = (fx - x, fy - y);
            let d = dx.abs() + dy.abs();
            nearest[0] = nearest[0].min(d + 1 - 2 * i16::from(dy > 0));
            nearest[1] = nearest[1].min(d + 1 - 2 * i16::from(dx < 0));
            nearest[2] = nearest[2].min(d + 1 - 2 * i16::from(dy < 0));
            nearest[3] = nearest[3].min(d + 1 - 2 * i16::from(dx > 0));
            nearest[4] = nearest[4].min(d);
        }
        // Each action's key is its distance, then its index: the smallest
        // key is the nearest, ties to the lowest index. Closed moves get
        // `CLOSED`, above any distance, so they win only when every action is
        // closed, and then the lowest index (`Up`) wins, as in the heuristic.
        let key = |open: bool, k: usize| {
            let distance = if open { nearest[k] } else { CLOSED };
            ((distance as u32) << 3) | k as u32
        };
        let best = key(spider.y + 1 < height, 0)
            .min(key(x > 0, 1))
            .min(key(y > 0, 2).min(key(spider.x + 1 < width, 3)))
            .min(if stay { key(true, 4) } else { u32::MAX });
        *action = Action::ALL[(best & 7) as usize];
    }
}
