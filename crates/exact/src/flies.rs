//! The fly phase as a sparse matrix: for every stored placement (taken as the
//! placement right after the spiders' moves), its distinct successors and
//! their probabilities, in compressed rows.
//!
//! The fly phase does not depend on any choice, so one matrix serves value
//! iteration and the evaluation of every policy; a sweep becomes a sparse
//! matrix–vector product over rows that stay within one spider
//! configuration's block (spiders do not move while flies do), which keeps
//! the look-ups close together in memory.

use rayon::prelude::*;

use crate::model::Model;
use crate::sweep::layer_range;

/// Successors of every live state under the fly phase.
pub(crate) struct FlyMatrix {
    start: Vec<u64>,
    to: Vec<u32>,
    p: Vec<f64>,
}

impl FlyMatrix {
    /// An upper bound on the bytes of the matrix of `model` (every joint fly
    /// outcome distinct).
    pub(crate) fn bytes_bound(model: &Model) -> u64 {
        let moves: u64 = if model.space.rules.fly_moves == pursuit_env::FlyMoves::UniformFive {
            5
        } else {
            4
        };
        let space = &model.space;
        let rows = space.total * 8;
        let entries: u64 = space
            .layers
            .iter()
            .map(|l| space.configs * l.block * moves.pow(l.k as u32) * 12)
            .sum();
        rows + entries
    }

    /// Bytes held.
    pub(crate) fn bytes(&self) -> u64 {
        (self.start.len() * 8 + self.to.len() * 4 + self.p.len() * 8) as u64
    }

    /// Builds the matrix over the live states: rows are counted first, then
    /// filled in place, so the peak is the matrix itself.
    pub(crate) fn new(model: &Model, live: &[bool]) -> FlyMatrix {
        let total = model.space.total as usize;
        let mut lengths = vec![0u32; total];
        model_rows(model, live, &mut lengths, |row, _, len| {
            *len = row.len() as u32
        });
        let mut start = Vec::with_capacity(total + 1);
        start.push(0u64);
        for &len in &lengths {
            start.push(start.last().expect("not empty") + u64::from(len));
        }
        drop(lengths);
        let entries = *start.last().expect("not empty") as usize;
        let mut to = vec![0u32; entries];
        let mut p = vec![0.0f64; entries];
        // Hand every layer block its own part of the entry arrays.
        let mut parts: Vec<(usize, &mut [u32], &mut [f64])> = Vec::new();
        let (mut to_rest, mut p_rest) = (&mut to[..], &mut p[..]);
        let mut at = 0usize;
        for layer in &model.space.layers {
            let range = layer_range(model, layer);
            for config in 0..model.space.configs as usize {
                let first = range.start + config * layer.block as usize;
                let end = start[first + layer.block as usize] as usize;
                let (t, tr) = std::mem::take(&mut to_rest).split_at_mut(end - at);
                let (q, qr) = std::mem::take(&mut p_rest).split_at_mut(end - at);
                parts.push((first, t, q));
                (to_rest, p_rest, at) = (tr, qr, end);
            }
        }
        parts.into_par_iter().for_each(|(first, to, p)| {
            let base = start[first] as usize;
            block_rows(model, live, first, |row, s| {
                let at = start[s] as usize - base;
                for (k, &(t, q)) in row.iter().enumerate() {
                    to[at + k] = t as u32;
                    p[at + k] = q;
                }
            });
        });
        FlyMatrix { start, to, p }
    }

    /// The successors of state `s` and their probabilities.
    #[inline]
    pub(crate) fn row(&self, s: usize) -> (&[u32], &[f64]) {
        let (a, b) = (self.start[s] as usize, self.start[s + 1] as usize);
        (&self.to[a..b], &self.p[a..b])
    }

    /// The expected value of `v` after the fly phase from `s`.
    #[inline]
    pub(crate) fn expect(&self, s: usize, v: &[f64]) -> f64 {
        let (to, p) = self.row(s);
        to.iter().zip(p).map(|(&t, &p)| p * v[t as usize]).sum()
    }
}

/// Calls `visit(row, s, slot)` for every live state `s` with its merged
/// successor row, `slot` being `out[s]`; blocks run in parallel.
fn model_rows<T: Send>(
    model: &Model,
    live: &[bool],
    out: &mut [T],
    visit: impl Fn(&[(u64, f64)], usize, &mut T) + Sync,
) {
    for layer in &model.space.layers {
        let range = layer_range(model, layer);
        out[range.clone()]
            .par_chunks_mut(layer.block as usize)
            .enumerate()
            .for_each(|(config, slots)| {
                let first = range.start + config * layer.block as usize;
                block_rows(model, live, first, |row, s| {
                    visit(row, s, &mut slots[s - first])
                });
            });
    }
}

/// Calls `visit(row, s)` for every live state `s` of the block starting at
/// index `first`, with its successors merged by index and in index order.
pub(crate) fn block_rows(
    model: &Model,
    live: &[bool],
    first: usize,
    mut visit: impl FnMut(&[(u64, f64)], usize),
) {
    let space = &model.space;
    let layer = space
        .layers
        .iter()
        .rev()
        .find(|l| l.offset as usize <= first)
        .expect("a block lies in a layer");
    let config = (first as u64 - layer.offset) / layer.block;
    let Some(block) = model.block(config) else {
        return;
    };
    let slots = space.layer_slots(layer);
    let mut outcomes = Vec::new();
    let mut merged = Vec::new();
    space.for_each_combination(layer, |j, flies| {
        let s = first + j as usize;
        if !live[s] {
            return;
        }
        outcomes.clear();
        model.fly_successors(&block, flies, &slots[..layer.k], &mut outcomes);
        outcomes.sort_unstable_by_key(|o| o.0);
        merged.clear();
        for &(t, q) in &outcomes {
            match merged.last_mut() {
                Some((last, p)) if *last == t => *p += q,
                _ => merged.push((t, q)),
            }
        }
        visit(&merged, s);
    });
}
