//! Adam with its moments on the host and one fused pass per parameter.
//!
//! Burn's `Adam` updates a parameter in about a dozen element-wise tensor
//! operations, each a pass of its own over the parameter (burn-flex runs the
//! scalar ones as SSE loops). On the small networks trained here that was a
//! fifth of a MAPPO training and a tenth of a DQN one (`perf`;
//! `docs/DECISIONS.md`, "The default grid", 2026-12-21).
//! [`Adam`] does the same arithmetic in one loop over host vectors: the
//! first and second moments stay on the host between steps, and the
//! parameter and its gradient are read once and the parameter written once.
//!
//! It is Burn's update to the bit, not an approximation of it. Each element
//! goes through the same `f32` operations in the same order as Burn 0.22's
//! `AdaptiveMomentum::transform` followed by `Adam::step`, and every one of
//! them (`+`, `-`, `×`, `/`, `sqrt`) is correctly rounded whatever the
//! kernel, so the result does not depend on how a backend vectorises them:
//!
//! ```text
//! m ← m·β₁ + g·(1 − β₁)                (first step: m ← g·(1 − β₁))
//! v ← v·β₂ + (g·g)·(1 − β₂)            (first step: v ← (g·g)·(1 − β₂))
//! c₂ = √(1 − β₂ᵗ),  c = c₂ / (1 − β₁ᵗ)
//! θ ← θ − ((m·c) / (√v + ε·c₂))·lr
//! ```
//!
//! The learning rate is an `f64` in Burn's API and multiplies an `f32`
//! tensor as `lr as f32`, so it does here. A test checks the bits against
//! Burn's optimizer on both backends.

use std::collections::HashMap;

use burn::module::{Module, ModuleMapper, Param, ParamId};
use burn::optim::GradientsParams;
use burn::tensor::{Tensor, TensorData};

use crate::common::backend::host;

/// Burn's default `β₁`.
const BETA_1: f32 = 0.9;
/// Burn's default `β₂`.
const BETA_2: f32 = 0.999;

/// The Adam optimiser (no weight decay, no AMSGrad) of Burn's
/// `AdamConfig::new().with_epsilon(epsilon)`, computed on the host.
#[derive(Debug, Clone)]
pub struct Adam {
    epsilon: f32,
    moments: HashMap<ParamId, Moments>,
}

/// One parameter's optimiser state.
#[derive(Debug, Clone)]
struct Moments {
    /// Steps taken, `t` in the bias corrections.
    time: i32,
    first: Vec<f32>,
    second: Vec<f32>,
}

impl Adam {
    /// Adam with `β₁ = 0.9`, `β₂ = 0.999` and this `ε` (Burn's default is 1e-5).
    pub fn new(epsilon: f32) -> Adam {
        Adam {
            epsilon,
            moments: HashMap::new(),
        }
    }

    /// One step of every parameter of `module` that has a gradient in
    /// `grads`, at learning rate `lr`; parameters without one are left as
    /// they are, as Burn's `ModuleOptimizer::step` leaves them.
    pub fn step<M: Module>(&mut self, lr: f64, module: M, mut grads: GradientsParams) -> M {
        module.map(&mut Update {
            adam: self,
            grads: &mut grads,
            lr: lr as f32,
        })
    }

    /// [`Adam::step`] of one parameter held on the host: `theta` is the
    /// parameter `id`'s value, updated in place with its gradient `grad`.
    /// The same moments and bits as a step of the module holding it.
    pub(crate) fn step_host(&mut self, lr: f64, id: ParamId, theta: &mut [f32], grad: &[f32]) {
        let epsilon = self.epsilon;
        self.moments_of(id, theta.len())
            .update(theta, grad, lr as f32, epsilon);
    }

    fn moments_of(&mut self, id: ParamId, len: usize) -> &mut Moments {
        self.moments.entry(id).or_insert_with(|| Moments {
            time: 0,
            first: vec![0.0; len],
            second: vec![0.0; len],
        })
    }
}

struct Update<'a> {
    adam: &'a mut Adam,
    grads: &'a mut GradientsParams,
    lr: f32,
}

impl ModuleMapper for Update<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, tensor, mapper) = param.consume();
        let Some(grad) = self.grads.remove::<D>(id) else {
            return Param::from_mapped_value(id, tensor, mapper);
        };
        let require_grad = tensor.is_require_grad();
        let inner = tensor.inner();
        let (shape, device) = (inner.shape(), inner.device());
        let mut theta = host(inner);
        let grad = host(grad);
        let epsilon = self.adam.epsilon;
        self.adam
            .moments_of(id, theta.len())
            .update(&mut theta, &grad, self.lr, epsilon);
        let mut updated =
            Tensor::from_inner(Tensor::from_data(TensorData::new(theta, shape), &device));
        if require_grad {
            updated = updated.require_grad();
        }
        Param::from_mapped_value(id, updated, mapper)
    }
}

impl Moments {
    /// Burn's arithmetic, element by element (see the module's documentation).
    fn update(&mut self, theta: &mut [f32], grad: &[f32], lr: f32, epsilon: f32) {
        assert_eq!(theta.len(), grad.len(), "a parameter and its gradient");
        assert_eq!(theta.len(), self.first.len(), "a parameter and its moments");
        let first_step = self.time == 0;
        self.time += 1;
        let correction_2 = (1.0 - BETA_2.powi(self.time)).sqrt();
        let factor = correction_2 / (1.0 - BETA_1.powi(self.time));
        let shift = epsilon * correction_2;
        pass(
            theta,
            grad,
            &mut self.first,
            &mut self.second,
            Constants {
                first_step,
                factor,
                shift,
                lr,
            },
        );
    }
}

/// What one step's pass needs besides the vectors.
#[derive(Clone, Copy)]
struct Constants {
    first_step: bool,
    factor: f32,
    shift: f32,
    lr: f32,
}

/// The step's arithmetic over every element, compiled for AVX2 as well and
/// chosen at run time (the same bits either way: no operation here is
/// contracted or approximated). One loop per kind of step, with the branch
/// outside it so that it vectorises, and one pass over the four vectors,
/// which together outgrow the L2 cache of a larger network.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn pass(theta: &mut [f32], grad: &[f32], first: &mut [f32], second: &mut [f32], k: Constants) {
    let (take_1, take_2) = (1.0 - BETA_1, 1.0 - BETA_2);
    let elements = theta
        .iter_mut()
        .zip(grad)
        .zip(first.iter_mut().zip(second.iter_mut()));
    let apply = |theta: &mut f32, m: f32, v: f32| {
        *theta -= ((m * k.factor) / (v.sqrt() + k.shift)) * k.lr;
    };
    if k.first_step {
        for ((theta, &g), (m, v)) in elements {
            *m = g * take_1;
            *v = (g * g) * take_2;
            apply(theta, *m, *v);
        }
    } else {
        for ((theta, &g), (m, v)) in elements {
            *m = *m * BETA_1 + g * take_1;
            *v = *v * BETA_2 + (g * g) * take_2;
            apply(theta, *m, *v);
        }
    }
}

#[cfg(test)]
mod tests {
    use burn::module::{Module, Param};
    use burn::optim::{AdamConfig, GradientsParams};
    use burn::tensor::{Device, Distribution, Tensor};

    use super::Adam;
    use crate::common::backend::{Backend, host};

    #[derive(Module, Debug)]
    struct Pair {
        matrix: Param<Tensor<2>>,
        vector: Param<Tensor<1>>,
        /// Gets no gradient: left alone by both optimisers.
        frozen: Param<Tensor<1>>,
    }

    fn pair(device: &Device) -> Pair {
        let init =
            |shape: [usize; 2]| Tensor::<2>::random(shape, Distribution::Normal(0.0, 1.0), device);
        Pair {
            matrix: Param::from_tensor(init([7, 5]).require_grad()),
            vector: Param::from_tensor(init([1, 9]).reshape([9]).require_grad()),
            frozen: Param::from_tensor(init([1, 3]).reshape([3]).require_grad()),
        }
    }

    fn bits(pair: &Pair) -> Vec<u32> {
        [
            host(pair.matrix.val()),
            host(pair.vector.val()),
            host(pair.frozen.val()),
        ]
        .concat()
        .iter()
        .map(|x| x.to_bits())
        .collect()
    }

    /// Gradients of a loss whose scale changes from step to step, so that
    /// both moments and the bias corrections are exercised.
    fn grads(pair: &Pair, step: usize) -> GradientsParams {
        let scale = [1.0, 1e-3, 40.0, 0.5, 1e-6, 3.0][step % 6];
        let loss = pair.matrix.val().powi_scalar(3).sum().mul_scalar(scale)
            + pair.vector.val().exp().sum().mul_scalar(-scale);
        GradientsParams::from_grads(loss.backward(), pair)
    }

    /// The same model stepped by Burn's `Adam` and by ours, twelve times,
    /// has the same bits after every step, on every backend.
    #[test]
    fn the_host_adam_is_burns_adam_to_the_bit() {
        for backend in Backend::ALL {
            let device = backend.device().autodiff();
            let start = pair(&device);
            let mut burn_optim = AdamConfig::new().with_epsilon(1e-5).init();
            let mut ours = Adam::new(1e-5);
            let (mut a, mut b) = (start.clone(), start);
            for step in 0..12 {
                let lr = [3e-4, 5e-4, 1e-2][step % 3];
                a = burn_optim.step(lr, a.clone(), grads(&a, step));
                b = ours.step(lr, b.clone(), grads(&b, step));
                assert_eq!(bits(&a), bits(&b), "{backend:?}, after step {step}");
            }
            assert!(a.matrix.val().is_require_grad() && b.matrix.val().is_require_grad());
        }
    }
}
