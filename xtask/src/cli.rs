//! Parsing helpers shared by the commands.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use pursuit_env::{Preset, Rules};
use pursuit_experiments::{LearnedMethod, Learner, Method, MethodParams, builtin};
use pursuit_learn::mappo::Sampling;

/// A method by name: a learned one (mappo, dqn) served from the model
/// folders `models`, else a built-in with `params`.
pub fn method(
    name: &str,
    params: &MethodParams,
    models: &[PathBuf],
    stochastic: bool,
) -> Result<Box<dyn Method>> {
    if let Some(learner) = Learner::from_name(name) {
        if models.is_empty() {
            bail!(
                "--method {name} needs --model PATH: a training folder written by `cargo xtask \
                 train`, a run folder of `cargo xtask experiments`, or any folder above model \
                 folders"
            );
        }
        let sampling = if stochastic {
            Sampling::Stochastic
        } else {
            Sampling::Greedy
        };
        return Ok(Box::new(LearnedMethod::load(
            name, learner, models, sampling,
        )?));
    }
    Ok(builtin(name, params)?)
}

/// Rules from a preset name or a TOML file (see `pursuit_env::RulesFile`).
pub fn rules(spec: &str) -> Result<Rules> {
    if let Ok(preset) = spec.parse::<Preset>() {
        return Ok(preset.rules());
    }
    let path = Path::new(spec);
    if !path.exists() {
        bail!(
            "--rules {spec:?} is neither a preset (paper, contact, ma-gym) nor an existing TOML file"
        );
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading rules file {spec}"))?;
    Rules::from_toml(&text).with_context(|| format!("in rules file {spec}"))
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
                out.extend(lo..=hi);
            }
            None => out.push(number(part)?),
        }
    }
    if out.is_empty() {
        bail!("empty list {spec:?}");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn count_lists() {
        assert_eq!(counts("3").unwrap(), [3]);
        assert_eq!(counts("1-3,8").unwrap(), [1, 2, 3, 8]);
        assert!(counts("3-1").is_err());
        assert!(counts("x").is_err());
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
