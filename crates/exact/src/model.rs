//! The step's outcomes on the numbered state space, taken from the
//! environment's own rule functions.
//!
//! Nothing here restates a rule. The spider phase is
//! [`pursuit_env::spider_phase`], run on a real [`State`]; a fly's move is
//! [`FlyOutcomes::distribution`], tabulated once per cell; a fly landing on a
//! spider is [`landing_capture`]. What this module adds is bookkeeping: that
//! flies move independently (so a joint outcome's probability is the product
//! of theirs) and how a resulting placement is numbered.

use pursuit_env::{
    Action, Cell, EnvError, FlyOutcomes, Scenario, State, StepReport, landing_capture, spider_phase,
};

use crate::space::{Layer, MAX_PIECES, Pieces, Space};

/// One fly's possible destinations: `(cell, probability)`, distinct cells.
#[derive(Clone, Copy, Debug, Default)]
struct FlyMoves {
    to: [(u32, f64); 5],
    len: usize,
}

/// A scenario's state space with its transition structure.
#[derive(Clone, Debug)]
pub(crate) struct Model {
    pub scenario: Scenario,
    pub space: Space,
    fly_moves: Vec<FlyMoves>,
    /// Actions per spider.
    pub actions: usize,
    /// Joint actions: `actions ^ spiders`, spider 0 the least significant digit.
    pub joint_actions: usize,
}

/// Reusable buffers for running the spider phase.
#[derive(Clone, Debug)]
pub(crate) struct Scratch {
    base: State,
    work: State,
    report: StepReport,
    pub actions: Vec<Action>,
}

/// A spider configuration's block, as the fly phase needs it.
#[derive(Clone, Debug)]
pub(crate) struct Block {
    pub config: u64,
    pub spiders: [u32; MAX_PIECES],
    spider_cells: Vec<Cell>,
    /// Elements fixing the configuration (see `Space::block_ties`).
    pub ties: Vec<u8>,
}

impl Model {
    pub(crate) fn new(scenario: &Scenario, space: Space) -> Model {
        let rules = scenario.rules();
        let fly_moves = (0..space.cells as u32)
            .map(|c| {
                let mut moves = FlyMoves::default();
                let from = cell_of(rules.width, c);
                for (to, p) in FlyOutcomes::new(rules, from).distribution() {
                    moves.to[moves.len] = (to.index(rules) as u32, p);
                    moves.len += 1;
                }
                moves
            })
            .collect();
        let actions = rules.action_count();
        Model {
            scenario: *scenario,
            joint_actions: actions.pow(space.n as u32),
            actions,
            space,
            fly_moves,
        }
    }

    pub(crate) fn cell(&self, c: u32) -> Cell {
        cell_of(self.space.rules.width, c)
    }

    pub(crate) fn scratch(&self) -> Scratch {
        let n = self.space.n;
        let m = self.space.m;
        let state = State {
            t: 0,
            spiders: vec![Cell::new(0, 0); n],
            flies: vec![Cell::new(0, 0); m],
            active: vec![false; m],
        };
        Scratch {
            work: state.clone(),
            base: state,
            report: StepReport::new(&self.scenario),
            actions: vec![Action::Up; n],
        }
    }

    /// The block of configuration `config`, or `None` when it holds no
    /// canonical state.
    pub(crate) fn block(&self, config: u64) -> Option<Block> {
        let spiders = self.space.config_cells(config);
        let ties = self.space.block_ties(config, &spiders[..self.space.n])?;
        Some(Block {
            config,
            spiders,
            spider_cells: spiders[..self.space.n]
                .iter()
                .map(|&c| self.cell(c))
                .collect(),
            ties,
        })
    }

    /// Whether the state with fly combination `flies` in `block` is canonical.
    #[inline]
    pub(crate) fn is_canonical(&self, block: &Block, combination: u64, flies: &[u32]) -> bool {
        block.ties.is_empty() || self.space.tied_fly_index(&block.ties, flies) == combination
    }

    /// The canonical-frame placement of a state of `layer` in `block`.
    pub(crate) fn pieces(&self, layer: &Layer, block: &Block, flies: &[u32]) -> Pieces {
        let mut pieces = Pieces {
            spiders: block.spiders,
            n: self.space.n,
            slots: self.space.layer_slots(layer),
            k: layer.k,
            ..Pieces::default()
        };
        pieces.flies[..layer.k].copy_from_slice(flies);
        pieces
    }

    /// The fly phase from a placement in `block` (spiders after their moves,
    /// free flies `flies` in the layer's slots `slots`): every joint outcome
    /// as `(canonical index, probability)` appended to `out`. Index 0 is the
    /// terminal state.
    pub(crate) fn fly_successors(
        &self,
        block: &Block,
        flies: &[u32],
        slots: &[u8],
        out: &mut Vec<(u64, f64)>,
    ) {
        let rules = self.scenario.rules();
        let k = flies.len();
        // Per fly: destinations, and whether landing there is a capture.
        let mut moves = [[(0u32, 0.0f64, false); 5]; MAX_PIECES];
        let mut counts = [0usize; MAX_PIECES];
        for j in 0..k {
            let table = &self.fly_moves[flies[j] as usize];
            counts[j] = table.len;
            for (slot, &(to, p)) in moves[j].iter_mut().zip(&table.to[..table.len]) {
                let captured = landing_capture(rules, &block.spider_cells, self.cell(to));
                *slot = (to, p, captured.is_some());
            }
        }
        let mut digits = [0usize; MAX_PIECES];
        let mut survivors = Pieces::default();
        loop {
            survivors.k = 0;
            let mut p = 1.0;
            for j in 0..k {
                let (to, q, captured) = moves[j][digits[j]];
                p *= q;
                if !captured {
                    survivors.flies[survivors.k] = to;
                    survivors.slots[survivors.k] = slots[j];
                    survivors.k += 1;
                }
            }
            out.push((self.index_in_block(block, &survivors), p));
            // Next joint outcome (odometer).
            let mut j = 0;
            while j < k {
                digits[j] += 1;
                if digits[j] < counts[j] {
                    break;
                }
                digits[j] = 0;
                j += 1;
            }
            if j == k {
                break;
            }
        }
    }

    /// The canonical index of `flies` (cells and slots) with `block`'s spiders.
    #[inline]
    fn index_in_block(&self, block: &Block, flies: &Pieces) -> u64 {
        if flies.k == 0 {
            return 0;
        }
        let layer = self.space.layer_for(flies);
        let combination = self.space.tied_fly_index(&block.ties, flies.flies());
        layer.offset + block.config * layer.block + combination
    }

    /// Loads a placement (canonical frame, flies in their slots) as the state
    /// the spider phase starts from.
    pub(crate) fn load(&self, scratch: &mut Scratch, pieces: &Pieces) {
        let base = &mut scratch.base;
        for (s, &c) in base.spiders.iter_mut().zip(pieces.spiders()) {
            *s = self.cell(c);
        }
        base.active.fill(false);
        base.flies.fill(Cell::new(0, 0));
        for (&c, &slot) in pieces.flies().iter().zip(&pieces.slots) {
            base.flies[usize::from(slot)] = self.cell(c);
            base.active[usize::from(slot)] = true;
        }
    }

    /// The loaded state, as a policy would see it.
    pub(crate) fn loaded(scratch: &Scratch) -> &State {
        &scratch.base
    }

    /// Writes joint action `joint` into `scratch.actions`.
    pub(crate) fn set_joint(&self, scratch: &mut Scratch, mut joint: usize) {
        for a in &mut scratch.actions {
            *a = Action::ALL[joint % self.actions];
            joint /= self.actions;
        }
    }

    /// Runs the spider phase from the loaded state with `scratch.actions`;
    /// the canonical index of the resulting placement (0 if every fly was
    /// captured).
    pub(crate) fn post(&self, scratch: &mut Scratch) -> Result<u64, EnvError> {
        // Field by field: the derived `clone_from` would allocate.
        let (base, work) = (&scratch.base, &mut scratch.work);
        work.t = base.t;
        work.spiders.copy_from_slice(&base.spiders);
        work.flies.copy_from_slice(&base.flies);
        work.active.copy_from_slice(&base.active);
        spider_phase(
            &self.scenario,
            &mut scratch.work,
            &scratch.actions,
            &mut scratch.report,
        )?;
        let pieces = self.space.pieces_of(&scratch.work);
        Ok(self.space.canonical(&pieces).0)
    }
}

fn cell_of(width: u16, c: u32) -> Cell {
    let w = u32::from(width);
    Cell::new((c % w) as u16, (c / w) as u16)
}
