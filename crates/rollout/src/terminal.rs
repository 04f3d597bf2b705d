//! The terminal estimate: what the flies still free at a fixed horizon are
//! expected to cost, in steps.

use pursuit_env::{Cell, FlyMoves, Rules, State};

use crate::config::{Parity, RolloutConfig, Terminal};

/// A terminal estimate resolved for one rule set: whether the parity penalty
/// applies is decided once, not per simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Estimator {
    terminal: Terminal,
    /// `None` where parity is not invariant or the penalty is off.
    parity: Option<Parity>,
    penalty: u32,
    width: u16,
    height: u16,
}

/// Whether every spider–fly distance keeps its parity across any unblocked
/// step under `rules` (SPEC section 2): flies always move by one, spiders
/// cannot stay, and only a spider's move captures.
pub fn parity_is_invariant(rules: &Rules) -> bool {
    rules.fly_moves == FlyMoves::Neighbours && !rules.stay && !rules.capture_on_fly_landing
}

impl Estimator {
    pub(crate) fn new(config: &RolloutConfig, rules: &Rules) -> Estimator {
        let parity =
            (config.parity != Parity::Off && parity_is_invariant(rules)).then_some(config.parity);
        Estimator {
            terminal: config.terminal,
            parity,
            penalty: config.parity_penalty,
            width: rules.width,
            height: rules.height,
        }
    }

    /// The estimate for `state`; zero when every fly is captured.
    #[inline]
    pub(crate) fn estimate(&self, state: &State) -> u32 {
        if self.terminal == Terminal::Zero {
            return 0;
        }
        let mut total = 0;
        for (&fly, _) in state.flies.iter().zip(&state.active).filter(|(_, a)| **a) {
            let nearest = state
                .spiders
                .iter()
                .map(|&spider| self.effective_distance(spider, fly))
                .min()
                .unwrap_or(0);
            total = match self.terminal {
                Terminal::MaxMin => total.max(nearest),
                _ => total + nearest,
            };
        }
        total
    }

    /// The distance from `spider` to `fly`, plus the parity penalty when it is even.
    #[inline]
    fn effective_distance(&self, spider: Cell, fly: Cell) -> u32 {
        let d = spider.manhattan(fly);
        let even = d.is_multiple_of(2);
        let penalty = match self.parity {
            Some(Parity::Constant) if even => self.penalty,
            Some(Parity::Wall) if even => u32::from(self.wall_distance(spider)) + 1,
            _ => 0,
        };
        d + penalty
    }

    /// Steps from `cell` to the nearest edge cell.
    #[inline]
    fn wall_distance(&self, cell: Cell) -> u16 {
        let right = self.width - 1 - cell.x;
        let top = self.height - 1 - cell.y;
        cell.x.min(cell.y).min(right).min(top)
    }
}
