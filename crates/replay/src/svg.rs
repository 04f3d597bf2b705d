//! An animated SVG of a replay (SMIL animations, no script): the pieces of
//! every track side by side, moving step by step, for pages where a script
//! cannot run, such as a README.

use std::fmt::Write;

use crate::{Event, Replay, Track, Xy};

/// How the animation looks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SvgConfig {
    /// Seconds per step.
    pub step_seconds: f64,
    /// Show at most this many steps of each track (long episodes are cut;
    /// the counter still names the full length).
    pub max_steps: Option<u32>,
    /// Pixels per cell.
    pub cell: f64,
}

impl Default for SvgConfig {
    fn default() -> Self {
        SvgConfig {
            step_seconds: 0.3,
            max_steps: None,
            cell: 22.0,
        }
    }
}

/// Spider colours, by identity (cycled).
const SPIDER_COLOURS: [&str; 4] = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd"];
const PAD: f64 = 8.0;
const HEADER: f64 = 22.0;
const FOOTER: f64 = 22.0;
const GAP: f64 = 14.0;
/// Frames the last picture is held before the animation starts over.
const HOLD: usize = 6;

/// The shared timeline: `frames` steps shown, each a fraction of `dur`.
struct Timeline {
    frames: usize,
    seconds: f64,
}

impl Timeline {
    fn key_times(&self) -> String {
        let total = (self.frames + HOLD) as f64;
        let mut out: Vec<String> = (0..=self.frames)
            .map(|k| format!("{:.5}", k as f64 / total))
            .collect();
        out.push("1".into());
        out.join(";")
    }

    /// `values` (one per frame `0..=frames`) as an animation of `attribute`.
    fn animate(&self, attribute: &str, values: &[String], discrete: bool) -> String {
        let mut values = values.to_vec();
        values.push(values.last().cloned().unwrap_or_default());
        let (tag, extra) = if attribute == "transform" {
            ("animateTransform", " type=\"translate\"")
        } else {
            ("animate", "")
        };
        let mode = if discrete { "discrete" } else { "linear" };
        format!(
            "<{tag} attributeName=\"{attribute}\"{extra} dur=\"{:.2}s\" repeatCount=\"indefinite\" calcMode=\"{mode}\" keyTimes=\"{}\" values=\"{}\"/>",
            self.seconds,
            self.key_times(),
            values.join(";")
        )
    }

    /// An opacity animation that shows an element during frames `from..to`.
    fn shown(&self, from: usize, to: usize) -> String {
        let total = (self.frames + HOLD) as f64;
        let at = |k: usize| format!("{:.5}", k as f64 / total);
        let (values, times) = match (from, to > self.frames) {
            (0, true) => return String::new(),
            (0, false) => ("1;0".to_owned(), format!("0;{}", at(to))),
            (_, true) => ("0;1".to_owned(), format!("0;{}", at(from))),
            (_, false) => ("0;1;0".to_owned(), format!("0;{};{}", at(from), at(to))),
        };
        format!(
            "<animate attributeName=\"opacity\" dur=\"{:.2}s\" repeatCount=\"indefinite\" calcMode=\"discrete\" keyTimes=\"{times}\" values=\"{values}\"/>",
            self.seconds
        )
    }
}

/// One board's geometry.
struct Board {
    left: f64,
    height: u16,
    cell: f64,
}

impl Board {
    fn centre(&self, [x, y]: Xy) -> (f64, f64) {
        let cx = self.left + PAD + (f64::from(x) + 0.5) * self.cell;
        let cy = HEADER + PAD + (f64::from(self.height - 1 - y) + 0.5) * self.cell;
        (cx, cy)
    }

    fn at(&self, cell: Xy) -> String {
        let (x, y) = self.centre(cell);
        format!("{x:.1} {y:.1}")
    }
}

/// Where track's pieces stand at global frame `k` (a shorter track holds its last frame).
fn frame_of(track: &Track, k: usize, shown: usize) -> (&[Xy], &[Xy]) {
    let k = k.min(shown);
    let frame = if k == 0 {
        &track.start
    } else {
        &track.steps[k - 1].after
    };
    (&frame.spiders, &frame.flies)
}

/// An animated SVG of `replay`: every track side by side on one clock.
pub fn animated_svg(replay: &Replay, config: &SvgConfig) -> String {
    let cap = config.max_steps.map_or(usize::MAX, |m| m as usize);
    let shown: Vec<usize> = replay
        .tracks
        .iter()
        .map(|t| t.steps.len().min(cap))
        .collect();
    let frames = shown.iter().copied().max().unwrap_or(0);
    let timeline = Timeline {
        frames,
        seconds: (frames + HOLD) as f64 * config.step_seconds,
    };
    let board_width = f64::from(replay.width) * config.cell + 2.0 * PAD;
    let board_height = f64::from(replay.height) * config.cell + 2.0 * PAD;
    let n = replay.tracks.len() as f64;
    let width = n * board_width + (n - 1.0).max(0.0) * GAP;
    let height = HEADER + board_height + FOOTER;
    let mut out = String::new();
    let _ = write!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {width:.0} {height:.0}\" width=\"{width:.0}\" height=\"{height:.0}\" font-family=\"DejaVu Sans, Verdana, sans-serif\" font-size=\"12\">\n<title>{}</title>\n<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>\n",
        crate::html::title(replay)
            .replace('&', "&amp;")
            .replace('<', "&lt;")
    );
    for (t, track) in replay.tracks.iter().enumerate() {
        let board = Board {
            left: t as f64 * (board_width + GAP),
            height: replay.height,
            cell: config.cell,
        };
        board_svg(&mut out, replay, track, &board, &timeline, shown[t]);
    }
    out.push_str("</svg>\n");
    out
}

fn board_svg(
    out: &mut String,
    replay: &Replay,
    track: &Track,
    board: &Board,
    timeline: &Timeline,
    shown: usize,
) {
    let c = board.cell;
    let (w, h) = (f64::from(replay.width) * c, f64::from(replay.height) * c);
    let (x0, y0) = (board.left + PAD, HEADER + PAD);
    let _ = writeln!(
        out,
        "<text x=\"{:.1}\" y=\"15\" font-weight=\"bold\">{}</text>",
        board.left + PAD,
        track.method.replace('&', "&amp;").replace('<', "&lt;")
    );
    let _ = writeln!(
        out,
        "<rect x=\"{x0:.1}\" y=\"{y0:.1}\" width=\"{w:.1}\" height=\"{h:.1}\" fill=\"#f7f7f2\" stroke=\"#999\"/>"
    );
    let mut grid = String::new();
    for i in 1..replay.width {
        let x = x0 + f64::from(i) * c;
        let _ = write!(grid, "M{x:.1} {y0:.1}v{h:.1}");
    }
    for j in 1..replay.height {
        let y = y0 + f64::from(j) * c;
        let _ = write!(grid, "M{x0:.1} {y:.1}h{w:.1}");
    }
    let _ = writeln!(out, "<path d=\"{grid}\" stroke=\"#e2e2da\" fill=\"none\"/>");
    let frames = timeline.frames;
    // Allocation lines first, under the pieces: spider i to its allocated fly
    // in the step about to be played (none at the end).
    for i in 0..replay.spiders {
        let mut ends = [vec![], vec![], vec![], vec![]];
        let mut opacity = vec![];
        for k in 0..=frames {
            let (spiders, flies) = frame_of(track, k, shown);
            let fly = track.steps.get(k.min(shown)).and_then(|s| s.allocation[i]);
            let (sx, sy) = board.centre(spiders[i]);
            let (fx, fy) = fly.map_or((sx, sy), |j| board.centre(flies[j]));
            for (end, v) in ends.iter_mut().zip([sx, sy, fx, fy]) {
                end.push(format!("{v:.1}"));
            }
            opacity.push(
                if fly.is_some() && k < shown {
                    "0.7"
                } else {
                    "0"
                }
                .to_owned(),
            );
        }
        let colour = SPIDER_COLOURS[i % SPIDER_COLOURS.len()];
        let _ = write!(
            out,
            "<line stroke=\"{colour}\" stroke-width=\"1.5\" stroke-dasharray=\"4 3\">"
        );
        for (attribute, values) in ["x1", "y1", "x2", "y2"].iter().zip(&ends) {
            out.push_str(&timeline.animate(attribute, values, false));
        }
        out.push_str(&timeline.animate("opacity", &opacity, true));
        out.push_str("</line>\n");
    }
    for j in 0..replay.flies {
        let places: Vec<String> = (0..=frames)
            .map(|k| board.at(frame_of(track, k, shown).1[j]))
            .collect();
        let caught = track
            .steps
            .iter()
            .position(|s| s.captured_by[j].is_some())
            .map(|s| s + 1);
        let _ = write!(out, "<g>{}", timeline.animate("transform", &places, false));
        let _ = write!(out, "<circle r=\"{:.1}\" fill=\"#333\"/>", 0.2 * c);
        if let Some(s) = caught.filter(|&s| s <= shown) {
            out.push_str(&timeline.shown(0, s));
        }
        out.push_str("</g>\n");
        // The capture flash: a ring on the capture cell in the capture frame.
        if let Some(s) = caught.filter(|&s| s <= shown) {
            let (x, y) = board.centre(track.steps[s - 1].after.flies[j]);
            let _ = writeln!(
                out,
                "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{:.1}\" fill=\"none\" stroke=\"#f0a000\" stroke-width=\"3\" opacity=\"0\">{}</circle>",
                0.6 * c,
                timeline.shown(s, s + 2)
            );
        }
    }
    for i in 0..replay.spiders {
        let places: Vec<String> = (0..=frames)
            .map(|k| board.at(frame_of(track, k, shown).0[i]))
            .collect();
        let colour = SPIDER_COLOURS[i % SPIDER_COLOURS.len()];
        let _ = writeln!(
            out,
            "<g>{}<circle r=\"{:.1}\" fill=\"{colour}\"/><text text-anchor=\"middle\" dy=\"4\" fill=\"#fff\" font-size=\"11\">{i}</text></g>",
            timeline.animate("transform", &places, false),
            0.4 * c
        );
    }
    // Blocked moves: a bar on the side of the cell the spider tried to leave by.
    for (s, step) in track.steps.iter().enumerate().take(shown) {
        for (i, event) in step.events.iter().enumerate() {
            let colour = match event {
                Event::BlockedByEdge => "#ff7f0e",
                Event::BlockedBySpider => "#000",
                Event::Moved | Event::Stayed => continue,
            };
            let (x, y) = board.centre(step.after.spiders[i]);
            let (dx, dy) = match step.actions[i] {
                pursuit_env::Action::Up => (0.0, -0.5),
                pursuit_env::Action::Down => (0.0, 0.5),
                pursuit_env::Action::Left => (-0.5, 0.0),
                pursuit_env::Action::Right => (0.5, 0.0),
                pursuit_env::Action::Stay => continue,
            };
            let (mx, my) = (x + dx * c, y + dy * c);
            let (hx, hy) = (dy.abs() * 0.8 * c, dx.abs() * 0.8 * c);
            let _ = writeln!(
                out,
                "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{colour}\" stroke-width=\"4\" opacity=\"0\">{}</line>",
                mx - hx,
                my - hy,
                mx + hx,
                my + hy,
                timeline.shown(s + 1, s + 2)
            );
        }
    }
    counter_svg(
        out,
        track,
        board,
        timeline,
        shown,
        HEADER + f64::from(replay.height) * c + 2.0 * PAD + 14.0,
    );
}

/// "step k / L · c of M caught", one text per frame, each shown in its frame.
fn counter_svg(
    out: &mut String,
    track: &Track,
    board: &Board,
    timeline: &Timeline,
    shown: usize,
    y: f64,
) {
    let flies = track.start.flies.len();
    let mut caught = 0;
    for k in 0..=shown {
        if k > 0 {
            caught += track.steps[k - 1].captured_by.iter().flatten().count();
        }
        let end = if k == shown { usize::MAX } else { k + 1 };
        let status = if k == shown && shown == track.steps.len() {
            if track.terminated {
                " · all caught"
            } else {
                " · step limit"
            }
        } else if k == shown {
            " · …"
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{y:.1}\"{}>step {k} / {} · {caught}/{flies} caught{status}{}</text>",
            board.left + PAD,
            if k == 0 { "" } else { " opacity=\"0\"" },
            track.length,
            timeline.shown(k, end)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EpisodeSpec, record};
    use pursuit_env::Scenario;
    use pursuit_experiments::Method;
    use pursuit_heuristics::Heuristic;
    use pursuit_reward::RewardConfig;

    #[test]
    fn the_animation_has_a_piece_per_spider_and_fly_per_track() {
        let spec = EpisodeSpec {
            rules: "paper".into(),
            reward: RewardConfig::default(),
            seed: 5,
            episode: 2,
            episodes: 3,
        };
        let methods: [&dyn Method; 2] = [&Heuristic::Closest, &Heuristic::HungarianGreedy];
        let replay = record(&Scenario::paper(3, 4).unwrap(), &methods, &spec).unwrap();
        let svg = animated_svg(&replay, &SvgConfig::default());
        assert_eq!(svg.matches("<animateTransform").count(), 2 * (3 + 4));
        let longest = replay.tracks.iter().map(|t| t.length).max().unwrap() as usize;
        // keyTimes hold every frame, then the end of the hold.
        let times = svg
            .split("keyTimes=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        assert_eq!(times.split(';').count(), longest + 2);
        let last = &replay.tracks[0];
        assert!(svg.contains(&format!("step {} / {}", last.length, last.length)));
        let cut = animated_svg(
            &replay,
            &SvgConfig {
                max_steps: Some(2),
                ..SvgConfig::default()
            },
        );
        assert!(cut.len() < svg.len());
        assert!(!cut.contains("step 3 /"));
    }
}
