//! Which Burn backend runs the networks, and reading their tensors back.

use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

/// A CPU backend of Burn, chosen in configuration (`backend = "flex"`).
///
/// Both run on the calling thread only: the workspace enables neither Burn's
/// `rayon` feature nor ndarray's `multi-threads`, because experiments run
/// one training per core and a thread pool per training would oversubscribe.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// `burn-ndarray` (deprecated upstream since Burn 0.22 in favour of
    /// flex; still selectable, and covered by a test).
    Ndarray,
    /// `burn-flex`, Burn's pure-Rust CPU backend (the default: the
    /// successor of ndarray upstream, and about 1.6 times faster for this
    /// crate's small networks; see `cargo xtask bench-train`).
    #[default]
    Flex,
}

impl Backend {
    /// Every backend.
    pub const ALL: [Backend; 2] = [Backend::Ndarray, Backend::Flex];

    /// The backend's name in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Ndarray => "ndarray",
            Backend::Flex => "flex",
        }
    }

    /// The plain (inference) device; `.autodiff()` on it gives the training device.
    pub fn device(self) -> Device {
        match self {
            // Burn 0.22 deprecates the ndarray device in favour of flex; it
            // stays selectable for comparisons and older configurations.
            #[allow(deprecated)]
            Backend::Ndarray => Device::ndarray(),
            Backend::Flex => Device::flex(),
        }
    }
}

/// The SIMD level at which Burn's CPU kernels run on this machine: the
/// processor architecture and the level that `macerator` detects at run
/// time (`x86_64 V3` where AVX2 and FMA are there, `aarch64 Neon`, …).
/// burn-flex's and burn-ndarray's element-wise and reduction kernels go
/// through macerator, and `gemm`'s matrix products pick the same x86-64
/// level.
///
/// Two machines train bit-identical models from the same seed and
/// configuration only where this label is the same: a reduction over
/// another number of lanes adds in another order, and a long training
/// drifts apart from there. The workspace's macerator never picks AVX-512
/// (`vendor/README.md`), so every x86-64 machine with AVX2 and FMA is
/// `x86_64 V3`. Training folders record it (`timing.json`), and a run that
/// reuses models trained under another label says so.
pub fn kernels() -> String {
    format!("{} {:?}", std::env::consts::ARCH, macerator::Arch::detect())
}

/// Asks the system allocator to keep freed memory for reuse.
///
/// An update allocates and frees tensors of a few hundred kilobytes
/// thousands of times per second. glibc's `malloc` returns the top of its
/// heap to the kernel whenever more than twice its mmap threshold is free
/// (initially 128 KiB), and every page it gave back faults in again on the
/// next allocation: a quarter of a training run's time went to the kernel.
/// glibc raises both thresholds when a block it mapped is freed (its
/// documented dynamic threshold), so one 16 MiB allocation, freed untouched,
/// lets the process keep up to 32 MiB of freed heap. Other allocators
/// simply see a large allocation come and go.
pub(crate) fn keep_freed_memory() {
    let block = vec![0u8; 16 << 20];
    drop(std::hint::black_box(block));
}

/// A tensor of `tensor`'s shape and device holding `values`, requiring its
/// gradient where `tensor` did: a parameter's new value.
pub(crate) fn refilled<const D: usize>(tensor: Tensor<D>, values: Vec<f32>) -> Tensor<D> {
    let require_grad = tensor.is_require_grad();
    let inner = tensor.inner();
    let (shape, device) = (inner.shape(), inner.device());
    let value = Tensor::from_inner(Tensor::from_data(
        burn::tensor::TensorData::new(values, shape),
        &device,
    ));
    if require_grad {
        value.require_grad()
    } else {
        value
    }
}

/// A float tensor's values on the host, in row-major order. Every network
/// and optimiser tensor of this crate is `f32`.
pub(crate) fn host<const D: usize>(tensor: Tensor<D>) -> Vec<f32> {
    tensor
        .into_data()
        .try_into_vec::<f32>()
        .expect("f32 tensors")
}
