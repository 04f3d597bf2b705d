//! The reset distribution of SPEC section 1, enumerated: every placement of
//! the `N + M` pieces on pairwise distinct start cells, equally likely.
//!
//! Start cells are those a reset may use (`x, y < side − reset_margin`), so
//! ma-gym's off-by-one is honoured even though it breaks the grid symmetry of
//! the distribution: each placement is enumerated in the real frame and only
//! then mapped to its stored state. With interchangeable flies, fly placements
//! are enumerated as sets (each stands for `M!` equally likely orderings).

use rayon::prelude::*;

use crate::space::{Pieces, Space};

impl Space {
    /// The mean of `f(state index)` over the reset distribution, component by
    /// component, and the number of placements enumerated. Deterministic: the
    /// partial sums are added in a fixed order whatever the thread count.
    pub(crate) fn reset_mean<const K: usize>(
        &self,
        f: impl Fn(u64) -> [f64; K] + Sync,
    ) -> ([f64; K], u64) {
        let w = self.rules.width - self.rules.reset_margin;
        let h = self.rules.height - self.rules.reset_margin;
        let starts: Vec<u32> = (0..h)
            .flat_map(|y| {
                (0..w).map(move |x| u32::from(y) * u32::from(self.rules.width) + u32::from(x))
            })
            .collect();
        let partial: Vec<([f64; K], u64)> = starts
            .par_iter()
            .map(|&first| {
                let mut sum = [0.0; K];
                let mut count = 0u64;
                let mut pieces = Pieces {
                    n: self.n,
                    k: self.m,
                    ..Pieces::default()
                };
                for (j, slot) in pieces.slots[..self.m].iter_mut().enumerate() {
                    *slot = j as u8;
                }
                pieces.spiders[0] = first;
                let mut used = vec![first];
                self.place(&starts, &mut pieces, 1, &mut used, &mut |pieces| {
                    let values = f(self.canonical(pieces).0);
                    for (s, v) in sum.iter_mut().zip(values) {
                        *s += v;
                    }
                    count += 1;
                });
                (sum, count)
            })
            .collect();
        let mut sum = [0.0; K];
        let mut count = 0;
        for (s, c) in partial {
            for (a, b) in sum.iter_mut().zip(s) {
                *a += b;
            }
            count += c;
        }
        (sum.map(|s| s / count as f64), count)
    }

    /// Places piece `next` (spiders first, then flies) on every free start
    /// cell, recursively; flies in increasing cell order when interchangeable.
    fn place(
        &self,
        starts: &[u32],
        pieces: &mut Pieces,
        next: usize,
        used: &mut Vec<u32>,
        visit: &mut dyn FnMut(&Pieces),
    ) {
        if next == self.n + self.m {
            visit(pieces);
            return;
        }
        let fly = next.checked_sub(self.n);
        for &cell in starts {
            if used.contains(&cell) {
                continue;
            }
            match fly {
                None => pieces.spiders[next] = cell,
                Some(j) => {
                    if self.symmetry.flies && j > 0 && cell < pieces.flies[j - 1] {
                        continue;
                    }
                    pieces.flies[j] = cell;
                }
            }
            used.push(cell);
            self.place(starts, pieces, next + 1, used, visit);
            used.pop();
        }
    }
}
