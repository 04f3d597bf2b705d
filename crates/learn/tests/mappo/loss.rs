//! The clipped surrogate's value and the direction of its gradient.

use burn::tensor::{Device, Int, Tensor, TensorData};
use pursuit_learn::Backend;
use pursuit_learn::mappo::loss::{clipped_surrogate, log_probs};

const CLIP: f32 = 0.2;

/// Logits of one row of four actions, with gradients.
fn row(device: &Device) -> Tensor<2> {
    Tensor::<2>::from_data(
        TensorData::new(vec![0.3f32, -0.2, 0.1, 0.5], [1, 4]),
        device,
    )
    .require_grad()
}

/// The loss of one sample (action 1 with `advantage`, taken when its
/// probability was the current one divided by `ratio`) and the gradient of
/// the loss with respect to the row's logits.
fn surrogate(ratio: f32, advantage: f32) -> (f32, Vec<f32>) {
    let device = Backend::Ndarray.device().autodiff();
    let logits = row(&device);
    let actions = Tensor::<2, Int>::from_data(TensorData::new(vec![1i64], [1, 1]), &device);
    let (logp, _) = log_probs(logits.clone(), actions);
    let current = logp.clone().into_scalar::<f32>();
    let old = Tensor::<1>::from_data(TensorData::new(vec![current - ratio.ln()], [1]), &device);
    let adv = Tensor::<1>::from_data(TensorData::new(vec![advantage], [1]), &device);
    let loss = clipped_surrogate(logp, old, adv, CLIP);
    let value = loss.clone().into_scalar::<f32>();
    let grads = loss.backward();
    let grad = logits.grad(&grads).expect("a gradient for the logits");
    (
        value,
        grad.into_data().try_to_vec::<f32>().expect("f32 gradient"),
    )
}

fn check(ratio: f32, advantage: f32, value: f32, push: Push) {
    let (loss, grad) = surrogate(ratio, advantage);
    assert!(
        (loss - value).abs() < 1e-5,
        "ρ={ratio} A={advantage}: loss {loss}, expected {value}"
    );
    match push {
        Push::None => assert!(
            grad.iter().all(|g| g.abs() < 1e-7),
            "ρ={ratio} A={advantage}: {grad:?}"
        ),
        // Gradient descent moves logits against the gradient: a negative
        // entry for the action raises its probability.
        Push::Toward => assert!(
            grad[1] < -1e-3 && grad.iter().enumerate().all(|(i, &g)| i == 1 || g > 0.0),
            "{grad:?}"
        ),
        Push::Away => assert!(
            grad[1] > 1e-3 && grad.iter().enumerate().all(|(i, &g)| i == 1 || g < 0.0),
            "{grad:?}"
        ),
    }
}

#[derive(Clone, Copy, Debug)]
enum Push {
    None,
    Toward,
    Away,
}

#[test]
fn a_good_action_above_the_trust_region_is_left_alone() {
    // min(1.5 · 1, 1.2 · 1) = 1.2, and the clipped term is constant.
    check(1.5, 1.0, -1.2, Push::None);
}

#[test]
fn a_good_action_inside_or_below_the_region_is_made_likelier() {
    check(0.9, 1.0, -0.9, Push::Toward);
    // Below 1 − ε the unclipped term is the minimum: still pushed.
    check(0.5, 1.0, -0.5, Push::Toward);
}

#[test]
fn a_bad_action_below_the_region_is_left_alone() {
    // min(0.5 · −1, 0.8 · −1) = −0.8, clipped.
    check(0.5, -1.0, 0.8, Push::None);
}

#[test]
fn a_bad_action_inside_or_above_the_region_is_made_rarer() {
    check(1.1, -1.0, 1.1, Push::Away);
    check(1.5, -1.0, 1.5, Push::Away);
}

#[test]
fn the_surrogate_averages_over_samples() {
    let device = Backend::Ndarray.device();
    let t = |v: Vec<f32>| Tensor::<1>::from_data(TensorData::new(v, [2]), &device);
    // Ratios 1.5 and 0.9 with advantages 1: −(1.2 + 0.9) / 2.
    let loss = clipped_surrogate(
        t(vec![1.5f32.ln(), 0.9f32.ln()]),
        t(vec![0.0, 0.0]),
        t(vec![1.0, 1.0]),
        CLIP,
    );
    assert!((loss.into_scalar::<f32>() + 1.05).abs() < 1e-6);
}
