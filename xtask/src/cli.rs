//! Parsing helpers shared by the commands.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use pursuit_env::Rules;
use pursuit_experiments::{Method, MethodParams, method_by_name};
use pursuit_learn::mappo::Sampling;

/// A method by name (`--method`): a learned one (mappo, dqn) served from the
/// model folders `models` (`--model`), else a built-in with `params`.
pub fn method(
    name: &str,
    params: &MethodParams,
    models: &[PathBuf],
    stochastic: bool,
) -> Result<Box<dyn Method>> {
    let sampling = if stochastic {
        Sampling::Stochastic
    } else {
        Sampling::Greedy
    };
    method_by_name(
        name,
        params,
        models,
        sampling,
        pursuit_learn::OtherRules::Refuse,
    )
    .context("--method (learned methods take their models from --model PATH)")
}

/// Rules from a preset name or a TOML file (`pursuit_env::Rules::from_spec`).
pub fn rules(spec: &str) -> Result<Rules> {
    Ok(Rules::from_spec(spec)?)
}

/// A value of a kebab-case enum from configuration files, such as `agent-by-agent`.
pub fn kebab<T: serde::de::DeserializeOwned>(s: &str) -> Result<T, String> {
    serde_json::from_value(serde_json::Value::String(s.to_owned())).map_err(|e| e.to_string())
}

/// A reward scheme by name (hungarian, closest, baseline).
pub fn scheme(s: &str) -> Result<pursuit_reward::Scheme, String> {
    pursuit_reward::Scheme::ALL
        .into_iter()
        .find(|scheme| scheme.name() == s)
        .ok_or_else(|| format!("unknown reward {s:?}: expected hungarian, closest or baseline"))
}

/// A learner by name (mappo, dqn).
pub fn learner(s: &str) -> Result<pursuit_experiments::Learner, String> {
    pursuit_experiments::Learner::from_name(s)
        .ok_or_else(|| format!("unknown learner {s:?}: expected mappo or dqn"))
}

/// A list of counts: `3`, `1,2,4`, `1-10` or a mix such as `1-3,8`.
pub fn counts(spec: &str) -> Result<Vec<usize>> {
    // Limits that keep a typo from allocating gigabytes before any check
    // of the scenario runs: more values than any grid of this workspace
    // would be evaluated on, or a count that no grid holds.
    const MAX_VALUES: usize = 1000;
    const MAX_COUNT: usize = 100_000;
    let mut out = Vec::new();
    for part in spec.split(',').map(str::trim) {
        let number = |s: &str| -> Result<usize> {
            s.trim()
                .parse()
                .with_context(|| format!("{s:?} in {spec:?} is not a count"))
        };
        match part.split_once('-') {
            Some((lo, hi)) => {
                let (lo, hi) = (number(lo)?, number(hi)?);
                if lo > hi {
                    bail!("range {part:?} runs backwards");
                }
                if hi > MAX_COUNT || hi - lo >= MAX_VALUES {
                    bail!(
                        "range {part:?} is too large: at most {MAX_VALUES} values, each at most \
                         {MAX_COUNT}"
                    );
                }
                out.extend(lo..=hi);
            }
            None => out.push(number(part)?),
        }
        if out.len() > MAX_VALUES || out.iter().any(|&n| n > MAX_COUNT) {
            bail!("{spec:?} is too large: at most {MAX_VALUES} values, each at most {MAX_COUNT}");
        }
    }
    if out.is_empty() {
        bail!("empty list {spec:?}");
    }
    if let Some(i) = (1..out.len()).find(|&i| out[..i].contains(&out[i])) {
        bail!("{} is listed twice in {spec:?}", out[i]);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_env::Preset;

    #[test]
    fn count_lists() {
        assert_eq!(counts("3").unwrap(), [3]);
        assert_eq!(counts("1-3,8").unwrap(), [1, 2, 3, 8]);
        assert!(counts("3-1").is_err());
        assert!(counts("x").is_err());
        let error = |spec: &str| counts(spec).unwrap_err().to_string();
        assert!(error("1-4000000000").contains("too large"));
        assert!(error("1-1000000").contains("too large"));
        assert!(error("100001").contains("too large"));
        assert!(error("1,1").contains("listed twice"));
        assert!(error("1-3,2").contains("listed twice"));
        assert_eq!(counts("1-1000").unwrap().len(), 1000);
    }

    #[test]
    fn rules_by_name_or_file() {
        assert_eq!(rules("ma-gym").unwrap(), Preset::MaGym.rules());
        assert!(
            rules("no-such-preset")
                .unwrap_err()
                .to_string()
                .contains("neither")
        );
    }
}
