//! The Spiders-and-Flies world of SPEC sections 1, 2, 3 and 5: spiders
//! (pursuers) chase randomly moving flies on a grid.
//!
//! A key design decision of this crate is that the rules are plain data: a
//! [`Rules`] value whose every field can be set on its own, with the three
//! presets (`paper`, `contact`, `ma-gym`) as named values of it. One [`step`](fn@step)
//! function interprets any rule set and reports every per-spider event
//! ([`StepReport`]), so rewards, planners and learners never re-derive what
//! happened. A [`Scenario`] (validated rules plus piece counts) is the only
//! way in, so an impossible configuration never reaches a step.
//!
//! The crate knows nothing about learning frameworks or rewards. Randomness
//! enters only through generators the caller seeds ([`SimRng`]), and the
//! observation encodings write into caller-provided buffers.
//!
//! ```
//! use pursuit_env::{Action, Env, Scenario};
//!
//! let scenario = Scenario::paper(2, 3)?;
//! let mut env = Env::new(scenario, 7);
//! let report = env.step(&[Action::Up, Action::Left])?;
//! assert_eq!(report.spiders.len(), 2);
//! assert_eq!(env.state().t, 1);
//! # Ok::<(), pursuit_env::EnvError>(())
//! ```

mod allocation;
mod config_file;
mod error;
mod observe;
mod policy;
mod render;
mod rules;
mod state;
mod step;
mod transition;

pub use allocation::{AllocationRule, Allocator};
pub use config_file::{config_text_problem, read_config_file};
pub use error::EnvError;
pub use observe::{ObsConfig, Observer};
pub use policy::Policy;
pub use render::render;
pub use rules::{FlyMoves, MAX_SIDE, Preset, Rules, RulesFile, Scenario};
pub use state::{Action, Cell, State};
pub use step::{Env, MoveOutcome, SpiderEvent, Status, StepReport, step};
pub use transition::{FlyOutcomes, landing_capture, spider_phase};

/// Version of this crate's semantics: the rules and their presets, resets,
/// [`step`](fn@step), the allocation and the observation encodings ([`Observer`]).
///
/// Bump it with any change that makes a policy trained before act
/// differently, or read its observations differently, under the same
/// configuration. Trained models record it (`pursuit-learn`'s `model.toml`,
/// and the reuse key of the experiments' training folders), so a changed
/// environment never reuses a stale model: loading one is an error, and a
/// training folder with another version is trained again.
pub const SEMANTICS_VERSION: u32 = 1;

/// The random generator used everywhere in the workspace: seeded, portable
/// and fast.
pub type SimRng = rand_chacha::ChaCha8Rng;

/// SplitMix64's finaliser, a bijective mix of 64 bits: the one way the
/// workspace derives seeds from seeds (episodes from an evaluation seed,
/// streams from a training seed), so nearby seeds give unrelated generators.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
