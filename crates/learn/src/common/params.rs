//! What the learners' configurations share: the error that rejects one,
//! the checked wrapper [`Valid`], TOML in and out, and the checks of the
//! keys every learner has, so that `mappo::hyperparams` and
//! `dqn::hyperparams` state only what is their own.

use std::fmt::Display;

use pursuit_reward::RewardConfig;
use serde::Serialize;
use serde::de::DeserializeOwned;
use thiserror::Error;

use super::obs::ObsSwitches;

/// A learner configuration that cannot be trained; every variant names the
/// offending key as written in the TOML file.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ParamsError {
    /// The TOML text does not parse (syntax, unknown key, wrong type).
    #[error("invalid {learner} configuration file: {message}")]
    Toml {
        /// The learner (`"MAPPO"`, `"DQN"`).
        learner: &'static str,
        /// The parser's message, which names the key.
        message: String,
    },
    /// A value outside its range.
    #[error("`{key}` = {value} is invalid: it must be {expected}")]
    Invalid {
        /// The key, dotted for nested tables (`obs.max_flies`).
        key: &'static str,
        /// The value given, as text.
        value: String,
        /// What the key accepts.
        expected: &'static str,
    },
}

/// A configuration that passed its learner's `check` (the only way to make
/// one); read it through `Deref`.
#[derive(Clone, Debug, PartialEq)]
pub struct Valid<C>(pub(crate) C);

impl<C> std::ops::Deref for Valid<C> {
    type Target = C;

    fn deref(&self) -> &C {
        &self.0
    }
}

impl<C> Valid<C> {
    /// The configuration itself.
    pub fn get(&self) -> &C {
        &self.0
    }
}

/// What model folders and the shared checks need to know of a learner's
/// configuration.
pub trait LearnerParams: Clone + Serialize + DeserializeOwned {
    /// The learner's name in messages (`"MAPPO"`).
    const LEARNER: &'static str;
    /// What the learner holds per spider, in words (`"actor input"`), for
    /// the message that refuses a scenario with another spider count.
    const PER_SPIDER: &'static str;

    /// The keys every learner has.
    fn shared(&self) -> Shared<'_>;
    /// The observation switches, to resolve `max_flies` in a model's
    /// description.
    fn obs_mut(&mut self) -> &mut ObsSwitches;
    /// Checks the learner's own keys (those outside [`Shared`]); the error
    /// names the first offending key.
    fn validate_own(&self) -> Result<(), ParamsError>;

    /// Whether a model of this configuration serves scenarios of any
    /// spider and fly count and any grid (MAPPO's set architecture), not
    /// only its training shape.
    fn any_size(&self) -> bool {
        false
    }

    /// The observation switches.
    fn obs(&self) -> &ObsSwitches {
        self.shared().obs
    }

    /// The fly counts of the training environments.
    fn fly_mix(&self) -> &[usize] {
        self.shared().fly_mix
    }

    /// Checks every value; the error names the first offending key.
    fn validate(&self) -> Result<(), ParamsError> {
        self.shared().check()?;
        self.validate_own()
    }
}

/// Parses a learner's TOML configuration without checking its values.
pub(crate) fn from_toml<C: LearnerParams>(text: &str) -> Result<C, ParamsError> {
    toml::from_str(text).map_err(|e| ParamsError::Toml {
        learner: C::LEARNER,
        message: e.to_string(),
    })
}

/// A learner's configuration as TOML.
pub(crate) fn to_toml<C: LearnerParams>(config: &C) -> String {
    toml::to_string(config).expect("a learner configuration serialises")
}

/// The keys every learner has (each documented on the learners'
/// configurations), checked the same way for all.
#[derive(Clone, Copy, Debug)]
pub struct Shared<'a> {
    /// Adam's learning rate.
    pub learning_rate: f64,
    /// Discount γ.
    pub gamma: f32,
    /// Environments stepped in parallel.
    pub envs: usize,
    /// Training budget in environment steps.
    pub total_steps: u64,
    /// Global gradient-norm bound (`0`: none).
    pub max_grad_norm: f32,
    /// Reward multiplier before learning.
    pub reward_scale: f32,
    /// Observation switches.
    pub obs: &'a ObsSwitches,
    /// Fly counts of the training environments.
    pub fly_mix: &'a [usize],
    /// Reward scheme and weights trained on.
    pub reward: &'a RewardConfig,
}

impl Shared<'_> {
    /// Checks the shared keys; the error names the first offending key.
    pub fn check(&self) -> Result<(), ParamsError> {
        positive("learning_rate", self.learning_rate)?;
        unit("gamma", self.gamma)?;
        at_least_one("envs", self.envs)?;
        at_least_one("total_steps", self.total_steps)?;
        require(
            "max_grad_norm",
            self.max_grad_norm,
            self.max_grad_norm.is_finite() && self.max_grad_norm >= 0.0,
            "a finite number ≥ 0 (0: no clipping)",
        )?;
        positive("reward_scale", self.reward_scale)?;
        require(
            "obs.max_flies",
            format!("{:?}", self.obs.max_flies),
            self.obs.max_flies != Some(0),
            "at least 1 (or unset)",
        )?;
        require(
            "fly_mix",
            format!("{:?}", self.fly_mix),
            self.obs.accepts_mix(self.fly_mix),
            "a list of fly counts ≥ 1, none above `obs.max_flies`",
        )?;
        let distinct = self
            .fly_mix
            .iter()
            .enumerate()
            .all(|(i, m)| !self.fly_mix[..i].contains(m));
        require(
            "fly_mix",
            format!("{:?}", self.fly_mix),
            distinct,
            "distinct fly counts (each gets an equal share of the steps)",
        )?;
        // Fewer copies than counts would leave some counts without an
        // episode until others finish, and a short run would never train
        // them at all.
        require(
            "envs",
            self.envs,
            self.envs >= self.fly_mix.len(),
            "at least the number of counts in `fly_mix`, so that every count is trained from the first step",
        )
    }
}

/// `Ok` if `ok`, else the error naming `key`, `value` and what it accepts.
pub(crate) fn require(
    key: &'static str,
    value: impl Display,
    ok: bool,
    expected: &'static str,
) -> Result<(), ParamsError> {
    if ok {
        Ok(())
    } else {
        Err(ParamsError::Invalid {
            key,
            value: value.to_string(),
            expected,
        })
    }
}

/// A finite number above zero.
pub(crate) fn positive(
    key: &'static str,
    value: impl Into<f64> + Display + Copy,
) -> Result<(), ParamsError> {
    let x: f64 = value.into();
    require(key, value, x.is_finite() && x > 0.0, "a finite number > 0")
}

/// A finite number of at least zero.
pub(crate) fn non_negative(key: &'static str, value: f32) -> Result<(), ParamsError> {
    require(
        key,
        value,
        value.is_finite() && value >= 0.0,
        "a finite number ≥ 0",
    )
}

/// A number in `[0, 1]`.
pub(crate) fn unit(key: &'static str, value: f32) -> Result<(), ParamsError> {
    require(
        key,
        value,
        value.is_finite() && (0.0..=1.0).contains(&value),
        "in [0, 1]",
    )
}

/// A count of at least one.
pub(crate) fn at_least_one<T: PartialOrd + From<u8> + Display>(
    key: &'static str,
    value: T,
) -> Result<(), ParamsError> {
    let ok = value >= T::from(1);
    require(key, value, ok, "at least 1")
}

/// Hidden-layer widths, each at least one.
pub(crate) fn widths(key: &'static str, value: &[usize]) -> Result<(), ParamsError> {
    require(
        key,
        format!("{value:?}"),
        value.iter().all(|&w| w >= 1),
        "a list of widths ≥ 1",
    )
}
