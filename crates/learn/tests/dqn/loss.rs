//! TD targets and the Huber loss on constructed batches.

use burn::tensor::{Tensor, TensorData};
use pursuit_learn::Backend;
use pursuit_learn::dqn::loss::{TdInputs, huber, td_targets};

fn targets(
    rewards: &[f32],
    terminal: &[bool],
    next_target: &[f32],
    next_online: Option<&[f32]>,
) -> Vec<f32> {
    let mut out = Vec::new();
    td_targets(
        TdInputs {
            rewards,
            terminal,
            next_target,
            next_online,
            actions: 3,
            gamma: 0.5,
        },
        &mut out,
    );
    out
}

#[test]
fn a_terminal_transition_does_not_bootstrap_and_a_truncated_one_does() {
    // Row 0 ended by capture; row 1 was cut off at max_steps (not terminal);
    // row 2 is an ordinary step.
    let rewards = [5.0, -0.1, 0.2];
    let terminal = [true, false, false];
    let next = [9.0, 9.0, 9.0, 1.0, 4.0, 2.0, -1.0, -3.0, -2.0];
    let y = targets(&rewards, &terminal, &next, None);
    assert_eq!(y, [5.0, -0.1 + 0.5 * 4.0, 0.2 - 0.5]);
}

#[test]
fn double_dqn_values_the_online_argmax_with_the_target_network() {
    let rewards = [0.0, 1.0];
    let terminal = [false, false];
    let next_target = [1.0, 4.0, 2.0, 3.0, 3.0, 0.0];
    // The online network prefers action 2 in row 0; in row 1 a tie between
    // actions 0 and 2 goes to the lowest index.
    let next_online = [0.0, 0.5, 0.9, 7.0, -1.0, 7.0];
    let y = targets(&rewards, &terminal, &next_target, Some(&next_online));
    assert_eq!(y, [0.5 * 2.0, 1.0 + 0.5 * 3.0]);
    // Plain DQN takes the target network's own maximum.
    let y = targets(&rewards, &terminal, &next_target, None);
    assert_eq!(y, [0.5 * 4.0, 1.0 + 0.5 * 3.0]);
}

fn tensor(values: &[f32]) -> Tensor<1> {
    Tensor::from_data(
        TensorData::new(values.to_vec(), [values.len()]),
        &Backend::Ndarray.device(),
    )
}

#[test]
fn huber_is_quadratic_inside_delta_and_linear_outside() {
    let predicted = tensor(&[0.0, 0.5, 3.0, -2.0]);
    let target = tensor(&[0.0, 0.0, 0.0, 0.0]);
    let loss = huber(predicted, target, 1.0).into_scalar::<f32>();
    // 0, ½·0.25, 1·(3 − ½), 1·(2 − ½), averaged.
    let expected = (0.0 + 0.125 + 2.5 + 1.5) / 4.0;
    assert!((loss - expected).abs() < 1e-6, "{loss} vs {expected}");
    let wide = huber(tensor(&[3.0]), tensor(&[1.0]), 4.0).into_scalar::<f32>();
    assert!((wide - 2.0).abs() < 1e-6, "{wide}");
}

#[test]
fn huber_gradient_is_bounded_by_delta() {
    let device = Backend::Ndarray.device().autodiff();
    let predicted =
        Tensor::<1>::from_data(TensorData::new(vec![10.0f32, 0.5], [2]), &device).require_grad();
    let target = Tensor::<1>::from_data(TensorData::new(vec![0.0f32, 0.0], [2]), &device);
    let grads = huber(predicted.clone(), target, 1.0).backward();
    let grad = predicted.grad(&grads).expect("a gradient").into_data();
    let grad = grad.as_slice::<f32>().unwrap();
    // d/dp of mean: δ·sign/2 outside, d/2 inside.
    assert!(
        (grad[0] - 0.5).abs() < 1e-6 && (grad[1] - 0.25).abs() < 1e-6,
        "{grad:?}"
    );
}
