//! The shortest-augmenting-path algorithm itself, on a problem with no more rows than columns.

use std::hint::select_unpredictable;
use std::ops::{Add, AddAssign, Sub, SubAssign};

use crate::Cost;

/// Marks a row or column that is not matched yet.
pub(crate) const FREE: usize = usize::MAX;

/// Per-row state.
#[derive(Debug, Clone, Copy)]
struct Row<W> {
    /// Dual potential.
    potential: W,
    /// Column held, or [`FREE`].
    col: usize,
}

/// Per-column state, kept together because the inner loop reads all of it.
#[derive(Debug, Clone, Copy)]
struct Column<W> {
    /// Dual potential.
    potential: W,
    /// Length, in reduced costs, of the shortest path found so far from the new row to here.
    dist: W,
    /// Row that gave `dist`, to walk the augmenting path back.
    way: usize,
    /// Row holding this column, or [`FREE`].
    row: usize,
}

/// Potentials and matching of the Hungarian algorithm, reused from one problem to the next.
#[derive(Debug, Clone)]
pub(crate) struct Search<W> {
    rows: Vec<Row<W>>,
    cols: Vec<Column<W>>,
    /// Column indices: those not scanned yet in the current phase first, then the scanned ones
    /// in reverse order of scanning.
    order: Vec<usize>,
}

impl<W> Search<W> {
    pub(crate) const fn new() -> Self {
        Self {
            rows: Vec::new(),
            cols: Vec::new(),
            order: Vec::new(),
        }
    }

    /// After [`Search::run`], the row holding each column, or [`FREE`].
    #[cfg(test)]
    pub(crate) fn col_rows(&self) -> impl Iterator<Item = usize> + '_ {
        self.cols.iter().map(|col| col.row)
    }

    /// After [`Search::run`], the column each row holds: every row holds
    /// one, since the problem has no more rows than columns.
    pub(crate) fn row_cols(&self) -> impl Iterator<Item = usize> + '_ {
        self.rows.iter().map(|row| row.col)
    }
}

impl<W> Search<W>
where
    W: Copy + PartialOrd + Add<Output = W> + Sub<Output = W> + AddAssign + SubAssign,
{
    /// Solves the `n × m` problem, `n <= m`, whose entry `(i, j)` is `entry(i, j)`.
    ///
    /// Taking the entries as a function lets a tall matrix be solved through its transpose
    /// without a copy, each layout compiled on its own; the scan visits columns in an arbitrary
    /// order anyway, so a strided row costs it little.
    ///
    /// Rows join the matching one at a time. Each join is a Dijkstra search over reduced costs
    /// from the new row to the nearest free column, along which the matching is then flipped;
    /// the potentials are moved so that every reduced cost stays non-negative, which is what
    /// lets Dijkstra work and makes each join O(nm), the whole run O(n²m). The first rows whose
    /// cheapest columns all differ are matched in a single pass instead, which leaves the state
    /// their joins would ([`Search::take_row_minima`]).
    pub(crate) fn run<C: Cost<Wide = W>>(
        &mut self,
        n: usize,
        m: usize,
        entry: impl Fn(usize, usize) -> C + Copy,
    ) {
        self.reset::<C>(n, m);
        let matched = self.take_row_minima(n, m, entry);
        for row in matched..n {
            self.join(row, m, entry);
        }
    }

    /// Every row and column free, every potential zero.
    fn reset<C: Cost<Wide = W>>(&mut self, n: usize, m: usize) {
        debug_assert!(n <= m);
        self.rows.clear();
        self.rows.resize(
            n,
            Row {
                potential: C::ZERO,
                col: FREE,
            },
        );
        let col = Column {
            potential: C::ZERO,
            dist: C::ZERO,
            way: FREE,
            row: FREE,
        };
        self.cols.clear();
        self.cols.resize(m, col);
    }

    /// The shortcut for the common easy case: matches rows `0, 1, …` with their cheapest columns
    /// (the lowest index on ties) for as long as those columns are all different, and returns
    /// how many rows it matched (`n` when every row's cheapest column differs).
    ///
    /// That leaves the search exactly as the joins of those rows would, tie for tie, so the
    /// joins go on from the first row it stopped at. By induction over the joins: while every
    /// earlier row holds its own cheapest column, every column potential is still zero, so row
    /// `r`'s first scan measures its plain costs in column order and stops at the first minimum
    /// it meets, which is `r`'s cheapest column; when that column is free the join ends there,
    /// matches it, and raises only `r`'s potential, by that cost. The shortcut therefore changes
    /// no result, only the time: one pass over a row instead of a Dijkstra search.
    fn take_row_minima<C: Cost<Wide = W>>(
        &mut self,
        n: usize,
        m: usize,
        entry: impl Fn(usize, usize) -> C,
    ) -> usize {
        for row in 0..n {
            let mut best = 0;
            let mut best_cost = entry(row, 0);
            for col in 1..m {
                let cost = entry(row, col);
                // Strictly smaller, so that ties stay with the lowest index; entries are never NaN.
                if cost < best_cost {
                    best = col;
                    best_cost = cost;
                }
            }
            if self.cols[best].row != FREE {
                return row;
            }
            self.cols[best].row = row;
            self.rows[row] = Row {
                potential: best_cost.widen(),
                col: best,
            };
        }
        n
    }

    /// Adds `new_row` to the matching along a shortest augmenting path.
    fn join<C: Cost<Wide = W>>(
        &mut self,
        new_row: usize,
        m: usize,
        entry: impl Fn(usize, usize) -> C + Copy,
    ) {
        self.order.clear();
        self.order.extend(0..m);
        // Distances are measured with the potentials of the phase's start; they are moved only
        // once the sink is found, which saves a pass over all columns at every step.
        let mut unscanned = m;
        let mut row = new_row;
        let mut row_dist = C::ZERO;
        // The first scan reaches every column and sets its distance, so no column's distance
        // needs clearing beforehand.
        let mut at = self.scan::<C, true>(row, row_dist, |col| entry(row, col), unscanned);
        loop {
            // Scanned columns move behind the unscanned ones, so that each scan only reads
            // columns whose distance can still change.
            unscanned -= 1;
            self.order.swap(at, unscanned);
            let col = &self.cols[self.order[unscanned]];
            row_dist = col.dist;
            if col.row == FREE {
                break;
            }
            row = col.row;
            at = self.scan::<C, false>(row, row_dist, |col| entry(row, col), unscanned);
        }
        self.update_potentials(new_row, row_dist, unscanned);
        self.augment(new_row, self.order[unscanned]);
    }

    /// Relaxes the first `unscanned` columns of `order` through `row`, at distance `row_dist`,
    /// and returns the position in `order` of the nearest one: the first found among ties,
    /// except that a free column beats a held one, since it ends the search at once. The
    /// `FIRST` scan of a join, which reaches every column, sets each distance instead of
    /// comparing it with one left from the join before (every distance it finds is below
    /// [`Cost::UNREACHED`], so it sets what the comparison would).
    #[inline]
    fn scan<C: Cost<Wide = W>, const FIRST: bool>(
        &mut self,
        row: usize,
        row_dist: W,
        cost: impl Fn(usize) -> C,
        unscanned: usize,
    ) -> usize {
        let base = row_dist - self.rows[row].potential;
        let mut nearest = C::UNREACHED;
        let mut nearest_free = false;
        let mut next = unscanned;
        // Both comparisons pick values instead of branching: on costs that
        // are as good as random, their outcomes would be mispredicted.
        for (at, &j) in self.order[..unscanned].iter().enumerate() {
            let col = &mut self.cols[j];
            let dist = base + cost(j).widen() - col.potential;
            let closer = FIRST || dist < col.dist;
            col.dist = select_unpredictable(closer, dist, col.dist);
            col.way = select_unpredictable(closer, row, col.way);
            let free = col.row == FREE;
            let nearer = (col.dist < nearest) | ((col.dist == nearest) & free & !nearest_free);
            nearest = select_unpredictable(nearer, col.dist, nearest);
            nearest_free = select_unpredictable(nearer, free, nearest_free);
            next = select_unpredictable(nearer, at, next);
        }
        debug_assert!(next < unscanned, "a free column is always reachable");
        next
    }

    /// Moves the potentials so that every reduced cost stays non-negative and those on the
    /// shortest-path tree, hence on the augmenting path, become zero; `order[sink_at]` is the
    /// sink and `order[sink_at + 1..]` the other scanned columns.
    fn update_potentials(&mut self, new_row: usize, sink_dist: W, sink_at: usize) {
        self.rows[new_row].potential += sink_dist;
        for &j in &self.order[sink_at + 1..] {
            let col = &mut self.cols[j];
            let shift = sink_dist - col.dist;
            col.potential -= shift;
            self.rows[col.row].potential += shift;
        }
    }

    /// Flips the matching along the path from `sink` back to `new_row`.
    fn augment(&mut self, new_row: usize, sink: usize) {
        let mut col = sink;
        loop {
            let row = self.cols[col].way;
            self.cols[col].row = row;
            let previous = std::mem::replace(&mut self.rows[row].col, col);
            if row == new_row {
                break;
            }
            col = previous;
        }
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    /// The matching of the joins alone, without the shortcut.
    fn joins_only(n: usize, m: usize, costs: &[i32]) -> Vec<usize> {
        let mut search = Search::<i64>::new();
        search.reset::<i32>(n, m);
        for row in 0..n {
            search.join(row, m, |r, c| costs[r * m + c]);
        }
        search.col_rows().collect()
    }

    fn with_shortcut(n: usize, m: usize, costs: &[i32]) -> Vec<usize> {
        let mut search = Search::<i64>::new();
        search.run(n, m, |r, c| costs[r * m + c]);
        search.col_rows().collect()
    }

    /// Problems with `n <= m` and costs from a small range, so that ties, and row minima in
    /// the same column, are frequent.
    fn problems() -> impl Strategy<Value = (usize, usize, Vec<i32>)> {
        (1_usize..=5, 0_usize..=6).prop_flat_map(|(n, extra)| {
            let m = n + extra;
            (Just(n), Just(m), prop::collection::vec(0_i32..4, n * m))
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4096))]

        /// The shortcut is an optimisation only: it picks the very matching the joins pick,
        /// ties included, whether it matches every row, some, or none.
        #[test]
        fn the_row_minima_shortcut_changes_no_matching((n, m, costs) in problems()) {
            prop_assert_eq!(with_shortcut(n, m, &costs), joins_only(n, m, &costs));
        }

        /// A join sets every distance in its first scan instead of clearing them first, so
        /// nothing a search leaves behind may reach the next one: a reused search matches as
        /// a fresh one does.
        #[test]
        fn a_reused_search_matches_as_a_fresh_one(
            (n1, m1, first) in problems(),
            (n2, m2, second) in problems(),
        ) {
            let mut reused = Search::<i64>::new();
            reused.run(n1, m1, |r, c| first[r * m1 + c]);
            reused.run(n2, m2, |r, c| second[r * m2 + c]);
            let reused: Vec<usize> = reused.col_rows().collect();
            prop_assert_eq!(reused, with_shortcut(n2, m2, &second));
        }
    }

    #[test]
    fn the_shortcut_hands_over_to_the_joins_at_a_shared_minimum() {
        // Both rows' cheapest column is 0: the joins must decide, and row 1 ends in column 1.
        let costs = [0, 5, 9, 0, 1, 9];
        assert_eq!(with_shortcut(2, 3, &costs), [0, 1, FREE]);
        assert_eq!(joins_only(2, 3, &costs), [0, 1, FREE]);
    }
}
