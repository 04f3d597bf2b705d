//! Whether two run folders hold the same results apart from timing: how a
//! sharded run, merged, is checked against an unsharded run of the same
//! configuration.
//!
//! Compared: `results.csv` without its `planning_ms` column; `results.json`
//! and `results.marl-eval.json` without the timing fields ([`TIMING_KEYS`])
//! and whether a training was reused
//! and with training folders taken from their `models/` on; `config.toml`
//! without `out` and `threads`; the figures that show no timing (`fig2_length`,
//! `profile`, SVG and PNG, byte for byte); and every file of the trainings
//! below `models/` byte for byte, but `timing.json` and the timing columns
//! of the training curves. `report.md`, the
//! planning-time figures and the replays are drawn from these by the same
//! code, with wall times in them, and are not compared.

use std::fs;
use std::path::{Path, PathBuf};

use serde_json::Value;

/// JSON keys and CSV columns that hold measured time, left out of the
/// comparison (the last four are a training curve's).
pub const TIMING_KEYS: [&str; 9] = [
    "planning_ms",
    "planning_seconds",
    "wall_seconds",
    "cpu_seconds",
    "seconds",
    "rollout_secs",
    "inference_secs",
    "update_secs",
    "steps_per_second",
];

/// JSON keys that say how a run came about rather than what it found
/// (`reused`: a training found finished in its folder, after a worker was
/// killed between the training and its done marker), left out too.
const HISTORY_KEYS: [&str; 1] = ["reused"];

/// Figures compared byte for byte, when the first folder has them.
const FIGURES: [&str; 4] = [
    "fig2_length.svg",
    "fig2_length.png",
    "profile.svg",
    "profile.png",
];

/// The differences between run folders `a` and `b` (empty: the same
/// results), each a sentence naming the file.
pub fn run_differences(a: &Path, b: &Path) -> Vec<String> {
    let mut differences = Vec::new();
    let mut differ = |file: &str, why: String| differences.push(format!("{file}: {why}"));
    for (file, normalise) in [
        (
            "results.csv",
            csv_without_timing as fn(&str) -> Result<String, String>,
        ),
        ("results.json", json_without_timing),
        ("results.marl-eval.json", json_without_timing),
        ("config.toml", toml_without_out_and_threads),
    ] {
        match (read(a, file), read(b, file)) {
            (Ok(x), Ok(y)) => match (normalise(&x), normalise(&y)) {
                (Ok(x), Ok(y)) if x == y => {}
                (Ok(x), Ok(y)) => differ(file, first_difference(&x, &y)),
                (Err(e), _) | (_, Err(e)) => differ(file, e),
            },
            (Err(e), _) | (_, Err(e)) => differ(file, e),
        }
    }
    for figure in FIGURES {
        if !a.join(figure).exists() {
            continue;
        }
        match (fs::read(a.join(figure)), fs::read(b.join(figure))) {
            (Ok(x), Ok(y)) if x == y => {}
            (Ok(_), Ok(_)) => differ(figure, "the files differ".into()),
            (Err(e), _) | (_, Err(e)) => differ(figure, e.to_string()),
        }
    }
    let models = |dir: &Path| -> Vec<PathBuf> {
        let mut files = Vec::new();
        walk(dir, &dir.join("models"), &mut files);
        files.retain(|f| f.file_name().is_none_or(|n| n != "timing.json"));
        files.sort();
        files
    };
    let (ma, mb) = (models(a), models(b));
    if ma != mb {
        differ(
            "models/",
            format!(
                "the folders hold different files ({} and {})",
                ma.len(),
                mb.len()
            ),
        );
    } else {
        for file in ma {
            let name = file.display().to_string();
            if file.extension().is_some_and(|e| e == "csv") {
                // A training curve, with its timing columns.
                let (x, y) = (read(a, &name), read(b, &name));
                let same = matches!(
                    (x.and_then(|x| csv_without_timing(&x)), y.and_then(|y| csv_without_timing(&y))),
                    (Ok(x), Ok(y)) if x == y
                );
                if !same {
                    differ(&name, "the curves differ (apart from timing)".into());
                }
            } else if fs::read(a.join(&file)).ok() != fs::read(b.join(&file)).ok() {
                differ(&name, "the files differ".into());
            }
        }
    }
    differences
}

fn read(dir: &Path, file: &str) -> Result<String, String> {
    let path = dir.join(file);
    fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))
}

fn walk(base: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            walk(base, &path, out);
        } else if let Ok(relative) = path.strip_prefix(base) {
            out.push(relative.to_owned());
        }
    }
}

fn csv_without_timing(text: &str) -> Result<String, String> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let headers = reader.headers().map_err(|e| e.to_string())?.clone();
    let keep: Vec<usize> = (0..headers.len())
        .filter(|&i| !TIMING_KEYS.contains(&&headers[i]))
        .collect();
    let mut lines = vec![
        keep.iter()
            .map(|&i| &headers[i])
            .collect::<Vec<_>>()
            .join(","),
    ];
    for record in reader.records() {
        let record = record.map_err(|e| e.to_string())?;
        lines.push(
            keep.iter()
                .map(|&i| &record[i])
                .collect::<Vec<_>>()
                .join(","),
        );
    }
    Ok(lines.join("\n"))
}

fn json_without_timing(text: &str) -> Result<String, String> {
    fn strip(value: &mut Value) {
        match value {
            Value::Object(map) => {
                map.retain(|key, _| {
                    !TIMING_KEYS.contains(&key.as_str()) && !HISTORY_KEYS.contains(&key.as_str())
                });
                if let Some(Value::String(folder)) = map.get_mut("folder")
                    && let Some(at) = folder.find("models/")
                {
                    *folder = folder[at..].to_owned();
                }
                map.values_mut().for_each(strip);
            }
            Value::Array(items) => items.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut value: Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    strip(&mut value);
    Ok(serde_json::to_string_pretty(&value).expect("JSON values serialise"))
}

fn toml_without_out_and_threads(text: &str) -> Result<String, String> {
    let mut table: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
    table.remove("out");
    table.remove("threads");
    Ok(table.to_string())
}

/// The first line where `x` and `y` differ, for the message.
fn first_difference(x: &str, y: &str) -> String {
    let (mut xs, mut ys) = (x.lines(), y.lines());
    for line in 1.. {
        match (xs.next(), ys.next()) {
            (Some(a), Some(b)) if a == b => {}
            (a, b) => {
                return format!(
                    "line {line} differs (apart from timing): {:?} against {:?}",
                    a.unwrap_or("<end>"),
                    b.unwrap_or("<end>")
                );
            }
        }
    }
    unreachable!("the loop returns")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timing_is_left_out_and_results_are_not() {
        let a = "method,mean_length,planning_ms\nclosest,3.5,0.1\n";
        let b = "method,mean_length,planning_ms\nclosest,3.5,0.7\n";
        let c = "method,mean_length,planning_ms\nclosest,3.6,0.1\n";
        assert_eq!(csv_without_timing(a), csv_without_timing(b));
        assert_ne!(csv_without_timing(a), csv_without_timing(c));
        let a = r#"{"cells":[{"mean":1.5,"seconds":2.0}],"t":{"folder":"runs/a/models/x","wall_seconds":1}}"#;
        let b = r#"{"cells":[{"mean":1.5,"seconds":9.0}],"t":{"folder":"/tmp/b/models/x","wall_seconds":3}}"#;
        let c = r#"{"cells":[{"mean":1.25,"seconds":2.0}],"t":{"folder":"runs/a/models/x","wall_seconds":1}}"#;
        assert_eq!(json_without_timing(a), json_without_timing(b));
        assert_ne!(json_without_timing(a), json_without_timing(c));
        assert!(first_difference("x\ny", "x\nz").contains("line 2"));
    }
}
