//! Value iteration for the optimal expected time to capture every fly.
//!
//! Each step is split at its deterministic middle: the spiders' moves (chosen)
//! lead to a *post-decision* placement, from which the flies' moves (random)
//! lead to the next state. With `V` the expected steps left before a step and
//! `W` after the spiders' moves,
//!
//! ```text
//! W(p) = Σ_outcomes  P(outcome) · V(next)          (V = 0 when every fly is caught)
//! V(s) = 1 + min_actions W(post(s, actions))      (W = 0 likewise)
//! ```
//!
//! so a sweep costs `actions^N + moves^M` look-ups per state instead of their
//! product. Layers (sets of free flies) are solved one after the other, fewest
//! flies first, since a capture only ever leads to an earlier layer. Starting
//! from `V = 0`, every sweep is one exact Bellman update, values rise
//! monotonically to the optimum, and a sweep whose largest change is `δ`
//! certifies `V ≤ V* ≤ V / (1 − δ)`.

use std::sync::Arc;
use std::time::Instant;

use pursuit_env::Scenario;

use crate::config::{ExactConfig, Symmetry};
use crate::error::ExactError;
use crate::flies::FlyMatrix;
use crate::model::Model;
use crate::space::Space;
use crate::sweep::{Tables, greedy_table, live_states, post_table, solve_layer};

/// The optimal values of one scenario, from [`solve`].
#[derive(Clone)]
pub struct Solution {
    /// The scenario solved.
    pub scenario: Scenario,
    /// The reductions used.
    pub symmetry: Symmetry,
    /// The optimal expected episode length from a reset (SPEC section 1),
    /// ignoring `max_steps`: the mean over every reset placement of the optimal
    /// expected number of steps to capture every fly.
    pub mean_over_resets: f64,
    /// An upper bound on the exact optimum: `mean_over_resets / (1 − residual)`
    /// (`mean_over_resets` itself is a lower bound).
    pub mean_upper_bound: f64,
    /// The largest change of any value in the last sweep of any layer.
    pub residual: f64,
    /// Bellman sweeps, all layers together.
    pub sweeps: u32,
    /// Sweeps per layer, in solving order (fewest free flies first).
    pub layer_sweeps: Vec<u32>,
    /// Wall-clock seconds for the whole computation (tables, sweeps, reset mean).
    pub seconds: f64,
    /// Joint states stored and swept (canonical states of valid placements).
    pub states: u64,
    /// Reset placements averaged over.
    pub resets: u64,
    /// Bytes of the arrays the computation held at its peak.
    pub bytes: u64,
    pub(crate) solved: Arc<Solved>,
}

impl std::fmt::Debug for Solution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Solution")
            .field("scenario", &self.scenario)
            .field("symmetry", &self.symmetry)
            .field("mean_over_resets", &self.mean_over_resets)
            .field("mean_upper_bound", &self.mean_upper_bound)
            .field("residual", &self.residual)
            .field("sweeps", &self.sweeps)
            .field("seconds", &self.seconds)
            .field("states", &self.states)
            .finish_non_exhaustive()
    }
}

/// What a solution keeps to answer queries and act: the optimal values and
/// the optimal action table (a joint action per state, in the stored frame,
/// and the post-decision state it leads to).
pub(crate) struct Solved {
    pub model: Model,
    pub v: Vec<f64>,
    pub live: Vec<bool>,
    pub greedy: Vec<u32>,
    pub greedy_post: Vec<u32>,
}

/// The size of a scenario's state space under a set of reductions, from [`size`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Size {
    /// Joint states stored and swept.
    pub states: u64,
    /// Slots of the dense numbering (states, dead slots of invalid or
    /// non-canonical placements, and the terminal state).
    pub slots: u64,
    /// Bytes [`solve`] needs at least (values, post-decision values, flags),
    /// without its optional look-up table.
    pub bytes: u64,
}

/// The size of `scenario`'s joint state space under `config.symmetry`, without
/// solving it (the live states are counted, which takes a pass over the numbering).
pub fn size(scenario: &Scenario, config: &ExactConfig) -> Result<Size, ExactError> {
    let space = Space::new(scenario, config.symmetry, config.max_states)?;
    let slots = space.total;
    let (_, states) = live_states(&Model::new(scenario, space));
    Ok(Size {
        states,
        slots,
        bytes: slots * 25,
    })
}

/// Solves `scenario` exactly: the optimal expected number of steps to capture
/// every fly from every joint state, by value iteration to
/// `config.tolerance`, and its mean over the reset distribution.
///
/// The horizon is infinite: `max_steps` is ignored, so the value is an
/// expected time to capture, not the expected length of a truncated episode
/// (which is at most it; [`Solution::evaluate`] with
/// [`Horizon::Steps`](crate::Horizon::Steps) gives that length for the optimal
/// policy).
pub fn solve(scenario: &Scenario, config: &ExactConfig) -> Result<Solution, ExactError> {
    solve_with_progress(scenario, config, &mut |_| {})
}

/// Where a running [`solve`] stands, reported after every sweep of value
/// iteration: the solver works layer by layer (fewer flies first).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveProgress {
    /// The layer being solved, from 0.
    pub layer: usize,
    /// Layers in all.
    pub layers: usize,
    /// Sweeps done on this layer.
    pub sweep: u32,
    /// The largest value change of the last sweep; the layer is done below
    /// [`ExactConfig::tolerance`].
    pub residual: f64,
}

/// [`solve`], telling `progress` where it stands after every sweep, so that a
/// long solve can show it (the library prints nothing itself).
pub fn solve_with_progress(
    scenario: &Scenario,
    config: &ExactConfig,
    progress: &mut dyn FnMut(SolveProgress),
) -> Result<Solution, ExactError> {
    config.validate()?;
    let start = Instant::now();
    let space = Space::new(scenario, config.symmetry, config.max_states)?;
    let total = space.total;
    // Values before and after the spiders' moves, live flags, and the
    // action table (joint action and post-decision index) kept at the end.
    let needed = total * (8 + 8 + 1 + 8);
    if needed > config.max_bytes {
        return Err(ExactError::TooMuchMemory {
            needed,
            limit: config.max_bytes,
        });
    }
    let model = Model::new(scenario, space);
    let (live, states) = live_states(&model);
    // Two optional tables, each replacing work redone every sweep: the fly
    // matrix (fly outcomes) and the post-decision table (spider phases).
    // When both do not fit, the one saving more look-ups per state is kept.
    let matrix_bytes = FlyMatrix::bytes_bound(&model);
    let table_bytes = total * model.joint_actions as u64 * 4;
    let fits = |extra: u64| needed + extra <= config.max_bytes;
    let fly_moves: usize = if scenario.rules().fly_moves == pursuit_env::FlyMoves::UniformFive {
        5
    } else {
        4
    };
    let prefer_table = model.joint_actions >= fly_moves.pow(scenario.flies() as u32);
    let (use_matrix, use_table) = if fits(matrix_bytes + table_bytes) {
        (true, true)
    } else if prefer_table {
        (!fits(table_bytes) && fits(matrix_bytes), fits(table_bytes))
    } else {
        (fits(matrix_bytes), !fits(matrix_bytes) && fits(table_bytes))
    };
    let matrix = use_matrix.then(|| FlyMatrix::new(&model, &live));
    let post = use_table.then(|| post_table(&model, &live));
    let bytes = needed
        + matrix.as_ref().map_or(0, FlyMatrix::bytes)
        + if use_table { table_bytes } else { 0 };

    let mut v = vec![0.0; total as usize];
    let mut w = vec![0.0; total as usize];
    let mut layer_sweeps = Vec::new();
    let mut residual = 0.0f64;
    let tables = Tables {
        live: &live,
        post: post.as_deref(),
        matrix: matrix.as_ref(),
    };
    let layers = model.space.layers.len();
    for (index, layer) in model.space.layers.iter().enumerate() {
        let mut on_sweep = |sweep, residual| {
            progress(SolveProgress {
                layer: index,
                layers,
                sweep,
                residual,
            });
        };
        let (sweeps, delta) = solve_layer(
            &model,
            layer,
            &tables,
            &mut v,
            &mut w,
            config,
            &mut on_sweep,
        )?;
        layer_sweeps.push(sweeps);
        residual = residual.max(delta);
    }
    let (greedy, greedy_post) = greedy_table(&model, &tables, &w);
    drop((w, post, matrix));
    let ([mean], resets) = model.space.reset_mean(|s| [v[s as usize]]);
    Ok(Solution {
        scenario: *scenario,
        symmetry: config.symmetry,
        mean_over_resets: mean,
        mean_upper_bound: mean / (1.0 - residual),
        residual,
        sweeps: layer_sweeps.iter().sum(),
        layer_sweeps,
        seconds: start.elapsed().as_secs_f64(),
        states,
        resets,
        bytes,
        solved: Arc::new(Solved {
            model,
            v,
            live,
            greedy,
            greedy_post,
        }),
    })
}
