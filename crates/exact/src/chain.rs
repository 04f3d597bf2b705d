//! The Markov chain of a fixed policy and its exact expected episode length,
//! with or without a step limit.
//!
//! A policy's action table fixes every state's post-decision placement
//! (`post[s]`, 0 when the spiders' moves capture every fly); the fly phase
//! ([`FlyMatrix`]) does the rest, so `V(s) = 1 + (F V)(post[s])`.
//!
//! - Finite horizon `H`: `V_h = 1 + F V_{h−1}` from `V_0 = 0`; `V_H` is the
//!   expected length of the episode truncated at `H`. The probability of
//!   truncation, `Q_h = F Q_{h−1}` from `Q_0 = 1`, comes with it and bounds
//!   what the remaining sweeps can add: `V_H ≤ V_h + (H − h)·Q_h`. Sweeps stop
//!   as soon as that bound is below the tolerance everywhere (at once for good
//!   policies, never for a policy caught in the parity trap).
//! - Infinite horizon: first the states that may never finish are found by
//!   graph search (those that cannot reach the terminal state, then those that
//!   can reach one of them); their expected time is infinite. On the others,
//!   Gauss–Seidel sweeps converge to the tolerance.

use rayon::prelude::*;

use crate::config::{ExactConfig, Horizon};
use crate::error::ExactError;
use crate::flies::FlyMatrix;

/// What an evaluation computed, before it is averaged over resets.
pub(crate) struct ChainValues {
    /// Expected steps (infinite where the policy may never finish).
    pub v: Vec<f64>,
    /// Finite horizon: the probability of truncation (after the sweeps done).
    /// Infinite horizon: 1 where the policy may never finish, else 0.
    pub q: Vec<f64>,
    /// Finite horizon: how many steps the sweeps stopped short of the horizon.
    pub steps_left: u32,
    pub sweeps: u32,
    pub residual: f64,
}

/// A policy's chain: its post-decision table and the fly phase.
pub(crate) struct Chain<'a> {
    pub flies: &'a FlyMatrix,
    pub post: &'a [u32],
    pub live: &'a [bool],
}

impl Chain<'_> {
    /// The successors of `s` under the policy (none if its move captures every fly).
    #[inline]
    fn row(&self, s: usize) -> &[u32] {
        match self.post[s] {
            0 => &[],
            p => self.flies.row(p as usize).0,
        }
    }

    #[inline]
    fn expect(&self, s: usize, v: &[f64]) -> f64 {
        match self.post[s] {
            0 => 0.0,
            p => self.flies.expect(p as usize, v),
        }
    }

    pub(crate) fn evaluate(
        &self,
        horizon: Horizon,
        config: &ExactConfig,
    ) -> Result<ChainValues, ExactError> {
        match horizon {
            Horizon::Steps(h) => Ok(self.finite(h, config.tolerance)),
            Horizon::Infinite => self.infinite(config),
        }
    }

    fn finite(&self, horizon: u32, tolerance: f64) -> ChainValues {
        let live = self.live;
        let mut v = vec![0.0; live.len()];
        let mut q: Vec<f64> = live.iter().map(|&l| f64::from(u8::from(l))).collect();
        let mut v_next = v.clone();
        let mut q_next = q.clone();
        const CHUNK: usize = 4096;
        let mut sweeps = 0;
        while sweeps < horizon {
            let worst = v_next
                .par_chunks_mut(CHUNK)
                .zip(q_next.par_chunks_mut(CHUNK))
                .enumerate()
                .map(|(c, (vs, qs))| {
                    let mut worst = 0.0f64;
                    for (i, (vn, qn)) in vs.iter_mut().zip(qs.iter_mut()).enumerate() {
                        let s = c * CHUNK + i;
                        if live[s] {
                            *vn = 1.0 + self.expect(s, &v);
                            *qn = self.expect(s, &q);
                            worst = worst.max(*qn);
                        }
                    }
                    worst
                })
                .reduce(|| 0.0, f64::max);
            std::mem::swap(&mut v, &mut v_next);
            std::mem::swap(&mut q, &mut q_next);
            sweeps += 1;
            if f64::from(horizon - sweeps) * worst < tolerance {
                break;
            }
        }
        ChainValues {
            v,
            q,
            steps_left: horizon - sweeps,
            sweeps,
            residual: 0.0,
        }
    }

    fn infinite(&self, config: &ExactConfig) -> Result<ChainValues, ExactError> {
        let live = self.live;
        let total = live.len();
        // States that can reach the terminal state (index 0).
        let mut finishes = vec![false; total];
        finishes[0] = true;
        self.close(&mut finishes, |s, flags| {
            self.post[s] == 0 || self.row(s).iter().any(|&t| flags[t as usize])
        });
        // States that can reach one that cannot finish: infinite expected time.
        let mut endless: Vec<bool> = (0..total).map(|s| live[s] && !finishes[s]).collect();
        self.close(&mut endless, |s, flags| {
            self.row(s).iter().any(|&t| flags[t as usize])
        });

        let mut v = vec![0.0; total];
        let mut sweeps = 0;
        loop {
            let mut delta = 0.0f64;
            for s in 0..total {
                if live[s] && !endless[s] {
                    let new = 1.0 + self.expect(s, &v);
                    delta = delta.max(new - v[s]);
                    v[s] = new;
                }
            }
            sweeps += 1;
            if delta < config.tolerance {
                break;
            }
            if sweeps >= config.max_sweeps {
                return Err(ExactError::NotConverged {
                    sweeps,
                    residual: delta,
                    tolerance: config.tolerance,
                });
            }
        }
        // The Bellman residual of the final values, which bounds their error.
        let residual = (0..total)
            .filter(|&s| live[s] && !endless[s])
            .map(|s| 1.0 + self.expect(s, &v) - v[s])
            .fold(0.0, f64::max);
        for s in 0..total {
            if endless[s] {
                v[s] = f64::INFINITY;
            }
        }
        Ok(ChainValues {
            v,
            q: endless.iter().map(|&e| f64::from(u8::from(e))).collect(),
            steps_left: 0,
            sweeps,
            residual,
        })
    }

    /// Sets `flags[s]` for every live state `s` that satisfies `rule`, until
    /// nothing changes (a monotone fixed point).
    fn close(&self, flags: &mut [bool], rule: impl Fn(usize, &[bool]) -> bool) {
        let mut changed = true;
        while changed {
            changed = false;
            for s in 0..self.live.len() {
                if self.live[s] && !flags[s] && rule(s, flags) {
                    flags[s] = true;
                    changed = true;
                }
            }
        }
    }
}
