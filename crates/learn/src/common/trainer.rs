//! A network whose parameters stay on the host while it trains: the forward
//! and backward passes read them there ([`common::gradient`](super::gradient)),
//! and the clipping and the Adam step update them there, so that Burn's
//! copy of the network is written once, when someone needs it, instead of
//! after every gradient step.
//!
//! With the gradient on the host, what was left of Burn in a step was
//! bookkeeping: copying every weight out of Burn for the next step's host
//! network (and into dense's panels), the gradients into Burn tensors for
//! the clipping, and the parameters and gradients out of Burn and back for
//! Adam. `perf` of a MAPPO training at 4 × 10 put 8% of it in the first
//! and 3% in the last (`docs/DECISIONS.md`, "The default grid").
//!
//! The bits are those of the step through Burn: the joint norm is Burn's
//! own (`square`, `sum` per parameter in the module's order, then `cat`,
//! `sum` and `sqrt`, on the same backend), the scaling is one `f32` product
//! per element as burn-flex's `mul_scalar`, and the step is
//! [`Adam::step_host`], the same moments as [`Adam::step`] keyed by the
//! same parameter ids. A test trains with both and compares the bits.

use burn::module::{Module, ModuleMapper, Param, ParamId};
use burn::tensor::{Device, Tensor, TensorData};

use super::adam::Adam;
use super::backend::refilled;
use super::gradient::HostGrads;
use super::inference::{HostSlotMlp, forward_either};
use super::network::SlotMlp;

/// A [`SlotMlp`]'s parameters on the host between snapshots into Burn; see
/// the module documentation.
#[derive(Clone, Debug)]
pub(crate) struct HostTrainer {
    host: HostSlotMlp,
    /// The parameters' ids in the module's visiting order: the encoder's
    /// weight, then each layer's weight and bias (the order of
    /// [`HostSlotMlp::params`] and of the gradients' norm).
    ids: Vec<ParamId>,
}

impl HostTrainer {
    /// `net`'s parameters on the host, or `None` where there is no host
    /// network for it ([`HostSlotMlp::new`]).
    pub(crate) fn new(net: &SlotMlp) -> Option<HostTrainer> {
        let host = HostSlotMlp::new(&net.valid())?;
        let mut ids = Vec::with_capacity(1 + 2 * net.mlp.layers.len());
        ids.extend(net.slots.iter().map(|slots| slots.weight.id));
        for layer in &net.mlp.layers {
            ids.extend([layer.weight.id, layer.bias.id]);
        }
        Some(HostTrainer { host, ids })
    }

    /// The network as it stands, for its forward and backward passes.
    pub(crate) fn host(&self) -> &HostSlotMlp {
        &self.host
    }

    /// One optimiser step: `grads` scaled to a joint L2 norm of at most
    /// `max_norm` (0: not clipped) as [`clip_global_norm`](super::clip::clip_global_norm)
    /// scales them, the norm computed on `device` (where Burn would hold
    /// the gradients), then `optim`'s step at `lr`.
    pub(crate) fn step(
        &mut self,
        grads: HostGrads,
        max_norm: f32,
        lr: f64,
        optim: &mut Adam,
        device: &Device,
    ) {
        let mut grads = grads.into_ordered();
        assert_eq!(grads.len(), self.ids.len(), "one gradient per parameter");
        let norm = joint_norm(&grads, device);
        if max_norm > 0.0 && norm > max_norm {
            let factor = max_norm / (norm + 1e-6);
            for value in grads.iter_mut().flatten() {
                *value *= factor;
            }
        }
        for ((&id, theta), grad) in self.ids.iter().zip(self.host.params_mut()).zip(&grads) {
            optim.step_host(lr, id, theta, grad);
        }
        self.host.refresh_panels();
    }

    /// `net` (the network this trainer was made from, or a snapshot of it)
    /// with the host's values: the same parameter ids, devices and
    /// gradient requirements.
    pub(crate) fn write(&self, net: SlotMlp) -> SlotMlp {
        net.map(&mut Write {
            ids: &self.ids,
            values: self.host.params().collect(),
            next: 0,
        })
    }
}

/// Burn's joint L2 norm of `grads` on `device`, as
/// [`clip_global_norm`](super::clip::clip_global_norm) computes it.
fn joint_norm(grads: &[Vec<f32>], device: &Device) -> f32 {
    let sums = grads
        .iter()
        .map(|g| {
            Tensor::<1>::from_data(TensorData::new(g.clone(), [g.len()]), device)
                .square()
                .sum()
        })
        .collect();
    Tensor::cat(sums, 0).sum().sqrt().into_scalar::<f32>()
}

/// Replaces each parameter's value by the host's, in visiting order.
struct Write<'a> {
    ids: &'a [ParamId],
    values: Vec<&'a Vec<f32>>,
    next: usize,
}

impl ModuleMapper for Write<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, tensor, mapper) = param.consume();
        let k = self.next;
        self.next += 1;
        assert_eq!(id, self.ids[k], "the parameters of the trainer's network");
        Param::from_mapped_value(id, refilled(tensor, self.values[k].to_vec()), mapper)
    }
}

/// A network trained step by step for a whole run: on the host where a
/// [`HostTrainer`] takes it, with Burn's copy written only when someone
/// asks for it ([`Trained::net`]).
#[derive(Debug)]
pub(crate) struct Trained {
    net: SlotMlp,
    trainer: Option<HostTrainer>,
    /// Whether the trainer holds values that `net` does not have yet.
    stale: bool,
}

impl Trained {
    /// `net`, with its parameters on the host where [`HostTrainer::new`] takes them.
    pub(crate) fn new(net: SlotMlp) -> Trained {
        Trained {
            trainer: HostTrainer::new(&net),
            net,
            stale: false,
        }
    }

    /// The network's outputs for `obs` `[G, rows, len]` (`dims`), as it
    /// stands: on the host where it is there, through Burn on `device`
    /// otherwise ([`forward_either`]).
    pub(crate) fn forward(&self, obs: &[f32], dims: [usize; 3], device: &Device) -> Vec<f32> {
        match &self.trainer {
            Some(trainer) => trainer.host.forward(obs, dims[1]),
            // Without a trainer Burn's copy is never stale.
            None => forward_either(&self.net.valid(), None, obs, dims, device),
        }
    }

    /// The trainer, for a step on the host over `rows` rows per group,
    /// where the host trains such a batch ([`HostSlotMlp::trains`]);
    /// Burn's copy is stale from then on.
    pub(crate) fn trainer_for(&mut self, rows: usize) -> Option<&mut HostTrainer> {
        let trainer = self.trainer.as_mut().filter(|t| t.host.trains(rows))?;
        self.stale = true;
        Some(trainer)
    }

    /// Burn's copy of the network as it stands.
    pub(crate) fn net(&mut self) -> &SlotMlp {
        if self.stale {
            let trainer = self.trainer.as_ref().expect("stale only with a trainer");
            self.net = trainer.write(self.net.clone());
            self.stale = false;
        }
        &self.net
    }

    /// Replaces the network by `net`, the result of a step through Burn.
    pub(crate) fn replace(&mut self, net: SlotMlp) {
        *self = Trained::new(net);
    }
}

#[cfg(test)]
mod tests {
    use burn::module::Module;
    use burn::optim::GradientsParams;
    use burn::tensor::{Device, Tensor, TensorData};
    use rand::{Rng, SeedableRng};

    use super::HostTrainer;
    use crate::common::adam::Adam;
    use crate::common::backend::{Backend, host};
    use crate::common::clip::clip_global_norm;
    use crate::common::gradient::tests::DQN_LAYOUT;
    use crate::common::network::{Activation, BankShape, SlotMlp};
    use pursuit_env::SimRng;

    fn uniform(rng: &mut SimRng, n: usize) -> Vec<f32> {
        (0..n).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect()
    }

    /// Every parameter's bits, in the module's order.
    fn bits(net: &SlotMlp) -> Vec<u32> {
        let mut values = Vec::new();
        values.extend(net.slots.iter().map(|s| host(s.weight.val())));
        for layer in &net.mlp.layers {
            values.extend([host(layer.weight.val()), host(layer.bias.val())]);
        }
        values.concat().iter().map(|x| x.to_bits()).collect()
    }

    /// Fails at the first differing value, naming it.
    fn same_bits(ours: &[u32], burns: &[u32], what: &str) {
        assert_eq!(ours.len(), burns.len(), "{what}: lengths");
        if let Some(i) = ours.iter().zip(burns).position(|(a, b)| a != b) {
            let (a, b) = (f32::from_bits(ours[i]), f32::from_bits(burns[i]));
            panic!("{what}: value {i} is {a:e} on the host and {b:e} through Burn");
        }
    }

    /// Eight steps on DQN's shape at 4 × 10, through Burn (its autodiff,
    /// `GradientsParams`, `clip_global_norm`, `Adam::step`) and through a
    /// [`HostTrainer`], with the norm above the clipping threshold in some
    /// steps and below it in others: the parameters have the same bits
    /// after every step, and so has the host's forward pass (its panels).
    #[test]
    fn a_host_step_is_a_burn_step_to_the_bit() {
        if !super::super::inference::fma_kernels() {
            eprintln!("no AVX2 and FMA here: the host trainer is not used");
            return;
        }
        let device: Device = Backend::Flex.device();
        let train = device.clone().autodiff();
        let mut rng = SimRng::seed_from_u64(5);
        let layout = DQN_LAYOUT;
        let (groups, rows, output, len) = (4, 128, 5, layout.len());
        let shape = BankShape {
            groups,
            input: layout.head + layout.tail + 32,
            hidden: vec![64, 64],
            output,
            activation: Activation::Relu,
        };
        let mut burn_net = SlotMlp::init(Some((layout, 32)), &shape, 1.0, &mut rng, &train);
        let mut trainer = HostTrainer::new(&burn_net).expect("a supported network");
        let host_net = burn_net.clone();
        let (mut burn_adam, mut host_adam) = (Adam::new(1e-5), Adam::new(1e-5));
        let mut clipped = 0;
        for step in 0..8 {
            let obs = uniform(&mut rng, groups * rows * len);
            let scale = [1.0, 1e-4][step % 2];
            let upstream: Vec<f32> = uniform(&mut rng, groups * rows * output)
                .iter()
                .map(|g| g * scale)
                .collect();
            let (max_norm, lr) = (0.5, [3e-4, 1e-2][step % 2]);

            let input =
                Tensor::<3>::from_data(TensorData::new(obs.clone(), [groups, rows, len]), &train);
            let slope = Tensor::<3>::from_data(
                TensorData::new(upstream.clone(), [groups, rows, output]),
                &train,
            );
            let backward = (burn_net.forward(input) * slope).sum().backward();
            let mut grads = GradientsParams::from_grads(backward, &burn_net);
            let norm = clip_global_norm(&burn_net, &mut grads, max_norm);
            clipped += usize::from(norm > max_norm);
            burn_net = burn_adam.step(lr, burn_net, grads);

            let (_, tape) = trainer.host().forward_taped(&obs, rows);
            let host_grads = trainer.host().backward(&obs, &tape, upstream);
            trainer.step(host_grads, max_norm, lr, &mut host_adam, &device);

            let written = trainer.write(host_net.clone());
            same_bits(
                &bits(&written),
                &bits(&burn_net),
                &format!("parameters, step {step}"),
            );
            let probe = uniform(&mut rng, groups * rows * len);
            let burn_out = host(burn_net.valid().forward(Tensor::<3>::from_data(
                TensorData::new(probe.clone(), [groups, rows, len]),
                &device,
            )));
            let host_out = trainer.host().forward(&probe, rows);
            let out_bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            same_bits(
                &out_bits(&host_out),
                &out_bits(&burn_out),
                &format!("outputs, step {step}"),
            );
        }
        assert!(clipped > 0 && clipped < 8, "{clipped} of 8 steps clipped");
    }
}
