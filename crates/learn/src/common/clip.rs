//! Global gradient-norm clipping: the norm is taken over *all* of a
//! module's parameter gradients together and every gradient is scaled by
//! the same factor, as in PyTorch's `clip_grad_norm_` (which the MAPPO
//! reference uses). Burn's own `GradientClipping::Norm` clips each tensor
//! on its own, which changes the update's direction.

use burn::module::{Module, ModuleVisitor, Param, ParamId};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;

/// Scales the gradients of `module`'s parameters in `grads` so that their
/// joint L2 norm is at most `max_norm`; returns the norm before clipping.
/// `max_norm = 0` only measures. Gradients of other modules in `grads` are
/// left alone, so a network's parts can be clipped separately.
pub fn clip_global_norm<M: Module>(module: &M, grads: &mut GradientsParams, max_norm: f32) -> f32 {
    let mut squares = SquaredNorms {
        grads,
        sums: Vec::new(),
    };
    module.visit(&mut squares);
    if squares.sums.is_empty() {
        return 0.0;
    }
    let norm = Tensor::cat(squares.sums, 0)
        .sum()
        .sqrt()
        .into_scalar::<f32>();
    if max_norm > 0.0 && norm > max_norm {
        let factor = max_norm / (norm + 1e-6);
        module.visit(&mut Scale { grads, factor });
    }
    norm
}

struct SquaredNorms<'a> {
    grads: &'a GradientsParams,
    sums: Vec<Tensor<1>>,
}

impl ModuleVisitor for SquaredNorms<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(grad) = self.grads.get::<D>(param.id) {
            self.sums.push(grad.square().sum());
        }
    }
}

struct Scale<'a> {
    grads: &'a mut GradientsParams,
    factor: f32,
}

impl ModuleVisitor for Scale<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let id: ParamId = param.id;
        if let Some(grad) = self.grads.remove::<D>(id) {
            self.grads.register(id, grad.mul_scalar(self.factor));
        }
    }
}
