//! The "dynamic state representation" of SPEC section 5, written into
//! caller-provided `f32` buffers so that a training loop allocates nothing
//! per step.
//!
//! Three encodings share one [`Observer`]:
//! - [`Observer::write_agent`], a decentralised actor's view: own cell,
//!   identity, the other spiders, every fly slot with its allocation flag;
//! - [`Observer::write_local`], an independent learner's view (DQN): own cell
//!   and the flies only;
//! - [`Observer::write_global`], the centralised critic's state.
//!
//! Coordinates are divided by the grid's width (`x`) or height (`y`); relative
//! coordinates are `other − own`. Fly slots run to `max_flies`, so one network
//! can serve scenarios with fewer flies: missing and captured flies are zeros.

use serde::{Deserialize, Serialize};

use crate::error::EnvError;
use crate::rules::Scenario;
use crate::state::{Action, Cell, State};

/// Switches of the encodings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObsConfig {
    /// Fly slots in every encoding; `None` means the scenario's fly count.
    pub max_flies: Option<usize>,
    /// Per fly slot, the parity of the spider–fly Manhattan distance (1 when
    /// odd, the only distance from which a capture is possible under `paper`).
    pub parity: bool,
    /// Per action, whether that move is blocked right now (edge or spider).
    pub blocked: bool,
}

/// Encodes states of one scenario; see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct Observer {
    scenario: Scenario,
    config: ObsConfig,
    max_flies: usize,
    inv_w: f32,
    inv_h: f32,
    /// The three encodings' lengths, computed once: every write checks its
    /// buffer against one.
    lens: Lens,
}

/// Lengths of the three encodings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Lens {
    agent: usize,
    local: usize,
    global: usize,
}

/// Entries per fly slot in the actor's view: dx, dy, active, assigned.
const AGENT_FLY: usize = 4;
/// Entries per fly slot in the local view: dx, dy, active.
const LOCAL_FLY: usize = 3;

impl Observer {
    /// An observer for `scenario`; fails when `max_flies` is below its fly count.
    pub fn new(scenario: Scenario, config: ObsConfig) -> Result<Observer, EnvError> {
        let max_flies = config.max_flies.unwrap_or(scenario.flies());
        if max_flies < scenario.flies() {
            return Err(EnvError::Invalid(format!(
                "max_flies = {max_flies} is below the scenario's {} flies",
                scenario.flies()
            )));
        }
        let rules = scenario.rules();
        let n = scenario.spiders();
        let parity = usize::from(config.parity);
        let blocked = if config.blocked {
            rules.action_count()
        } else {
            0
        };
        let pairs = n * max_flies;
        let lens = Lens {
            agent: 2 + n + 2 * (n - 1) + max_flies * (AGENT_FLY + parity) + blocked,
            local: 2 + max_flies * (LOCAL_FLY + parity) + blocked,
            global: 2 * n + 3 * max_flies + pairs + pairs * parity + 1,
        };
        Ok(Observer {
            scenario,
            config,
            max_flies,
            inv_w: 1.0 / f32::from(rules.width),
            inv_h: 1.0 / f32::from(rules.height),
            lens,
        })
    }

    /// The scenario encoded.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The switches.
    pub fn config(&self) -> ObsConfig {
        self.config
    }

    /// Fly slots per encoding.
    pub fn max_flies(&self) -> usize {
        self.max_flies
    }

    fn parity_len(&self) -> usize {
        usize::from(self.config.parity)
    }

    /// Length of [`Observer::write_agent`]'s output.
    pub fn agent_len(&self) -> usize {
        self.lens.agent
    }

    /// Length of [`Observer::write_local`]'s output.
    pub fn local_len(&self) -> usize {
        self.lens.local
    }

    /// Length of [`Observer::write_global`]'s output.
    pub fn global_len(&self) -> usize {
        self.lens.global
    }

    /// Spider `agent`'s actor observation. `allocation[i]` is spider `i`'s
    /// allocated fly (`None` once every fly is captured).
    pub fn write_agent(
        &self,
        state: &State,
        allocation: &[Option<usize>],
        agent: usize,
        out: &mut [f32],
    ) {
        assert_eq!(out.len(), self.agent_len(), "actor observation buffer");
        let n = self.scenario.spiders();
        let own = state.spiders[agent];
        let (own_out, rest) = out.split_at_mut(2);
        own_out.copy_from_slice(&self.cell(own));
        let (identity, rest) = rest.split_at_mut(n);
        // A loop, not `fill` and a store: `fill` of a few entries is a call
        // to `memset`.
        for (i, flag) in identity.iter_mut().enumerate() {
            *flag = f32::from(u8::from(i == agent));
        }
        let (others, rest) = rest.split_at_mut(2 * (n - 1));
        // The `k`-th other spider is `k`, or `k + 1` from `agent` on: an
        // index computed rather than a filter, whose skip would be a
        // mispredicted branch for every agent but the last.
        for (k, pair) in others.chunks_exact_mut(2).enumerate() {
            let other = state.spiders[k + usize::from(k >= agent)];
            pair.copy_from_slice(&self.relative(own, other));
        }
        let slot = AGENT_FLY + self.parity_len();
        let (flies, blocked) = rest.split_at_mut(self.max_flies * slot);
        // No fly has identity `usize::MAX`: no slot is flagged without a target.
        let target = allocation[agent].unwrap_or(usize::MAX);
        self.write_fly_slots::<true>(state, own, flies, |j| f32::from(u8::from(j == target)));
        self.write_blocked(state, agent, blocked);
    }

    /// Spider `agent`'s local observation: its own cell and the flies.
    pub fn write_local(&self, state: &State, agent: usize, out: &mut [f32]) {
        assert_eq!(out.len(), self.local_len(), "local observation buffer");
        let own = state.spiders[agent];
        let (own_out, rest) = out.split_at_mut(2);
        own_out.copy_from_slice(&self.cell(own));
        let slot = LOCAL_FLY + self.parity_len();
        let (flies, blocked) = rest.split_at_mut(self.max_flies * slot);
        self.write_fly_slots::<false>(state, own, flies, |_| 0.0);
        self.write_blocked(state, agent, blocked);
    }

    /// The fly slots of a spider at `own`: `dx, dy, active`, then `extra(j)`
    /// when `EXTRA`, then the optional parity; zeros for missing and captured
    /// flies. Dispatches to [`Observer::fly_slots`] with the slot's layout as
    /// constants.
    #[inline]
    fn write_fly_slots<const EXTRA: bool>(
        &self,
        state: &State,
        own: Cell,
        out: &mut [f32],
        extra: impl Fn(usize) -> f32,
    ) {
        match (EXTRA, self.config.parity) {
            (true, false) => self.fly_slots::<{ AGENT_FLY }, true, false>(state, own, out, extra),
            (true, true) => self.fly_slots::<{ AGENT_FLY + 1 }, true, true>(state, own, out, extra),
            (false, false) => self.fly_slots::<{ LOCAL_FLY }, false, false>(state, own, out, extra),
            (false, true) => {
                self.fly_slots::<{ LOCAL_FLY + 1 }, false, true>(state, own, out, extra)
            }
        }
    }

    /// [`Observer::write_fly_slots`] for a slot of `SLOT` entries, with
    /// `extra` and the parity when `EXTRA` and `PARITY` say so. A captured
    /// fly's entries are masked to zero rather than branched over (which
    /// flies are captured is as good as random to the branch predictor);
    /// `+0.0` either way, the bits `fill(0.0)` writes.
    #[inline(always)]
    fn fly_slots<const SLOT: usize, const EXTRA: bool, const PARITY: bool>(
        &self,
        state: &State,
        own: Cell,
        out: &mut [f32],
        extra: impl Fn(usize) -> f32,
    ) {
        let (slots, rest) = out.as_chunks_mut::<SLOT>();
        debug_assert!(rest.is_empty(), "layout length mismatch");
        let count = state.flies.len().min(slots.len());
        let (slots, missing) = slots.split_at_mut(count);
        let (flies, active) = (&state.flies[..count], &state.active[..count]);
        // One fly after another, each slot written whole: `dx, dy` from
        // `relative`, then the active flag `1.0` and `extra`. Slices of one
        // length leave no bounds to check.
        for j in 0..count {
            let fly = flies[j];
            let mask = 0u32.wrapping_sub(u32::from(active[j]));
            let keep = |value: f32| f32::from_bits(value.to_bits() & mask);
            let entries = &mut slots[j];
            let delta = difference(own, fly);
            let [dx, dy] = self.scale(delta);
            entries[0] = keep(dx);
            entries[1] = keep(dy);
            entries[2] = keep(1.0);
            if EXTRA {
                entries[3] = keep(extra(j));
            }
            if PARITY {
                entries[SLOT - 1] = keep(parity(delta));
            }
        }
        for entries in missing {
            *entries = [0.0; SLOT];
        }
    }

    /// The global state: every spider, every fly slot with its active flag,
    /// the allocation as one-hot rows, optional parities, and `t / max_steps`.
    pub fn write_global(&self, state: &State, allocation: &[Option<usize>], out: &mut [f32]) {
        assert_eq!(out.len(), self.global_len(), "global state buffer");
        let mut w = Writer::new(out);
        for &spider in &state.spiders {
            w.pair(self.cell(spider));
        }
        for j in 0..self.max_flies {
            if j < state.flies.len() && state.active[j] {
                w.pair(self.cell(state.flies[j]));
                w.push(1.0);
            } else {
                w.zeros(3);
            }
        }
        for assigned in allocation {
            for j in 0..self.max_flies {
                w.push(f32::from(u8::from(*assigned == Some(j))));
            }
        }
        if self.config.parity {
            for &spider in &state.spiders {
                for j in 0..self.max_flies {
                    let free = j < state.flies.len() && state.active[j];
                    w.push(if free {
                        parity(difference(spider, state.flies[j]))
                    } else {
                        0.0
                    });
                }
            }
        }
        w.push(state.t as f32 / self.scenario.rules().max_steps as f32);
        w.finish();
    }

    /// The blocked flags of spider `agent`, into `out` (empty when they are
    /// switched off).
    #[inline]
    fn write_blocked(&self, state: &State, agent: usize, out: &mut [f32]) {
        if !self.config.blocked {
            debug_assert!(out.is_empty(), "layout length mismatch");
            return;
        }
        let rules = self.scenario.rules();
        let own = state.spiders[agent];
        // Bit `a` set where action `a` keeps the spider on the grid, and
        // where another spider stands one move `a` away: every spider
        // against the four neighbours, without a search that stops early
        // (where the spiders stand is as good as random to the branch
        // predictor). `Stay` is never blocked: its bit is always open and
        // never occupied. (The step's `any_at` for each neighbour, four
        // scans of the spiders, measured 1.3% more instructions per step.)
        let open = own.open_actions(rules);
        let mut occupied = 0u8;
        if rules.spider_collisions {
            let neighbours = Action::MOVES.map(|a| own.offset(a.index()));
            for &spider in &state.spiders {
                for (a, &cell) in neighbours.iter().enumerate() {
                    occupied |= u8::from(spider == cell) << a;
                }
            }
        }
        let blocked = !open | occupied;
        for (a, flag) in out.iter_mut().enumerate() {
            *flag = f32::from(blocked >> a & 1);
        }
    }

    /// A cell's grid-normalised coordinates.
    #[inline]
    fn cell(&self, cell: Cell) -> [f32; 2] {
        [
            f32::from(cell.x) * self.inv_w,
            f32::from(cell.y) * self.inv_h,
        ]
    }

    /// `to − from`, grid-normalised. The difference is taken in integers
    /// and converted once: the same value as converting both coordinates
    /// and subtracting, since every one of them is exact in `f32`.
    #[inline]
    fn relative(&self, from: Cell, to: Cell) -> [f32; 2] {
        self.scale(difference(from, to))
    }

    /// An integer difference, grid-normalised.
    #[inline]
    fn scale(&self, (dx, dy): (i32, i32)) -> [f32; 2] {
        [dx as f32 * self.inv_w, dy as f32 * self.inv_h]
    }
}

/// `to − from` in integers.
#[inline]
fn difference(from: Cell, to: Cell) -> (i32, i32) {
    (
        i32::from(to.x) - i32::from(from.x),
        i32::from(to.y) - i32::from(from.y),
    )
}

/// The parity of the Manhattan distance, from the coordinate differences:
/// `|dx| + |dy|` and `dx + dy` are odd together.
#[inline]
fn parity((dx, dy): (i32, i32)) -> f32 {
    ((dx + dy) & 1) as f32
}

/// A cursor over an output buffer that checks, once at the end, that the
/// layout filled it exactly.
struct Writer<'a> {
    out: &'a mut [f32],
    at: usize,
}

impl<'a> Writer<'a> {
    fn new(out: &'a mut [f32]) -> Writer<'a> {
        Writer { out, at: 0 }
    }

    #[inline]
    fn push(&mut self, value: f32) {
        self.out[self.at] = value;
        self.at += 1;
    }

    fn zeros(&mut self, count: usize) {
        self.out[self.at..self.at + count].fill(0.0);
        self.at += count;
    }

    fn pair(&mut self, [x, y]: [f32; 2]) {
        self.push(x);
        self.push(y);
    }

    fn finish(self) {
        debug_assert_eq!(self.at, self.out.len(), "layout length mismatch");
    }
}
