//! One step of the world, reporting every per-spider event so that rewards
//! never have to re-derive them.

use rand::Rng;
use rand::SeedableRng;

use crate::SimRng;
use crate::error::EnvError;
use crate::rules::{FlyMoves, Rules, Scenario};
use crate::state::{Action, Cell, State};
use crate::transition::{landing_capture, spider_phase};

/// What happened to one spider's chosen action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MoveOutcome {
    /// It moved to the target cell.
    Moved,
    /// It chose `Stay`.
    Stayed,
    /// The target was off the grid, so it stayed (a *boundary* event).
    BlockedByEdge,
    /// Another spider held the target, so it stayed (a *collision* event).
    BlockedBySpider,
}

/// One spider's part of a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SpiderEvent {
    /// Its cell at the start of the step.
    pub from: Cell,
    /// Its cell after the spiders' moves (and at the end of the step).
    pub to: Cell,
    /// What became of its action.
    pub outcome: MoveOutcome,
    /// Flies it captured in this step, by moving onto them or by them landing on it.
    pub captures: u16,
}

/// Where an episode stands after a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Status {
    /// Flies remain and `t < max_steps`.
    #[default]
    Running,
    /// Every fly is captured.
    Terminated,
    /// `t` reached `max_steps` with flies still free.
    Truncated,
}

impl Status {
    /// Whether the episode has ended.
    pub fn is_over(self) -> bool {
        self != Status::Running
    }
}

/// Everything a step did, in buffers reused from step to step.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StepReport {
    /// One event per spider, by identity.
    pub spiders: Vec<SpiderEvent>,
    /// Every fly's cell at the start of the step, which is where it stood
    /// while the spiders moved.
    pub flies_before: Vec<Cell>,
    /// Per fly, the spider that captured it in this step.
    pub captured_by: Vec<Option<u16>>,
    /// Flies captured in this step.
    pub captures: usize,
    /// The episode's status after the step.
    pub status: Status,
}

impl StepReport {
    /// A report sized for `scenario`.
    pub fn new(scenario: &Scenario) -> StepReport {
        let event = SpiderEvent {
            from: Cell::new(0, 0),
            to: Cell::new(0, 0),
            outcome: MoveOutcome::Stayed,
            captures: 0,
        };
        StepReport {
            spiders: vec![event; scenario.spiders()],
            flies_before: vec![Cell::new(0, 0); scenario.flies()],
            captured_by: vec![None; scenario.flies()],
            captures: 0,
            status: Status::Running,
        }
    }
}

/// Advances `state` by one step under `scenario`'s rules (SPEC section 2):
/// spiders act in identity order, then every free fly moves, then `t += 1`.
///
/// `actions` holds one action per spider. The random fly moves come from `rng`;
/// nothing else is random. `report` is overwritten (and resized if needed).
///
/// The step is [`spider_phase`] followed by one draw from each free fly's
/// [`FlyOutcomes`](crate::FlyOutcomes) and the [`landing_capture`] rule: the same definitions an
/// exact solver enumerates.
pub fn step<R: Rng + ?Sized>(
    scenario: &Scenario,
    state: &mut State,
    actions: &[Action],
    rng: &mut R,
    report: &mut StepReport,
) -> Result<Status, EnvError> {
    spider_phase(scenario, state, actions, report)?;
    move_flies(scenario, state, rng, report);

    let rules = scenario.rules();
    state.t += 1;
    report.status = if state.all_captured() {
        Status::Terminated
    } else if state.t >= rules.max_steps {
        Status::Truncated
    } else {
        Status::Running
    };
    Ok(report.status)
}

fn move_flies<R: Rng + ?Sized>(
    scenario: &Scenario,
    state: &mut State,
    rng: &mut R,
    report: &mut StepReport,
) {
    let rules = scenario.rules();
    let mut bits = BitPool::new(rng);
    // The free flies of each block of 64 as a bit set, gathered without a
    // branch (which flies are free is as good as random to the branch
    // predictor), then visited in identity order, as a loop over every fly
    // skipping the captured ones would. A fly captured on landing is the
    // one just moved, so the set taken up front stays exact.
    for block in (0..state.flies.len()).step_by(64) {
        let end = state.flies.len().min(block + 64);
        let mut free = state.active[block..end]
            .iter()
            .enumerate()
            .fold(0u64, |set, (k, &active)| set | (u64::from(active) << k));
        while free != 0 {
            let j = block + free.trailing_zeros() as usize;
            free &= free - 1;
            let to = fly_move(rules, state.flies[j], &mut bits);
            state.flies[j] = to;
            if let Some(i) = landing_capture(rules, &state.spiders, to) {
                state.active[j] = false;
                report.captured_by[j] = Some(i as u16);
                report.spiders[i].captures += 1;
                report.captures += 1;
            }
        }
    }
}

/// A free fly's move from `from`: entry `bits.below(len)` of its
/// [`FlyOutcomes`](crate::FlyOutcomes), found without listing them and without branching on
/// where the fly stands (its position is random, so such branches are
/// mispredicted): the moves that stay on the grid are a 4-bit mask
/// ([`Cell::open_actions`]), and tables give the mask's `k`-th move and each
/// action's offset.
#[inline]
fn fly_move<R: Rng + ?Sized>(rules: &Rules, from: Cell, bits: &mut BitPool<'_, R>) -> Cell {
    // NTH[mask][k]: the `k`-th action (in action order) of the moves in `mask`.
    const NTH: [[u8; 4]; 16] = {
        let mut table = [[0u8; 4]; 16];
        let mut mask = 0;
        while mask < 16 {
            let (mut action, mut k) = (0, 0);
            while action < 4 {
                if mask & (1 << action) != 0 {
                    table[mask][k] = action as u8;
                    k += 1;
                }
                action += 1;
            }
            mask += 1;
        }
        table
    };
    let open = from.open_actions(rules) & 0b1111;
    let action = match rules.fly_moves {
        // The moves that stay on the grid, equally likely.
        FlyMoves::Neighbours => {
            let k = bits.below(open.count_ones());
            usize::from(NTH[usize::from(open)][k as usize & 3])
        }
        // Five equally likely actions; one off the grid leaves the fly
        // where it is, as `Stay` (action 4) does.
        FlyMoves::UniformFive => {
            let k = bits.below(5) as usize;
            let stays = k == 4 || open & (1 << (k & 3)) == 0;
            if stays { 4 } else { k }
        }
    };
    from.offset(action)
}

/// Uniform small integers from as few random bits as possible: one 64-bit
/// draw serves a whole step's flies. `below(k)` takes the fewest bits that
/// can hold `k − 1` and rejects values `≥ k`, so every outcome is exactly
/// equally likely.
struct BitPool<'a, R: ?Sized> {
    rng: &'a mut R,
    bits: u64,
    left: u32,
}

impl<'a, R: Rng + ?Sized> BitPool<'a, R> {
    fn new(rng: &'a mut R) -> Self {
        BitPool {
            rng,
            bits: 0,
            left: 0,
        }
    }

    /// A uniform value in `0..k`, for `1 ≤ k ≤ 2³²`.
    #[inline]
    fn below(&mut self, k: u32) -> u32 {
        debug_assert!(k >= 1);
        let width = u32::BITS - (k - 1).leading_zeros();
        if width == 0 {
            return 0;
        }
        let mask = (1u64 << width) - 1;
        loop {
            if self.left < width {
                self.bits = self.rng.next_u64();
                self.left = u64::BITS;
            }
            let value = (self.bits & mask) as u32;
            self.bits >>= width;
            self.left -= width;
            if value < k {
                return value;
            }
        }
    }
}

/// A world that owns its scenario, state, random generator and step report:
/// the convenient way to run episodes one after another.
#[derive(Clone, Debug)]
pub struct Env {
    scenario: Scenario,
    state: State,
    rng: SimRng,
    report: StepReport,
}

impl Env {
    /// A world reset with `seed`.
    pub fn new(scenario: Scenario, seed: u64) -> Env {
        let mut rng = SimRng::seed_from_u64(seed);
        let state = State::random(&scenario, &mut rng);
        Env {
            report: StepReport::new(&scenario),
            scenario,
            state,
            rng,
        }
    }

    /// A world that starts from a given state, with fly moves drawn from `seed`.
    pub fn from_state(scenario: Scenario, state: State, seed: u64) -> Result<Env, EnvError> {
        state.check(&scenario)?;
        Ok(Env {
            report: StepReport::new(&scenario),
            scenario,
            state,
            rng: SimRng::seed_from_u64(seed),
        })
    }

    /// Starts a new episode: the reset and the fly moves that follow are all
    /// drawn from `seed`, so a seed fixes the initial state for every method.
    pub fn reset(&mut self, seed: u64) -> &State {
        self.rng = SimRng::seed_from_u64(seed);
        self.state = State::random(&self.scenario, &mut self.rng);
        &self.state
    }

    /// One step; see [`step`].
    pub fn step(&mut self, actions: &[Action]) -> Result<&StepReport, EnvError> {
        step(
            &self.scenario,
            &mut self.state,
            actions,
            &mut self.rng,
            &mut self.report,
        )?;
        Ok(&self.report)
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The last step's report.
    pub fn report(&self) -> &StepReport {
        &self.report
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transition::FlyOutcomes;

    #[test]
    fn a_fly_moves_to_the_entry_its_outcomes_list() {
        // The tables draw what listing the outcomes draws and land where it
        // lands, on every cell (edges and corners included).
        for preset in crate::Preset::ALL {
            let rules = Rules {
                width: 4,
                height: 3,
                ..preset.rules()
            };
            for x in 0..rules.width {
                for y in 0..rules.height {
                    let from = Cell::new(x, y);
                    let outcomes = FlyOutcomes::new(&rules, from);
                    for seed in 0..40 {
                        let (mut a, mut b) =
                            (SimRng::seed_from_u64(seed), SimRng::seed_from_u64(seed));
                        let (mut fast, mut listed) = (BitPool::new(&mut a), BitPool::new(&mut b));
                        for _ in 0..3 {
                            let expected =
                                outcomes.cells()[listed.below(outcomes.len() as u32) as usize];
                            assert_eq!(fly_move(&rules, from, &mut fast), expected);
                        }
                        assert_eq!((fast.bits, fast.left), (listed.bits, listed.left));
                    }
                }
            }
        }
    }

    #[test]
    fn free_flies_move_in_identity_order_past_one_block_of_64() {
        // `move_flies` visits the free flies through bit sets of 64: on a
        // grid of 130 flies with captured ones scattered among them, under
        // every preset (landing captures included), it moves the flies a
        // plain loop over every fly that skips the captured ones moves, from
        // the same bits, and makes the same landing captures.
        for preset in crate::Preset::ALL {
            let rules = Rules {
                width: 16,
                height: 16,
                ..preset.rules()
            };
            let scenario = Scenario::new(rules, 4, 130).unwrap();
            for seed in 0..10 {
                let mut rng = SimRng::seed_from_u64(seed);
                let mut state = State::random(&scenario, &mut rng);
                for j in (0..130).filter(|j| (j * 7 + seed as usize).is_multiple_of(5)) {
                    state.active[j] = false;
                }
                let mut expected = state.clone();
                let mut report = StepReport::new(&scenario);
                let mut expected_report = report.clone();
                let (mut a, mut b) = (SimRng::seed_from_u64(seed), SimRng::seed_from_u64(seed));
                move_flies(&scenario, &mut state, &mut a, &mut report);
                let mut bits = BitPool::new(&mut b);
                for j in 0..130 {
                    if !expected.active[j] {
                        continue;
                    }
                    let to = fly_move(&rules, expected.flies[j], &mut bits);
                    expected.flies[j] = to;
                    if let Some(i) = landing_capture(&rules, &expected.spiders, to) {
                        expected.active[j] = false;
                        expected_report.captured_by[j] = Some(i as u16);
                        expected_report.captures += 1;
                    }
                }
                assert_eq!(state, expected, "{preset:?}, seed {seed}");
                assert_eq!(report.captured_by, expected_report.captured_by);
                assert_eq!(report.captures, expected_report.captures);
                assert_eq!(
                    rand::RngCore::next_u64(&mut a),
                    rand::RngCore::next_u64(&mut b),
                    "as many draws"
                );
            }
        }
    }

    #[test]
    fn bit_pool_is_uniform() {
        let mut rng = SimRng::seed_from_u64(0);
        let mut pool = BitPool::new(&mut rng);
        for k in [1u32, 2, 3, 4, 5, 7] {
            let mut counts = vec![0u32; k as usize];
            let draws = 60_000;
            for _ in 0..draws {
                counts[pool.below(k) as usize] += 1;
            }
            let expected = f64::from(draws) / f64::from(k);
            for &c in &counts {
                assert!(
                    (f64::from(c) - expected).abs() < 0.03 * expected,
                    "k = {k}: {counts:?}"
                );
            }
        }
    }
}
