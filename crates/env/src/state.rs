//! Cells, actions and the state of one episode.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::EnvError;
use crate::rules::{Rules, Scenario};

/// A grid cell `(x, y)` with `0 ≤ x < width`, `0 ≤ y < height`.
///
/// Aligned to four bytes and compared as one `u32`, because the step's hot
/// loops are cell comparisons.
#[derive(Clone, Copy, Debug, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(C, align(4))]
pub struct Cell {
    /// Column.
    pub x: u16,
    /// Row; `Up` increases it.
    pub y: u16,
}

impl PartialEq for Cell {
    #[inline]
    fn eq(&self, other: &Cell) -> bool {
        self.key() == other.key()
    }
}

impl std::hash::Hash for Cell {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.key().hash(state);
    }
}

impl Cell {
    #[inline]
    fn key(self) -> u32 {
        (u32::from(self.y) << 16) | u32::from(self.x)
    }

    /// The cell `(x, y)`.
    pub const fn new(x: u16, y: u16) -> Cell {
        Cell { x, y }
    }

    /// Manhattan distance to `other`.
    pub fn manhattan(self, other: Cell) -> u32 {
        u32::from(self.x.abs_diff(other.x)) + u32::from(self.y.abs_diff(other.y))
    }

    /// The cell one `action` away, or `None` when that leaves the grid.
    #[inline]
    pub fn step(self, action: Action, rules: &Rules) -> Option<Cell> {
        let a = action.index();
        (self.open_actions(rules) & (1 << a) != 0).then(|| self.offset(a))
    }

    /// The actions that keep a piece on the grid from here, as a mask with
    /// bit `a` for the action of index `a` (`Stay`'s bit always set). Computed
    /// without branches: pieces stand anywhere, so a branch on where would
    /// be mispredicted.
    #[inline]
    pub(crate) fn open_actions(self, rules: &Rules) -> u8 {
        u8::from(self.y + 1 < rules.height)
            | u8::from(self.x > 0) << 1
            | u8::from(self.y > 0) << 2
            | u8::from(self.x + 1 < rules.width) << 3
            | 1 << 4
    }

    /// The cell one action of index `a` away, which must be open (see
    /// [`Cell::open_actions`]): a table of offsets, not a branch on `a`.
    #[inline]
    pub(crate) fn offset(self, a: usize) -> Cell {
        // Up, Left, Down, Right, Stay.
        const DX: [u16; 5] = [0, u16::MAX, 0, 1, 0];
        const DY: [u16; 5] = [1, 0, u16::MAX, 0, 0];
        Cell::new(self.x.wrapping_add(DX[a]), self.y.wrapping_add(DY[a]))
    }

    /// Row-major index `y · width + x`.
    pub fn index(self, rules: &Rules) -> usize {
        usize::from(self.y) * usize::from(rules.width) + usize::from(self.x)
    }

    /// Whether the cell lies on the grid.
    pub fn in_bounds(self, rules: &Rules) -> bool {
        self.x < rules.width && self.y < rules.height
    }
}

/// A spider action, numbered as in SPEC section 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum Action {
    /// `y + 1`.
    Up = 0,
    /// `x − 1`.
    Left = 1,
    /// `y − 1`.
    Down = 2,
    /// `x + 1`.
    Right = 3,
    /// Stay in place (only under rules with `stay`).
    Stay = 4,
}

impl Action {
    /// All five actions in index order.
    pub const ALL: [Action; 5] = [
        Action::Up,
        Action::Left,
        Action::Down,
        Action::Right,
        Action::Stay,
    ];

    /// The four moves in index order.
    pub const MOVES: [Action; 4] = [Action::Up, Action::Left, Action::Down, Action::Right];

    /// The actions available under `rules`, in index order.
    pub fn available(rules: &Rules) -> &'static [Action] {
        &Action::ALL[..rules.action_count()]
    }

    /// The action with this index, if any.
    pub fn from_index(index: usize) -> Option<Action> {
        Action::ALL.get(index).copied()
    }

    /// The action's index.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The full state of one episode. Captured flies keep the cell where they
/// were captured, with `active` off.
#[derive(Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct State {
    /// Completed steps.
    pub t: u32,
    /// Spider cells by identity.
    pub spiders: Vec<Cell>,
    /// Fly cells by identity.
    pub flies: Vec<Cell>,
    /// Whether each fly is still free.
    pub active: Vec<bool>,
}

impl Clone for State {
    fn clone(&self) -> State {
        State {
            t: self.t,
            spiders: self.spiders.clone(),
            flies: self.flies.clone(),
            active: self.active.clone(),
        }
    }

    /// Reuses `self`'s buffers, so that planners copying states in a hot
    /// loop allocate nothing.
    fn clone_from(&mut self, source: &State) {
        self.t = source.t;
        self.spiders.clone_from(&source.spiders);
        self.flies.clone_from(&source.flies);
        self.active.clone_from(&source.active);
    }
}

impl State {
    /// A reset: the `N + M` pieces on pairwise distinct start cells drawn
    /// uniformly (spiders first, then flies, by rejection).
    pub fn random<R: Rng + ?Sized>(scenario: &Scenario, rng: &mut R) -> State {
        let rules = scenario.rules();
        let w = rules.width - rules.reset_margin;
        let h = rules.height - rules.reset_margin;
        let pieces = scenario.spiders() + scenario.flies();
        let mut cells: Vec<Cell> = Vec::with_capacity(pieces);
        while cells.len() < pieces {
            let cell = Cell::new(rng.random_range(0..w), rng.random_range(0..h));
            if !cells.contains(&cell) {
                cells.push(cell);
            }
        }
        let flies = cells.split_off(scenario.spiders());
        State {
            t: 0,
            spiders: cells,
            active: vec![true; flies.len()],
            flies,
        }
    }

    /// A state at `t = 0` with all flies free, checked against the scenario
    /// (counts, bounds; under collision rules, distinct spider cells).
    pub fn from_cells(
        scenario: &Scenario,
        spiders: Vec<Cell>,
        flies: Vec<Cell>,
    ) -> Result<State, EnvError> {
        let state = State {
            t: 0,
            active: vec![true; flies.len()],
            spiders,
            flies,
        };
        state.check(scenario)?;
        Ok(state)
    }

    /// Checks that the state fits the scenario.
    pub fn check(&self, scenario: &Scenario) -> Result<(), EnvError> {
        let rules = scenario.rules();
        if self.spiders.len() != scenario.spiders() {
            return Err(EnvError::BadState(format!(
                "{} spiders, the scenario has {}",
                self.spiders.len(),
                scenario.spiders()
            )));
        }
        if self.flies.len() != scenario.flies() || self.active.len() != scenario.flies() {
            return Err(EnvError::BadState(format!(
                "{} flies and {} active flags, the scenario has {} flies",
                self.flies.len(),
                self.active.len(),
                scenario.flies()
            )));
        }
        if let Some(cell) = self
            .spiders
            .iter()
            .chain(&self.flies)
            .find(|c| !c.in_bounds(rules))
        {
            return Err(EnvError::BadState(format!("cell {cell:?} is off the grid")));
        }
        if rules.spider_collisions {
            for (i, a) in self.spiders.iter().enumerate() {
                if self.spiders[..i].contains(a) {
                    return Err(EnvError::BadState(format!(
                        "two spiders share cell {a:?}, which these rules forbid"
                    )));
                }
            }
        }
        Ok(())
    }

    /// Number of free flies.
    pub fn active_flies(&self) -> usize {
        self.active.iter().filter(|&&a| a).count()
    }

    /// Whether every fly has been captured. A scan without an early exit:
    /// which fly is the first free one is as good as random, so the exit
    /// branch would be mispredicted, and a handful of flags costs less.
    #[inline]
    pub fn all_captured(&self) -> bool {
        !self.active.iter().fold(false, |any, &active| any | active)
    }

    /// Whether the episode is over under `rules` (terminated or truncated).
    pub fn is_over(&self, rules: &Rules) -> bool {
        self.all_captured() || self.t >= rules.max_steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Preset;

    #[test]
    fn a_step_is_the_move_its_action_names_unless_it_leaves_the_grid() {
        let rules = Rules {
            width: 4,
            height: 3,
            ..Preset::Paper.rules()
        };
        for x in 0..rules.width {
            for y in 0..rules.height {
                let from = Cell::new(x, y);
                let (x, y) = (i32::from(x), i32::from(y));
                for action in Action::ALL {
                    let (tx, ty) = match action {
                        Action::Up => (x, y + 1),
                        Action::Left => (x - 1, y),
                        Action::Down => (x, y - 1),
                        Action::Right => (x + 1, y),
                        Action::Stay => (x, y),
                    };
                    let on_grid = (0..4).contains(&tx) && (0..3).contains(&ty);
                    let expected = on_grid.then(|| Cell::new(tx as u16, ty as u16));
                    assert_eq!(from.step(action, &rules), expected, "{from:?} {action:?}");
                }
            }
        }
    }
}
