//! The rules of one step as reusable pieces: the deterministic spider phase,
//! the distribution of one fly's move, and the landing capture.
//!
//! [`step`](fn@crate::step) is built from exactly these functions, and so is any
//! exact solver that enumerates a step's outcomes instead of sampling them
//! (`pursuit-exact`). Keeping them in one place means there is one definition
//! of the rules: a change here changes the simulation and the solver together.

use std::hint::select_unpredictable;

use crate::error::EnvError;
use crate::rules::{FlyMoves, Rules, Scenario};
use crate::state::{Action, Cell, State};
use crate::step::{MoveOutcome, SpiderEvent, StepReport};

/// The cells a free fly may move to from one cell, each equally likely
/// (SPEC section 2, step 3, and the ma-gym fly of the `ma-gym` preset).
///
/// Entries are listed in action order and may repeat: under
/// [`FlyMoves::UniformFive`] every pick that would leave the grid is the
/// fly's own cell, so a corner cell lists itself three times.
/// [`step`](fn@crate::step) picks entry `k` with `k` uniform in `0..len()`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FlyOutcomes {
    cells: [Cell; 5],
    len: u8,
}

impl FlyOutcomes {
    /// The outcomes of a fly on `from` under `rules`.
    #[inline]
    pub fn new(rules: &Rules, from: Cell) -> FlyOutcomes {
        let mut cells = [from; 5];
        let mut len = 0;
        match rules.fly_moves {
            FlyMoves::Neighbours => {
                for action in Action::MOVES {
                    if let Some(to) = from.step(action, rules) {
                        cells[len] = to;
                        len += 1;
                    }
                }
            }
            FlyMoves::UniformFive => {
                for (slot, action) in cells.iter_mut().zip(Action::ALL) {
                    *slot = from.step(action, rules).unwrap_or(from);
                }
                len = 5;
            }
        }
        FlyOutcomes {
            cells,
            len: len as u8,
        }
    }

    /// The equally likely outcomes, in action order (possibly repeated).
    #[inline]
    pub fn cells(&self) -> &[Cell] {
        &self.cells[..usize::from(self.len)]
    }

    /// Number of equally likely entries (at least 1 on any grid of two or more cells).
    #[inline]
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// Whether there is no entry (only on a 1 × 1 grid, where no scenario fits).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The probability of each entry, `1 / len()`.
    #[inline]
    pub fn probability(&self) -> f64 {
        1.0 / f64::from(self.len)
    }

    /// The distinct destination cells with their probabilities, in order of
    /// first appearance: what an exact solver sums over.
    pub fn distribution(&self) -> impl Iterator<Item = (Cell, f64)> + '_ {
        let cells = self.cells();
        let len = cells.len() as f64;
        cells
            .iter()
            .enumerate()
            .filter(move |&(k, cell)| !cells[..k].contains(cell))
            .map(move |(_, &cell)| {
                let repeats = cells.iter().filter(|&&c| c == cell).count();
                (cell, repeats as f64 / len)
            })
    }
}

/// The spider credited with a fly that ends its move on `cell`, if the rules
/// capture on landing and a spider is there (the lowest identity when several
/// share the cell, as in ma-gym).
#[inline]
pub fn landing_capture(rules: &Rules, spiders: &[Cell], cell: Cell) -> Option<usize> {
    if !rules.capture_on_fly_landing {
        return None;
    }
    spiders.iter().position(|&s| s == cell)
}

/// Steps 1 and 2 of SPEC section 2, which involve no randomness: every spider
/// acts in identity order (blocked by the edge, or by another spider under
/// collision rules), and a spider that moves onto free flies captures them
/// under `capture_on_spider_move`.
///
/// Checks the per-call inputs first (one action per spider, `Stay` only where
/// allowed, episode not over) and changes nothing when they are wrong. On
/// success `report` holds this phase's events (resized if needed): every
/// spider's event, `flies_before`, and the captures made by moves. `t` is not
/// advanced; [`step`](fn@crate::step) does that after the flies move.
pub fn spider_phase(
    scenario: &Scenario,
    state: &mut State,
    actions: &[Action],
    report: &mut StepReport,
) -> Result<(), EnvError> {
    let rules = scenario.rules();
    if actions.len() != state.spiders.len() {
        return Err(EnvError::ActionCount {
            expected: state.spiders.len(),
            got: actions.len(),
        });
    }
    if !rules.stay
        && let Some(spider) = actions.iter().position(|&a| a == Action::Stay)
    {
        return Err(EnvError::StayNotAllowed { spider });
    }
    if state.is_over(rules) {
        return Err(EnvError::EpisodeOver { t: state.t });
    }
    if report.spiders.len() != state.spiders.len() || report.captured_by.len() != state.flies.len()
    {
        *report = StepReport::new(scenario);
    }
    report.flies_before.copy_from_slice(&state.flies);
    report.captured_by.fill(None);
    report.captures = 0;
    move_spiders(rules, state, actions, report);
    Ok(())
}

fn move_spiders(rules: &Rules, state: &mut State, actions: &[Action], report: &mut StepReport) {
    for (i, &action) in actions.iter().enumerate() {
        let from = state.spiders[i];
        // The target, whether it is on the grid (see `Cell::open_actions`)
        // and whether a spider stands there are all computed, and the
        // outcome picked from them, without a branch: with actions as
        // varied as a learner's, each would be as good as random to the
        // branch predictor. (Off the grid the target is a wrapped cell that
        // no spider stands on; on `Stay` it is the spider's own cell.)
        let a = action.index();
        let target = from.offset(a);
        let off_grid = from.open_actions(rules) & (1 << a) == 0;
        let stays = action == Action::Stay;
        let occupied = rules.spider_collisions & any_at(&state.spiders, target);
        let outcome = select_unpredictable(
            off_grid,
            MoveOutcome::BlockedByEdge,
            select_unpredictable(
                stays,
                MoveOutcome::Stayed,
                select_unpredictable(occupied, MoveOutcome::BlockedBySpider, MoveOutcome::Moved),
            ),
        );
        let moved = outcome == MoveOutcome::Moved;
        let to = select_unpredictable(moved, target, from);
        state.spiders[i] = to;
        let mut captures = 0;
        // Captures are rare: one branch on whether there is any.
        if moved & rules.capture_on_spider_move & any_fly_at(state, to) {
            for (j, fly) in state.flies.iter().enumerate() {
                if state.active[j] && *fly == to {
                    state.active[j] = false;
                    report.captured_by[j] = Some(i as u16);
                    captures += 1;
                }
            }
        }
        report.spiders[i] = SpiderEvent {
            from,
            to,
            outcome,
            captures,
        };
        report.captures += usize::from(captures);
    }
}

/// Whether a piece of `cells` is on `cell`: a branch-free scan.
#[inline]
fn any_at(cells: &[Cell], cell: Cell) -> bool {
    cells.iter().fold(false, |hit, &c| hit | (c == cell))
}

/// Whether a free fly is on `cell`: a branch-free scan, since captures are
/// rare and the scan runs for every moving spider.
#[inline]
fn any_fly_at(state: &State, cell: Cell) -> bool {
    state
        .flies
        .iter()
        .zip(&state.active)
        .fold(false, |hit, (&fly, &active)| hit | (active & (fly == cell)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rules::Preset;

    fn outcomes(preset: Preset, x: u16, y: u16) -> Vec<(Cell, f64)> {
        FlyOutcomes::new(&preset.rules(), Cell::new(x, y))
            .distribution()
            .collect()
    }

    #[test]
    fn fly_outcomes_are_the_rules_of_each_preset() {
        let c = Cell::new;
        assert_eq!(
            outcomes(Preset::Paper, 4, 4),
            [
                (c(4, 5), 0.25),
                (c(3, 4), 0.25),
                (c(4, 3), 0.25),
                (c(5, 4), 0.25)
            ]
        );
        assert_eq!(
            outcomes(Preset::Paper, 0, 0),
            [(c(0, 1), 0.5), (c(1, 0), 0.5)]
        );
        assert_eq!(
            outcomes(Preset::MaGym, 0, 0),
            [(c(0, 1), 0.2), (c(0, 0), 0.6), (c(1, 0), 0.2)]
        );
        for preset in Preset::ALL {
            for (x, y) in [(0, 0), (0, 5), (9, 9), (3, 4)] {
                let total: f64 = outcomes(preset, x, y).iter().map(|o| o.1).sum();
                assert!((total - 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn landing_captures_only_under_contact_rules() {
        let spiders = [Cell::new(1, 1), Cell::new(2, 2), Cell::new(2, 2)];
        let paper = Preset::Paper.rules();
        let contact = Preset::Contact.rules();
        assert_eq!(landing_capture(&paper, &spiders, Cell::new(2, 2)), None);
        assert_eq!(
            landing_capture(&contact, &spiders, Cell::new(2, 2)),
            Some(1)
        );
        assert_eq!(landing_capture(&contact, &spiders, Cell::new(3, 2)), None);
    }
}
