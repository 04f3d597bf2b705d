//! A plain-text picture of a state, for logs, tests and debugging.

use std::fmt::Write;

use crate::rules::Scenario;
use crate::state::State;

/// Draws the grid with `y` growing upwards (row `height − 1` first).
///
/// A spider is its identity's last digit, a free fly is `a`, `b`, … by
/// identity (wrapping after `z`), a cell holding several pieces is `*`, and an
/// empty cell is `.`. A header line gives `t` and the free flies.
pub fn render(scenario: &Scenario, state: &State) -> String {
    let rules = scenario.rules();
    let (w, h) = (usize::from(rules.width), usize::from(rules.height));
    let mut grid = vec![vec!['.'; w]; h];
    let mut mark = |x: u16, y: u16, c: char| {
        let cell = &mut grid[usize::from(y)][usize::from(x)];
        *cell = if *cell == '.' { c } else { '*' };
    };
    for (i, s) in state.spiders.iter().enumerate() {
        mark(s.x, s.y, char::from(b'0' + (i % 10) as u8));
    }
    for (j, f) in state.flies.iter().enumerate() {
        if state.active[j] {
            mark(f.x, f.y, char::from(b'a' + (j % 26) as u8));
        }
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "t = {}, free flies {}/{}",
        state.t,
        state.active_flies(),
        state.flies.len()
    );
    for row in grid.iter().rev() {
        out.extend(row.iter());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Cell;

    #[test]
    fn draws_pieces_with_y_up() {
        let scenario = Scenario::new(
            crate::Rules {
                width: 3,
                height: 2,
                ..Default::default()
            },
            2,
            2,
        )
        .unwrap();
        let mut state = State::from_cells(
            &scenario,
            vec![Cell::new(0, 0), Cell::new(2, 1)],
            vec![Cell::new(1, 1), Cell::new(2, 1)],
        )
        .unwrap();
        assert_eq!(
            render(&scenario, &state),
            "t = 0, free flies 2/2\n.a*\n0..\n"
        );
        state.active[0] = false;
        assert_eq!(
            render(&scenario, &state),
            "t = 0, free flies 1/2\n..*\n0..\n"
        );
    }
}
