//! The sweeps of value iteration and the per-state passes around them,
//! parallel over spider configurations (each a contiguous block of states).
//!
//! Every pass is deterministic whatever the thread count: each state's value
//! is computed by one thread in a fixed order, and only maxima are combined
//! across threads.

use rayon::prelude::*;

use crate::config::ExactConfig;
use crate::error::ExactError;
use crate::flies::{FlyMatrix, block_rows};
use crate::model::{Block, Model, Scratch};
use crate::space::Layer;

/// The index range of a layer.
pub(crate) fn layer_range(model: &Model, layer: &Layer) -> std::ops::Range<usize> {
    let start = layer.offset as usize;
    start..start + (model.space.configs * layer.block) as usize
}

/// Calls `f(scratch, block, s, flies, &mut out[s − layer start])` for every
/// state `s` of `layer` in a block with canonical states (only the live ones
/// if `live` is given), in parallel over blocks; the maximum of the returned
/// values.
pub(crate) fn for_states<T: Send>(
    model: &Model,
    layer: &Layer,
    live: Option<&[bool]>,
    out: &mut [T],
    f: impl Fn(&mut Scratch, &Block, usize, &[u32], &mut T) -> f64 + Sync,
) -> f64 {
    let range = layer_range(model, layer);
    let block = layer.block as usize;
    out.par_chunks_mut(block)
        .enumerate()
        .map_init(
            || model.scratch(),
            |scratch, (config, chunk)| {
                let Some(b) = model.block(config as u64) else {
                    return 0.0f64;
                };
                let first = range.start + config * block;
                let mut worst = 0.0f64;
                model.space.for_each_combination(layer, |j, flies| {
                    let s = first + j as usize;
                    if live.is_none_or(|live| live[s]) {
                        worst = worst.max(f(scratch, &b, s, flies, &mut chunk[j as usize]));
                    }
                });
                worst
            },
        )
        .reduce(|| 0.0, f64::max)
}

/// Which indices hold canonical states of valid placements, and how many.
pub(crate) fn live_states(model: &Model) -> (Vec<bool>, u64) {
    let mut live = vec![false; model.space.total as usize];
    for layer in &model.space.layers {
        let range = layer_range(model, layer);
        let first = range.start;
        for_states(
            model,
            layer,
            None,
            &mut live[range],
            |_, b, s, flies, flag| {
                let layer_first = first + b.config as usize * layer.block as usize;
                *flag = model.is_canonical(b, (s - layer_first) as u64, flies);
                0.0
            },
        );
    }
    let count = live.par_iter().filter(|&&l| l).count() as u64;
    (live, count)
}

/// Every live state's post-decision index under every joint action.
pub(crate) fn post_table(model: &Model, live: &[bool]) -> Vec<u32> {
    let joint = model.joint_actions;
    let mut table = vec![0u32; model.space.total as usize * joint];
    for layer in &model.space.layers {
        let range = layer_range(model, layer);
        let mut rows: Vec<&mut [u32]> = table[range.start * joint..range.end * joint]
            .chunks_mut(joint)
            .collect();
        for_states(
            model,
            layer,
            Some(live),
            &mut rows,
            |scratch, b, _, flies, row| {
                model.load(scratch, &model.pieces(layer, b, flies));
                for (a, slot) in row.iter_mut().enumerate() {
                    model.set_joint(scratch, a);
                    *slot = model.post(scratch).expect("valid actions") as u32;
                }
                0.0
            },
        );
    }
    table
}

/// What a sweep reads besides the values.
pub(crate) struct Tables<'a> {
    pub live: &'a [bool],
    pub post: Option<&'a [u32]>,
    pub matrix: Option<&'a FlyMatrix>,
}

/// The best joint action of live state `s` (flies `flies` in block `b`)
/// given the post-decision values `w`: `(value, joint action, post index)`,
/// ties to the lowest joint action.
#[inline]
pub(crate) fn best_action(
    model: &Model,
    tables: &Tables<'_>,
    w: &[f64],
    scratch: &mut Scratch,
    (layer, b, s, flies): (&Layer, &Block, usize, &[u32]),
) -> (f64, u32, u32) {
    let joint = model.joint_actions;
    let mut best = (f64::INFINITY, 0, 0);
    match tables.post {
        Some(table) => {
            for (a, &p) in table[s * joint..][..joint].iter().enumerate() {
                if w[p as usize] < best.0 {
                    best = (w[p as usize], a as u32, p);
                }
            }
        }
        None => {
            model.load(scratch, &model.pieces(layer, b, flies));
            for a in 0..joint {
                model.set_joint(scratch, a);
                let p = model.post(scratch).expect("valid actions");
                if w[p as usize] < best.0 {
                    best = (w[p as usize], a as u32, p as u32);
                }
            }
        }
    }
    best
}

/// Value iteration on one layer, lower layers already solved: the sweeps
/// done and the last one's largest change. `on_sweep` hears the count and
/// the largest change after every sweep.
pub(crate) fn solve_layer(
    model: &Model,
    layer: &Layer,
    tables: &Tables<'_>,
    v: &mut [f64],
    w: &mut [f64],
    config: &ExactConfig,
    on_sweep: &mut dyn FnMut(u32, f64),
) -> Result<(u32, f64), ExactError> {
    const CHUNK: usize = 4096;
    let range = layer_range(model, layer);
    let live = tables.live;
    let mut sweeps = 0;
    loop {
        // W = expected V after the flies move.
        let v_now: &[f64] = v;
        let ws = &mut w[range.clone()];
        match tables.matrix {
            Some(matrix) => ws.par_chunks_mut(CHUNK).enumerate().for_each(|(c, ws)| {
                for (i, w) in ws.iter_mut().enumerate() {
                    let s = range.start + c * CHUNK + i;
                    if live[s] {
                        *w = matrix.expect(s, v_now);
                    }
                }
            }),
            None => {
                let block = layer.block as usize;
                ws.par_chunks_mut(block)
                    .enumerate()
                    .for_each(|(config, ws)| {
                        let first = range.start + config * block;
                        block_rows(model, live, first, |row, s| {
                            ws[s - first] = row.iter().map(|&(t, p)| p * v_now[t as usize]).sum();
                        });
                    });
            }
        }
        // V = 1 + the best W after the spiders' moves.
        let w_now: &[f64] = w;
        let delta = for_states(
            model,
            layer,
            Some(live),
            &mut v[range.clone()],
            |scratch, b, s, flies, v| {
                let (best, _, _) = best_action(model, tables, w_now, scratch, (layer, b, s, flies));
                let new = 1.0 + best;
                let change = (new - *v).abs();
                *v = new;
                change
            },
        );
        sweeps += 1;
        on_sweep(sweeps, delta);
        if delta < config.tolerance {
            return Ok((sweeps, delta));
        }
        if sweeps >= config.max_sweeps {
            return Err(ExactError::NotConverged {
                sweeps,
                residual: delta,
                tolerance: config.tolerance,
            });
        }
    }
}

/// The greedy joint action and its post-decision index in every live state.
pub(crate) fn greedy_table(model: &Model, tables: &Tables<'_>, w: &[f64]) -> (Vec<u32>, Vec<u32>) {
    let mut both = vec![(0u32, 0u32); model.space.total as usize];
    for layer in &model.space.layers {
        let range = layer_range(model, layer);
        for_states(
            model,
            layer,
            Some(tables.live),
            &mut both[range],
            |scratch, b, s, flies, out| {
                let (_, joint, post) = best_action(model, tables, w, scratch, (layer, b, s, flies));
                *out = (joint, post);
                0.0
            },
        );
    }
    both.into_iter().unzip()
}
