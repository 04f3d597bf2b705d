//! Independent Deep Q-Networks (Mnih et al., 2015; double DQN, van Hasselt
//! et al., 2016), the source paper's learning baseline: one Q-network per
//! spider on its own *local* observation (its cell and the flies: no other
//! spiders, no allocation; SPEC section 5) and its own shaped reward `r^i`,
//! with a replay buffer, a target network and ε-greedy exploration.
//!
//! The files follow the pattern of [`crate::mappo`]: [`hyperparams`]
//! (configuration and its checked form), [`errors`], [`algorithm`] (the
//! training loop), [`loss`] (TD targets and the Huber loss), [`model`]
//! (networks and model folders) and [`policy`] (serving a model greedily).
//!
//! The `N` Q-networks are one bank (`MlpBank` with `groups = N`, behind the
//! same fly-slot encoder as MAPPO's actors), so one Burn forward serves
//! every spider of every environment. The learners share nothing else:
//! each has its own weights, samples its own minibatch and bootstraps from
//! its own target network; only the global gradient-norm bound is taken
//! over the bank as a whole.
//!
//! As in MAPPO, actions are not masked: a blocked move is how a spider
//! flips the parity of its distance to a fly (docs/DECISIONS.md, "the
//! parity trap"); the observation's `blocked` bits show which moves are.
//!
//! ```no_run
//! use pursuit_env::Scenario;
//! use pursuit_learn::dqn::{self, ValidDqnConfig};
//!
//! let config = ValidDqnConfig::paper();
//! let scenario = Scenario::paper(4, 10)?;
//! let training = dqn::train(&config, scenario, 7, &mut |_| {})?;
//! let model = training.best; // `training.last` is the last model
//! model.save("runs/dqn-4x10")?;
//! let policy = model.policy(&scenario)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod algorithm;
pub mod errors;
pub mod hyperparams;
pub mod loss;
pub mod model;
pub mod policy;

pub use algorithm::train;
pub use errors::DqnParamsError;
pub use hyperparams::{DqnConfig, ValidDqnConfig};
pub use model::{DqnModel, ModelSpec, QShape};
pub use policy::DqnPolicy;
