//! The joint state space: every placement of the spiders and the free flies,
//! numbered densely, with the reductions of [`Symmetry`] applied.
//!
//! Index 0 is the terminal state (every fly captured). The other states come
//! in *layers*, one per set of free flies (by count when flies are
//! interchangeable, by identity otherwise), ordered so that a capture always
//! leads to an earlier layer. Within a layer a state is
//! `offset + spider configuration × block + fly combination`:
//!
//! - spider configuration: spider 0's cell as a rank among the orbit minima
//!   of the grid group (all cells without the grid reduction), then spiders
//!   `1..N` as base-`C` digits (`C` cells). Identities are kept;
//! - fly combination: with interchangeable flies the sorted cells
//!   `c₀ ≤ … ≤ c_{k−1}` in the combinatorial number system
//!   `Σ binom(cᵢ + i, i + 1)`, which numbers all `binom(C + k − 1, k)`
//!   multisets; otherwise base-`C` digits in identity order.
//!
//! With the grid reduction, a state is *canonical* when its index is the
//! smallest among all its images that keep spider 0 on an orbit minimum; only
//! canonical states are ever visited, the others are dead slots of the index.

use pursuit_env::{Rules, Scenario};

use crate::config::Symmetry;
use crate::error::ExactError;
use crate::group::Group;

/// The most spiders, and the most flies, the fixed-size buffers hold.
pub(crate) const MAX_PIECES: usize = 8;

/// A placement in cell indices: spiders by identity and the free flies. With
/// identities kept, `slots` says which fly each entry is and the entries are
/// in slot order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Pieces {
    pub spiders: [u32; MAX_PIECES],
    pub n: usize,
    pub flies: [u32; MAX_PIECES],
    pub slots: [u8; MAX_PIECES],
    pub k: usize,
}

impl Pieces {
    pub(crate) fn spiders(&self) -> &[u32] {
        &self.spiders[..self.n]
    }

    pub(crate) fn flies(&self) -> &[u32] {
        &self.flies[..self.k]
    }

    /// The free flies' slots as a bit mask.
    pub(crate) fn mask(&self) -> u16 {
        self.slots[..self.k].iter().fold(0, |m, &s| m | (1 << s))
    }
}

/// The states with one set of free flies.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Layer {
    /// Free flies.
    pub k: usize,
    /// Which flies are free (identities kept), or 0.
    pub mask: u16,
    /// Index of the layer's first state.
    pub offset: u64,
    /// Fly combinations per spider configuration.
    pub block: u64,
}

/// The numbering of the joint states of one scenario under one set of reductions.
#[derive(Clone, Debug)]
pub(crate) struct Space {
    pub rules: Rules,
    pub n: usize,
    pub m: usize,
    pub cells: usize,
    pub group: Group,
    pub symmetry: Symmetry,
    pub layers: Vec<Layer>,
    /// Layer of each fly count (interchangeable flies) or mask (identities kept).
    layer_of: Vec<usize>,
    /// Spider configurations per layer.
    pub configs: u64,
    /// `binom[n · (m + 1) + r]` = `n choose r`, for the multiset numbering.
    binom: Vec<u64>,
    /// Number of indices, the terminal state included.
    pub total: u64,
}

impl Space {
    pub(crate) fn new(
        scenario: &Scenario,
        symmetry: Symmetry,
        max_states: u64,
    ) -> Result<Space, ExactError> {
        let rules = *scenario.rules();
        let (n, m) = (scenario.spiders(), scenario.flies());
        if n > MAX_PIECES || m > MAX_PIECES {
            return Err(ExactError::TooManyPieces {
                spiders: n,
                flies: m,
                max: MAX_PIECES,
            });
        }
        let cells = rules.cells();
        let c = cells as u128;
        let limit = max_states.min(u64::from(u32::MAX));
        // A lower bound (the one-fly layer, divided by the largest group) is
        // checked before building any table that grows with the grid.
        let at_least = c.pow(n as u32) * c / 8;
        if at_least > u128::from(limit) {
            return Err(ExactError::TooManyStates {
                states: u64::try_from(at_least).unwrap_or(u64::MAX),
                limit,
            });
        }
        let group = if symmetry.grid {
            Group::of_grid(&rules)
        } else {
            Group::trivial(&rules)
        };
        let configs = group.domain().len() as u128 * c.pow(n as u32 - 1);
        let binom = binomials(cells + m, m);
        let choose = |a: usize, r: usize| binom[a * (m + 1) + r];
        let mut layers = Vec::new();
        let mut layer_of;
        if symmetry.flies {
            // Layer k − 1 holds the states with k free flies.
            layer_of = (0..=m).map(|k| k.wrapping_sub(1)).collect();
            for k in 1..=m {
                layers.push((k, 0u16, u128::from(choose(cells + k - 1, k))));
            }
        } else {
            layer_of = vec![usize::MAX; 1 << m];
            let mut masks: Vec<u16> = (1..1u16 << m).collect();
            masks.sort_by_key(|mask| (mask.count_ones(), *mask));
            for mask in masks {
                let k = mask.count_ones() as usize;
                layer_of[usize::from(mask)] = layers.len();
                layers.push((k, mask, c.pow(k as u32)));
            }
        }
        let mut offset = 1u128;
        let layers = layers
            .into_iter()
            .map(|(k, mask, block)| {
                let layer = (k, mask, offset, block);
                offset += configs * block;
                layer
            })
            .collect::<Vec<_>>();
        if offset > u128::from(limit) {
            return Err(ExactError::TooManyStates {
                states: u64::try_from(offset).unwrap_or(u64::MAX),
                limit,
            });
        }
        Ok(Space {
            rules,
            n,
            m,
            cells,
            group,
            symmetry,
            layers: layers
                .into_iter()
                .map(|(k, mask, offset, block)| Layer {
                    k,
                    mask,
                    offset: offset as u64,
                    block: block as u64,
                })
                .collect(),
            layer_of,
            configs: configs as u64,
            binom,
            total: offset as u64,
        })
    }

    #[inline]
    fn choose(&self, a: u32, r: usize) -> u64 {
        self.binom[a as usize * (self.m + 1) + r]
    }

    /// The layer holding states whose free flies are `pieces`' flies.
    #[inline]
    pub(crate) fn layer_for(&self, pieces: &Pieces) -> &Layer {
        let key = if self.symmetry.flies {
            pieces.k
        } else {
            usize::from(pieces.mask())
        };
        &self.layers[self.layer_of[key]]
    }

    /// Number of a spider configuration whose spider 0 is an orbit minimum,
    /// after applying element `e`.
    #[inline]
    fn config_index(&self, e: usize, spiders: &[u32]) -> u64 {
        let g = &self.group;
        let mut index = 0u64;
        for &s in spiders[1..].iter().rev() {
            index = index * self.cells as u64 + u64::from(g.cell(e, s));
        }
        u64::from(g.rank(g.cell(e, spiders[0]))) + g.domain().len() as u64 * index
    }

    /// Number of the fly combination `flies` (free flies, in slot order) after
    /// applying element `e`.
    #[inline]
    fn fly_index(&self, e: usize, flies: &[u32]) -> u64 {
        let g = &self.group;
        let mut cells = [0u32; MAX_PIECES];
        for (slot, &f) in cells.iter_mut().zip(flies) {
            *slot = g.cell(e, f);
        }
        let cells = &mut cells[..flies.len()];
        if self.symmetry.flies {
            cells.sort_unstable();
            self.multiset_index(cells)
        } else {
            cells
                .iter()
                .rev()
                .fold(0, |acc, &c| acc * self.cells as u64 + u64::from(c))
        }
    }

    /// The combinatorial number of sorted cells.
    #[inline]
    pub(crate) fn multiset_index(&self, sorted: &[u32]) -> u64 {
        sorted
            .iter()
            .enumerate()
            .map(|(i, &c)| self.choose(c + i as u32, i + 1))
            .sum()
    }

    /// The canonical index of a placement in any frame, and an element that
    /// carries the placement to it.
    #[inline]
    pub(crate) fn canonical(&self, pieces: &Pieces) -> (u64, usize) {
        let anchors = self.group.anchors(pieces.spiders[0]);
        if pieces.k == 0 {
            return (0, usize::from(anchors[0]));
        }
        let layer = self.layer_for(pieces);
        let mut best = (u64::MAX, u64::MAX, 0);
        for &e in anchors {
            let e = usize::from(e);
            let config = self.config_index(e, pieces.spiders());
            if config > best.0 {
                continue;
            }
            let fly = self.fly_index(e, pieces.flies());
            if (config, fly) < (best.0, best.1) {
                best = (config, fly, e);
            }
        }
        (layer.offset + best.0 * layer.block + best.1, best.2)
    }

    /// The spider cells of configuration `config`.
    pub(crate) fn config_cells(&self, config: u64) -> [u32; MAX_PIECES] {
        let domain = self.group.domain();
        let mut cells = [0u32; MAX_PIECES];
        cells[0] = domain[(config % domain.len() as u64) as usize];
        let mut rest = config / domain.len() as u64;
        for cell in &mut cells[1..self.n] {
            *cell = (rest % self.cells as u64) as u32;
            rest /= self.cells as u64;
        }
        cells
    }

    /// Whether spiders may stand on these cells together (distinct cells
    /// under collision rules).
    pub(crate) fn config_valid(&self, spiders: &[u32]) -> bool {
        !self.rules.spider_collisions
            || spiders
                .iter()
                .enumerate()
                .all(|(i, s)| !spiders[..i].contains(s))
    }

    /// How a spider configuration's block of states relates to canonical
    /// states: `None` if no state in it is canonical (or the configuration is
    /// invalid); otherwise the elements other than the identity that fix the
    /// configuration, which decide per state (`Some(empty)`: all canonical).
    pub(crate) fn block_ties(&self, config: u64, spiders: &[u32]) -> Option<Vec<u8>> {
        if !self.config_valid(spiders) {
            return None;
        }
        let mut ties = Vec::new();
        for &e in &self.group.anchors(spiders[0])[1..] {
            match self.config_index(usize::from(e), spiders).cmp(&config) {
                std::cmp::Ordering::Less => return None,
                std::cmp::Ordering::Equal => ties.push(e),
                std::cmp::Ordering::Greater => {}
            }
        }
        Some(ties)
    }

    /// The index of fly combination `flies` in the block of a configuration
    /// whose tie elements are `ties` (see [`Space::block_ties`]): the smallest
    /// over the ties.
    #[inline]
    pub(crate) fn tied_fly_index(&self, ties: &[u8], flies: &[u32]) -> u64 {
        let mut best = self.fly_index(0, flies);
        for &e in ties {
            best = best.min(self.fly_index(usize::from(e), flies));
        }
        best
    }

    /// Calls `visit(j, flies)` for every fly combination `j` of `layer`'s
    /// blocks, in index order (cells in slot order, or sorted).
    pub(crate) fn for_each_combination(&self, layer: &Layer, mut visit: impl FnMut(u64, &[u32])) {
        let k = layer.k;
        let top = self.cells as u32 - 1;
        let mut cells = [0u32; MAX_PIECES];
        for j in 0..layer.block {
            visit(j, &cells[..k]);
            // Next combination: odometer (identities) or colex successor (multisets).
            for i in 0..k {
                let can_grow = if self.symmetry.flies && i + 1 < k {
                    cells[i] < cells[i + 1]
                } else {
                    cells[i] < top
                };
                if can_grow {
                    cells[i] += 1;
                    break;
                }
                cells[i] = 0;
            }
        }
    }

    /// The free flies' slots of a layer's states: the mask's bits, or `0..k`.
    pub(crate) fn layer_slots(&self, layer: &Layer) -> [u8; MAX_PIECES] {
        let mut slots = [0u8; MAX_PIECES];
        if self.symmetry.flies {
            for (i, s) in slots.iter_mut().enumerate() {
                *s = i as u8;
            }
        } else {
            let bits = (0..self.m as u8).filter(|&b| layer.mask & (1 << b) != 0);
            for (s, b) in slots.iter_mut().zip(bits) {
                *s = b;
            }
        }
        slots
    }

    /// The placement stored at `index` (not the terminal state), in the canonical frame.
    #[cfg(test)]
    pub(crate) fn decode(&self, index: u64) -> Pieces {
        let layer = self
            .layers
            .iter()
            .rev()
            .find(|l| l.offset <= index)
            .expect("index 0 is not decoded");
        let local = index - layer.offset;
        let (config, mut combination) = (local / layer.block, local % layer.block);
        let mut pieces = Pieces {
            spiders: self.config_cells(config),
            n: self.n,
            slots: self.layer_slots(layer),
            k: layer.k,
            ..Pieces::default()
        };
        if self.symmetry.flies {
            for i in (0..layer.k).rev() {
                // The largest d with binom(d, i + 1) ≤ combination.
                let mut d = i as u32;
                while self.choose(d + 1, i + 1) <= combination {
                    d += 1;
                }
                combination -= self.choose(d, i + 1);
                pieces.flies[i] = d - i as u32;
            }
        } else {
            for f in &mut pieces.flies[..layer.k] {
                *f = (combination % self.cells as u64) as u32;
                combination /= self.cells as u64;
            }
        }
        pieces
    }

    /// The placement moved by element `e`, in a form that compares equal
    /// exactly when two placements are the same state (flies sorted when
    /// interchangeable).
    pub(crate) fn transformed(&self, e: usize, pieces: &Pieces) -> Pieces {
        let mut image = *pieces;
        for s in &mut image.spiders[..image.n] {
            *s = self.group.cell(e, *s);
        }
        for f in &mut image.flies[..image.k] {
            *f = self.group.cell(e, *f);
        }
        if self.symmetry.flies {
            image.flies[..image.k].sort_unstable();
            image.slots = [0; MAX_PIECES];
        }
        image
    }

    /// Spider and fly cells as indices (flies: the free ones, with their slots).
    pub(crate) fn pieces_of(&self, state: &pursuit_env::State) -> Pieces {
        let mut pieces = Pieces {
            n: state.spiders.len(),
            ..Pieces::default()
        };
        for (slot, s) in pieces.spiders.iter_mut().zip(&state.spiders) {
            *slot = s.index(&self.rules) as u32;
        }
        for (j, fly) in state.flies.iter().enumerate() {
            if state.active[j] {
                pieces.flies[pieces.k] = fly.index(&self.rules) as u32;
                pieces.slots[pieces.k] = j as u8;
                pieces.k += 1;
            }
        }
        pieces
    }
}

/// `n choose r` for `n < rows`, `r ≤ max_r`, saturating (only sizes that
/// passed the state limit are ever looked up).
fn binomials(rows: usize, max_r: usize) -> Vec<u64> {
    let width = max_r + 1;
    let mut table = vec![0u64; (rows + 1) * width];
    for n in 0..=rows {
        table[n * width] = 1;
        for r in 1..=max_r.min(n) {
            table[n * width + r] =
                table[(n - 1) * width + r - 1].saturating_add(table[(n - 1) * width + r]);
        }
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_env::Preset;

    fn space(w: u16, n: usize, m: usize, symmetry: Symmetry) -> Space {
        let rules = Rules {
            width: w,
            height: w,
            ..Preset::Paper.rules()
        };
        Space::new(&Scenario::new(rules, n, m).unwrap(), symmetry, u64::MAX).unwrap()
    }

    #[test]
    fn combinations_are_visited_in_index_order_and_decode_back() {
        for symmetry in [Symmetry::ALL, Symmetry::NONE, Symmetry::FLIES] {
            let space = space(4, 2, 3, symmetry);
            for layer in &space.layers {
                let slots = space.layer_slots(layer);
                let config = 3;
                space.for_each_combination(layer, |j, flies| {
                    let index = layer.offset + config * layer.block + j;
                    let pieces = space.decode(index);
                    assert_eq!(pieces.flies(), flies, "{symmetry:?} {index}");
                    assert_eq!(pieces.slots[..layer.k], slots[..layer.k]);
                    if symmetry.flies {
                        assert_eq!(space.multiset_index(flies), j);
                    }
                });
            }
        }
    }

    #[test]
    fn canonical_indices_are_fixed_points() {
        let space = space(5, 2, 2, Symmetry::ALL);
        let mut canonical = 0;
        for index in 1..space.total {
            let pieces = space.decode(index);
            if !space.config_valid(pieces.spiders()) {
                continue;
            }
            let (image, e) = space.canonical(&pieces);
            // Canonical again from any image of the placement.
            for f in 0..space.group.len() {
                let mut moved = pieces;
                for s in &mut moved.spiders[..moved.n] {
                    *s = space.group.cell(f, *s);
                }
                for c in &mut moved.flies[..moved.k] {
                    *c = space.group.cell(f, *c);
                }
                assert_eq!(space.canonical(&moved).0, image);
            }
            if image == index {
                canonical += 1;
                assert_eq!(e, 0);
            }
        }
        // 25·24 ordered spider pairs × (25 + 325) fly multisets, divided by
        // about 8: orbits are counted exactly by Burnside's lemma.
        let full = 25 * 24 * (25 + 325);
        assert!(canonical * 8 >= full && canonical * 7 < full, "{canonical}");
    }
}
