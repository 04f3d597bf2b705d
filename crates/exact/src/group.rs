//! The symmetries of the grid: the transformations that map the grid onto
//! itself, acting on cells and on actions.
//!
//! A rectangular grid has four (identity, the two mirror images, the half
//! turn); a square one has eight (those, the quarter turns and the two
//! diagonal mirrors). Every rule preset treats all directions alike, so each
//! of them maps the dynamics onto themselves: a state and its image have the
//! same optimal value, and an optimal action maps to an optimal action.

use pursuit_env::{Action, Rules};

/// One transformation `(x, y) ↦ (a·x + b·y + tx, c·x + d·y + ty)`.
#[derive(Clone, Copy, Debug)]
struct Linear {
    a: i32,
    b: i32,
    c: i32,
    d: i32,
}

/// A group of grid transformations (element 0 is the identity), with the
/// tables the state space needs: how each element moves every cell, how it
/// turns every action, and, per cell, the elements that bring it to the
/// smallest cell of its orbit (its *anchor* elements).
#[derive(Clone, Debug)]
pub(crate) struct Group {
    cells: usize,
    /// `map[e · cells + c]`: where element `e` sends cell `c`.
    map: Vec<u32>,
    /// `actions[e][a]`: the action that element `e` turns action `a` into.
    actions: Vec<[Action; 5]>,
    inverse: Vec<usize>,
    /// Per cell, the elements sending it to the smallest cell of its orbit.
    anchors: Vec<Vec<u8>>,
    /// Per cell, its rank among the orbit minima (`u32::MAX` for other cells).
    rank: Vec<u32>,
    /// The orbit minima (the *domain*), in increasing order.
    domain: Vec<u32>,
}

impl Group {
    /// The identity alone: no grid reduction.
    pub(crate) fn trivial(rules: &Rules) -> Group {
        Group::build(rules, &[IDENTITY])
    }

    /// Every symmetry of the grid of `rules` (four, or eight if it is square).
    pub(crate) fn of_grid(rules: &Rules) -> Group {
        let mut elements = vec![
            IDENTITY,
            Linear {
                a: -1,
                b: 0,
                c: 0,
                d: 1,
            },
            Linear {
                a: 1,
                b: 0,
                c: 0,
                d: -1,
            },
            Linear {
                a: -1,
                b: 0,
                c: 0,
                d: -1,
            },
        ];
        if rules.width == rules.height {
            for (b, c) in [(1, 1), (-1, 1), (1, -1), (-1, -1)] {
                elements.push(Linear { a: 0, b, c, d: 0 });
            }
        }
        Group::build(rules, &elements)
    }

    fn build(rules: &Rules, elements: &[Linear]) -> Group {
        let (w, h) = (i32::from(rules.width), i32::from(rules.height));
        let cells = rules.cells();
        let mut map = Vec::with_capacity(elements.len() * cells);
        for m in elements {
            // The offset that puts the image back on the grid.
            let tx = -(m.a.min(0) * (w - 1) + m.b.min(0) * (h - 1));
            let ty = -(m.c.min(0) * (w - 1) + m.d.min(0) * (h - 1));
            for cell in 0..cells as i32 {
                let (x, y) = (cell % w, cell / w);
                let (nx, ny) = (m.a * x + m.b * y + tx, m.c * x + m.d * y + ty);
                debug_assert!((0..w).contains(&nx) && (0..h).contains(&ny));
                map.push((ny * w + nx) as u32);
            }
        }
        let actions = elements.iter().map(turn_actions).collect();
        let inverse = (0..elements.len())
            .map(|e| {
                (0..elements.len())
                    .find(|&f| {
                        (0..cells).all(|c| map[f * cells + map[e * cells + c] as usize] == c as u32)
                    })
                    .expect("a group contains every inverse")
            })
            .collect();
        let mut group = Group {
            cells,
            map,
            actions,
            inverse,
            anchors: Vec::new(),
            rank: vec![u32::MAX; cells],
            domain: Vec::new(),
        };
        for c in 0..cells as u32 {
            let least = (0..elements.len()).map(|e| group.cell(e, c)).min();
            let least = least.expect("the identity is an element");
            group.anchors.push(
                (0..elements.len())
                    .filter(|&e| group.cell(e, c) == least)
                    .map(|e| e as u8)
                    .collect(),
            );
            if least == c {
                group.rank[c as usize] = group.domain.len() as u32;
                group.domain.push(c);
            }
        }
        group
    }

    /// Number of elements.
    pub(crate) fn len(&self) -> usize {
        self.inverse.len()
    }

    /// Where element `e` sends cell `c`.
    #[inline]
    pub(crate) fn cell(&self, e: usize, c: u32) -> u32 {
        self.map[e * self.cells + c as usize]
    }

    /// The action element `e` turns `a` into: if a spider on `c` takes `a`,
    /// its image on `cell(e, c)` takes `action(e, a)`.
    #[inline]
    pub(crate) fn action(&self, e: usize, a: Action) -> Action {
        self.actions[e][a.index()]
    }

    /// The inverse of element `e`.
    pub(crate) fn inverse(&self, e: usize) -> usize {
        self.inverse[e]
    }

    /// The elements that send `c` to the smallest cell of its orbit.
    #[inline]
    pub(crate) fn anchors(&self, c: u32) -> &[u8] {
        &self.anchors[c as usize]
    }

    /// The rank of an orbit minimum among all of them.
    #[inline]
    pub(crate) fn rank(&self, c: u32) -> u32 {
        self.rank[c as usize]
    }

    /// The orbit minima: the cells spider 0 occupies in stored states.
    pub(crate) fn domain(&self) -> &[u32] {
        &self.domain
    }
}

const IDENTITY: Linear = Linear {
    a: 1,
    b: 0,
    c: 0,
    d: 1,
};

/// How a transformation's linear part turns each action's direction.
fn turn_actions(m: &Linear) -> [Action; 5] {
    let direction = |a: Action| match a {
        Action::Up => (0, 1),
        Action::Left => (-1, 0),
        Action::Down => (0, -1),
        Action::Right => (1, 0),
        Action::Stay => (0, 0),
    };
    Action::ALL.map(|a| {
        let (dx, dy) = direction(a);
        let turned = (m.a * dx + m.b * dy, m.c * dx + m.d * dy);
        Action::ALL
            .into_iter()
            .find(|&b| direction(b) == turned)
            .expect("a symmetry turns a direction into a direction")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_env::{Cell, Preset};

    fn rules(width: u16, height: u16) -> Rules {
        Rules {
            width,
            height,
            ..Preset::Paper.rules()
        }
    }

    #[test]
    fn groups_have_the_expected_sizes_and_orbits() {
        // 10 × 10: 15 orbits of cells (Burnside: (100 + 10 + 10) / 8).
        let g = Group::of_grid(&rules(10, 10));
        assert_eq!((g.len(), g.domain().len()), (8, 15));
        // 5 × 5: (25 + 5 + 5 + 1 + 1 + 1 + 5 + 5) / 8 = 6.
        let g = Group::of_grid(&rules(5, 5));
        assert_eq!((g.len(), g.domain().len()), (8, 6));
        // 4 × 3: four elements; only the middle row is fixed by one: (12 + 4) / 4.
        let g = Group::of_grid(&rules(4, 3));
        assert_eq!((g.len(), g.domain().len()), (4, 4));
        assert_eq!(Group::trivial(&rules(4, 3)).domain().len(), 12);
    }

    #[test]
    fn elements_commute_with_moves() {
        for (w, h) in [(5, 5), (4, 3), (6, 6)] {
            let r = rules(w, h);
            let g = Group::of_grid(&r);
            for e in 0..g.len() {
                assert_eq!(g.inverse(g.inverse(e)), e);
                for c in 0..r.cells() as u32 {
                    let cell = Cell::new((c % u32::from(w)) as u16, (c / u32::from(w)) as u16);
                    let image = g.cell(e, c);
                    assert_eq!(g.cell(g.inverse(e), image), c);
                    for a in Action::ALL {
                        let moved = cell.step(a, &r).map(|n| g.cell(e, n.index(&r) as u32));
                        let image_cell =
                            Cell::new((image % u32::from(w)) as u16, (image / u32::from(w)) as u16);
                        let image_moved = image_cell
                            .step(g.action(e, a), &r)
                            .map(|n| n.index(&r) as u32);
                        assert_eq!(moved, image_moved, "element {e}, cell {c}, {a:?}");
                    }
                }
            }
        }
    }
}
