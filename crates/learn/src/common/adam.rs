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
use burn::tensor::Tensor;

use crate::common::backend::{host, refilled};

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
    /// Scratch for [`pass`]: which elements are risky this step.
    risky: Vec<u8>,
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
            risky: Vec::with_capacity(len),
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
        let mut theta = host(tensor.clone().inner());
        let grad = host(grad);
        let epsilon = self.adam.epsilon;
        self.adam
            .moments_of(id, theta.len())
            .update(&mut theta, &grad, self.lr, epsilon);
        Param::from_mapped_value(id, refilled(tensor, theta), mapper)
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
            &mut self.risky,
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
/// contracted or approximated), in vector loops over the four vectors.
///
/// After the first step, elements that could meet a subnormal number
/// ([`risky`]) are left out of the vector loop and stepped one by one by
/// [`step_one`], the same bits without the processor's slow path. The first
/// moment of a weight whose gradient stays zero (a dead ReLU unit) decays by
/// `β₁` a step through the subnormal range, and an x86 core takes a
/// microcode assist of the order of a hundred cycles for an operation that
/// reads or writes a subnormal. In the two largest layers of MAPPO's
/// actors at 4 × 10, 3.5% of the first moments were subnormal after 30,000
/// steps; a loop of this arithmetic over 43,000 elements with 3.5% of them
/// so ran 9 times slower than with none, and this pass twice as fast as
/// that loop (`docs/DECISIONS.md`, "The default grid").
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn pass(
    theta: &mut [f32],
    grad: &[f32],
    first: &mut [f32],
    second: &mut [f32],
    flags: &mut Vec<u8>,
    k: Constants,
) {
    if k.first_step {
        let elements = theta
            .iter_mut()
            .zip(grad)
            .zip(first.iter_mut().zip(second.iter_mut()));
        for ((theta, &g), (m, v)) in elements {
            *m = g * TAKE_1;
            *v = (g * g) * TAKE_2;
            apply(theta, *m, *v, k);
        }
        return;
    }
    // Runs of elements that meet no subnormal go through the vector loop;
    // between them, each risky element through `step_one`. Which are risky
    // is found first (a vector loop too), then looked for a word at a time.
    let negligible = Negligible::new(k);
    flags.clear();
    flags.extend(
        first
            .iter()
            .zip(second.iter())
            .zip(grad)
            .map(|((&m, &v), &g)| u8::from(risky(m, v, g))),
    );
    let mut run = 0;
    for (w, word) in flags.chunks(WORD).enumerate() {
        if word.iter().fold(0, |any, &f| any | f) == 0 {
            continue;
        }
        for (l, _) in word.iter().enumerate().filter(|(_, f)| **f != 0) {
            let i = w * WORD + l;
            plain(
                &mut theta[run..i],
                &grad[run..i],
                &mut first[run..i],
                &mut second[run..i],
                k,
            );
            step_one(
                &mut theta[i],
                grad[i],
                &mut first[i],
                &mut second[i],
                k,
                negligible,
            );
            run = i + 1;
        }
    }
    plain(
        &mut theta[run..],
        &grad[run..],
        &mut first[run..],
        &mut second[run..],
        k,
    );
}

/// Elements per word of [`pass`]'s search for risky elements.
const WORD: usize = 32;

/// The step of elements that meet no subnormal, after the first: the
/// vector loop.
#[inline(always)]
fn plain(theta: &mut [f32], grad: &[f32], first: &mut [f32], second: &mut [f32], k: Constants) {
    let elements = theta
        .iter_mut()
        .zip(grad)
        .zip(first.iter_mut().zip(second.iter_mut()));
    for ((theta, &g), (m, v)) in elements {
        step_plain(theta, g, m, v, k);
    }
}

/// One element's step after the first: the moments, then [`apply`].
#[inline(always)]
fn step_plain(theta: &mut f32, g: f32, m: &mut f32, v: &mut f32, k: Constants) {
    *m = *m * BETA_1 + g * TAKE_1;
    *v = *v * BETA_2 + (g * g) * TAKE_2;
    apply(theta, *m, *v, k);
}

/// The parameter's update from its new moments.
#[inline(always)]
fn apply(theta: &mut f32, m: f32, v: f32, k: Constants) {
    *theta -= ((m * k.factor) / (v.sqrt() + k.shift)) * k.lr;
}

/// `1 − β₁` and `1 − β₂`, as `f32` computes them.
const TAKE_1: f32 = 1.0 - BETA_1;
const TAKE_2: f32 = 1.0 - BETA_2;

/// Below this magnitude a moment is "tiny" (`2⁻¹⁰⁰`): products from it may
/// reach the subnormal range.
const TINY: f32 = f32::from_bits(27 << 23);
/// Below this magnitude a gradient is tiny (`2⁻⁵⁰`): its square's share of
/// the second moment may be subnormal.
const TINY_GRAD: f32 = f32::from_bits(77 << 23);

/// Whether the step of an element with moments `m`, `v` and gradient `g`
/// could meet a subnormal number: a non-zero moment or gradient that is
/// tiny (or subnormal already). Only a question of speed: the vector loop
/// and [`step_one`] compute the same bits.
#[inline(always)]
fn risky(m: f32, v: f32, g: f32) -> bool {
    // `|x| − 1 < bound − 1` in integers: non-zero and below the bound.
    let tiny =
        |x: f32, bound: f32| (x.to_bits() & 0x7fff_ffff).wrapping_sub(1) < bound.to_bits() - 1;
    tiny(m, TINY) | tiny(v, TINY) | tiny(g, TINY_GRAD)
}

/// One element's step, the bits of the vector loop's arithmetic. Where the
/// gradient is zero and the first moment tiny (the dead unit's case) it
/// computes them without a subnormal operand in the processor: the
/// moments' products with [`mul_tiny`], and the parameter is left as it
/// is where the update is certainly below half its last place
/// ([`Negligible`]). Everything else goes through the plain arithmetic.
fn step_one(
    theta: &mut f32,
    g: f32,
    m: &mut f32,
    v: &mut f32,
    k: Constants,
    negligible: Negligible,
) {
    // Magnitudes compared as integers: a floating-point comparison with a
    // subnormal operand may take the slow path too.
    let magnitude = |x: f32| x.to_bits() & 0x7fff_ffff;
    if magnitude(g) == 0 && magnitude(*m) < TINY.to_bits() {
        // `g · (1 − β₁)` and `(g · g) · (1 − β₂)` are zeros of `g`'s sign
        // and `+0`: adding them changes only the sign of a zero.
        let m1 = plus_zero(mul_tiny(*m, BETA_1), g * TAKE_1);
        let v1 = if magnitude(*v) < TINY.to_bits() {
            mul_tiny(*v, BETA_2)
        } else {
            *v * BETA_2
        };
        let v1 = plus_zero(v1, (g * g) * TAKE_2);
        (*m, *v) = (m1, v1);
        if !negligible.of(*theta) {
            apply(theta, m1, v1, k);
        }
    } else {
        step_plain(theta, g, m, v, k);
    }
}

/// `a + z` for a zero `z`: `a` unless `a` is a zero too, then `−0` only if
/// both are (round to nearest).
#[inline(always)]
fn plus_zero(a: f32, z: f32) -> f32 {
    if a.to_bits() & 0x7fff_ffff == 0 {
        f32::from_bits(a.to_bits() & z.to_bits())
    } else {
        a
    }
}

/// `x · k` rounded to nearest, even on ties, as the processor's `f32`
/// product, for `|x| < 2⁻¹⁰⁰` and a normal `k` in `(0, 1)` (`β₁`, `β₂`):
/// where the product lies below `2⁻¹²⁵`, where `f32` values are the
/// multiples of `2⁻¹⁴⁹`, it is rounded in integers from the exact product
/// of the significands; above, both operands and the result are normal and
/// the processor's product is taken.
fn mul_tiny(x: f32, k: f32) -> f32 {
    let (xb, kb) = (x.to_bits(), k.to_bits());
    let (sign, x_exp, x_frac) = (xb & 0x8000_0000, (xb >> 23) & 0xff, xb & 0x7f_ffff);
    // `x = x_sig · 2^x_pow`, `k = k_sig · 2^k_pow`, significands as integers.
    let (x_sig, x_pow) = match x_exp {
        0 => (u64::from(x_frac), -149),
        e => (u64::from(x_frac | 0x80_0000), e as i32 - 150),
    };
    let k_sig = u64::from(kb & 0x7f_ffff | 0x80_0000);
    let k_pow = ((kb >> 23) & 0xff) as i32 - 150;
    // The exact product `x_sig · k_sig · 2^(x_pow + k_pow)` in units of `2⁻¹⁴⁹`.
    let product = x_sig * k_sig;
    let shift = -(x_pow + k_pow + 149);
    if shift <= 0 {
        // At least `2²³ · 2²³` units: far above `2⁻¹²⁵`.
        return x * k;
    }
    let (units, rest) = (product >> shift, product & ((1 << shift) - 1));
    let half = 1u64 << (shift - 1);
    let units = units + u64::from(rest > half || (rest == half && units & 1 == 1));
    if units >= 1 << 24 {
        return x * k;
    }
    // Below `2²⁴` units the bits of the value are the units (a subnormal,
    // or a normal of the lowest binade, whose exponent field is the 24th bit).
    f32::from_bits(sign | units as u32)
}

/// Which parameters an update from a tiny first moment leaves unchanged:
/// `|Δ| ≤ 2⁻¹⁰⁰ · factor / shift · lr`, with room for the rounding of its
/// three operations (relative `2⁻²⁴` each, and `2⁻¹⁴⁹` absolute where a
/// result is subnormal), is below half the last place of every normal
/// parameter of biased exponent at least `exponent`, whose `θ − Δ` then
/// rounds to `θ`.
#[derive(Clone, Copy)]
struct Negligible {
    exponent: u32,
}

impl Negligible {
    fn new(k: Constants) -> Negligible {
        let (factor, shift, lr) = (f64::from(k.factor), f64::from(k.shift), f64::from(k.lr));
        // `fl(√v + shift) ≥ shift`; each rounding at most `2⁻²⁴` relative
        // or `2⁻¹⁴⁹` absolute (the margins below cover both).
        let unit = 2f64.powi(-149);
        let quotient = (f64::from(TINY) * factor.abs() + unit) / shift * 1.0001 + unit;
        let bound = quotient * lr.abs() * 1.0001 + unit;
        // Half the last place of a normal `θ` of biased exponent `e` is
        // `2^(e − 151)`: the least `e` with `2^(e − 151) > bound`.
        let exponent = if bound.is_finite() && shift > 0.0 {
            (bound.log2().floor() + 152.0).max(1.0) as u32
        } else {
            u32::MAX
        };
        Negligible { exponent }
    }

    /// Whether `θ − Δ` is `θ` for every such update `Δ`.
    fn of(self, theta: f32) -> bool {
        let e = (theta.to_bits() >> 23) & 0xff;
        e >= self.exponent && e < 0xff
    }
}

#[cfg(test)]
mod tests {
    use burn::module::{Module, Param};
    use rand::{Rng, SeedableRng};

    use super::{BETA_1, BETA_2, Constants, TAKE_1, TAKE_2, mul_tiny, pass};
    use pursuit_env::SimRng;

    /// `mul_tiny` is the processor's product on every subnormal `x`, both
    /// signs, and on a sample of the normal ones below `2⁻¹⁰⁰`, by `β₁`,
    /// by `β₂` and by `0.75`, whose products include ties to an even and to
    /// an odd neighbour (with `β₁` and `β₂` every tie lies above an odd one).
    #[test]
    fn mul_tiny_is_the_processors_product() {
        for k in [BETA_1, BETA_2, 0.75] {
            for frac in 0..1u32 << 23 {
                for sign in [0, 0x8000_0000] {
                    let x = f32::from_bits(sign | frac);
                    assert_eq!(mul_tiny(x, k).to_bits(), (x * k).to_bits(), "{x:e} · {k}");
                }
            }
            for exponent in 1..27u32 {
                for frac in (0..1u32 << 23).step_by(89) {
                    let x = f32::from_bits(exponent << 23 | frac);
                    assert_eq!(mul_tiny(x, k).to_bits(), (x * k).to_bits(), "{x:e} · {k}");
                }
            }
        }
    }

    /// The element-wise step as it was written before the subnormal
    /// handling: what `pass` must compute, bit for bit.
    fn plain(theta: &mut [f32], grad: &[f32], first: &mut [f32], second: &mut [f32], k: Constants) {
        for i in 0..theta.len() {
            let g = grad[i];
            if k.first_step {
                first[i] = g * TAKE_1;
                second[i] = (g * g) * TAKE_2;
            } else {
                first[i] = first[i] * BETA_1 + g * TAKE_1;
                second[i] = second[i] * BETA_2 + (g * g) * TAKE_2;
            }
            theta[i] -= ((first[i] * k.factor) / (second[i].sqrt() + k.shift)) * k.lr;
        }
    }

    /// `pass` against the plain loop over 60 steps of elements whose
    /// gradients, moments and parameters are zeros of both signs, subnormal,
    /// tiny, ordinary or large, with the gradient zero in most steps (so
    /// that moments decay through the subnormal range): the same bits
    /// after every step, for several lengths (blocks and a remainder).
    #[test]
    fn the_pass_is_the_plain_arithmetic_to_the_bit() {
        let mut rng = SimRng::seed_from_u64(8);
        let special = |rng: &mut SimRng| -> f32 {
            let magnitude = match rng.random_range(0..8) {
                0 => 0.0,
                1 => f32::from_bits(rng.random_range(1..1 << 23)),
                2 => f32::from_bits(rng.random_range(1 << 23..27 << 23)),
                3 => f32::from_bits(rng.random_range(27 << 23..77 << 23)),
                4 => 1e-3 * rng.random::<f32>(),
                5 => rng.random::<f32>(),
                6 => 1e3 * rng.random::<f32>(),
                _ => f32::MIN_POSITIVE,
            };
            if rng.random::<bool>() {
                -magnitude
            } else {
                magnitude
            }
        };
        for len in [1, 8, 13, 1000] {
            let mut theta: Vec<f32> = (0..len).map(|_| special(&mut rng)).collect();
            let mut first: Vec<f32> = (0..len).map(|_| special(&mut rng)).collect();
            let mut second: Vec<f32> = (0..len).map(|_| special(&mut rng).abs()).collect();
            let (mut t2, mut m2, mut v2) = (theta.clone(), first.clone(), second.clone());
            for step in 0..60 {
                let grad: Vec<f32> = (0..len)
                    .map(|_| {
                        if rng.random_range(0..4) == 0 {
                            special(&mut rng)
                        } else {
                            [0.0, -0.0][rng.random_range(0..2)]
                        }
                    })
                    .collect();
                let time = step + 1;
                let correction_2 = (1.0 - BETA_2.powi(time)).sqrt();
                let k = Constants {
                    first_step: step == 0,
                    factor: correction_2 / (1.0 - BETA_1.powi(time)),
                    shift: [1e-5, 1e-8, 1e-30][step as usize % 3] * correction_2,
                    lr: [3e-4, 1e-2, 1e-30][step as usize % 3],
                };
                pass(
                    &mut theta,
                    &grad,
                    &mut first,
                    &mut second,
                    &mut Vec::new(),
                    k,
                );
                plain(&mut t2, &grad, &mut m2, &mut v2, k);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(&first),
                    bits(&m2),
                    "first moments, {len} elements, step {step}"
                );
                assert_eq!(
                    bits(&second),
                    bits(&v2),
                    "second moments, {len} elements, step {step}"
                );
                assert_eq!(
                    bits(&theta),
                    bits(&t2),
                    "parameters, {len} elements, step {step}"
                );
            }
        }
    }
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
