//! A fused plan for the commonest graph of the control loop: a plain chain of dense layers
//! (inputs → dense → … → dense → outputs, each layer fed by the one before, tanh / sigmoid /
//! linear, biases optional, every parameter trainable), run as one forward pass and one
//! backward-and-SGD pass with the weights stored input-major and padded to four lanes, so that
//! each layer is a sequence of 4-wide multiply-adds across its units. A layer of fewer units
//! than lanes (the output layer of a per-joint network has one) is stored output-major
//! instead, each unit a dot product four inputs at a time.
//!
//! Two builds of the same algorithm ([`Kernel`]): AVX2 + FMA intrinsics (module `simd`, chosen
//! at run time when the processor has them) and portable kernels for the baseline target (no
//! FMA), with the same layouts and the same order of every sum; both give the engine's results
//! up to rounding (tested). The tanh of the lanes is [`tanh4`]: branch-free, within 4 ulp of libm.
//!
//! The plan keeps its own copy of the parameters (in its layout): [`DensePlan::load`] takes
//! them from a [`Network`], [`DensePlan::store`] writes them back.

use crate::error::{NnError, Result};
use crate::function::Activation;
use crate::network::{Affine, Network, Op};

const LANES: usize = 4;

#[cfg(target_arch = "x86_64")]
mod simd;

/// The environment variable that picks the plans' kernel ([`Kernel::best`]).
pub const KERNEL_ENV: &str = "NEUROMOTOR_KERNEL";

/// Which build of the passes a plan runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// The portable kernels (any target; no fused multiply-add).
    Portable,
    /// AVX2 + FMA, four lanes.
    Avx2,
}

impl Kernel {
    /// The kernel plans use: the fastest this processor runs, unless the environment
    /// variable [`KERNEL_ENV`] names one — `portable` gives the same numbers on every
    /// processor (the AVX2 kernel's fused multiply-adds round differently), `avx2` is used
    /// when available. Read once; any other value is ignored here (see [`Kernel::from_env`]).
    pub fn best() -> Kernel {
        static CHOSEN: std::sync::OnceLock<Kernel> = std::sync::OnceLock::new();
        *CHOSEN.get_or_init(|| match Kernel::from_env() {
            Ok(Some(k)) if k.available() => k,
            _ if Kernel::Avx2.available() => Kernel::Avx2,
            _ => Kernel::Portable,
        })
    }

    /// The kernel [`KERNEL_ENV`] names, `None` when it is unset.
    ///
    /// # Errors
    /// A value other than `portable` or `avx2`, quoted.
    pub fn from_env() -> std::result::Result<Option<Kernel>, String> {
        match std::env::var(KERNEL_ENV) {
            Err(_) => Ok(None),
            Ok(v) => match v.as_str() {
                "portable" => Ok(Some(Kernel::Portable)),
                "avx2" => Ok(Some(Kernel::Avx2)),
                other => Err(format!("{KERNEL_ENV}: expected `portable` or `avx2`, got {other:?}")),
            },
        }
    }

    /// `tanh` of every entry of `z` into `a` (of the same length) as this kernel computes a
    /// layer's: the AVX2 kernel runs the plans' branch-free lane tanh, a vector of four entries
    /// at a time (within 4 ulp of libm, tested; an entry's value does not depend on the slice's
    /// length or its place in it), the portable one [`tanh_slice`](crate::tanh_slice) (the bits of
    /// [`tanh`](crate::tanh)). A kernel this processor lacks runs the portable form.
    ///
    /// # Panics
    /// When the lengths differ.
    pub fn tanh_slice(self, z: &[f64], a: &mut [f64]) {
        assert_eq!(z.len(), a.len(), "Kernel::tanh_slice: lengths");
        #[cfg(target_arch = "x86_64")]
        if self == Kernel::Avx2 && self.available() {
            // SAFETY: AVX2 and FMA were detected.
            return unsafe { simd::tanh_slice_avx2(z, a) };
        }
        crate::function::tanh_slice(z, a);
    }

    /// Whether this processor has the kernel's instructions.
    pub fn available(self) -> bool {
        match self {
            Kernel::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx2 => false,
        }
    }

    /// The kernel's name (`portable`, `avx2`).
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::Avx2 => "avx2",
        }
    }
}

/// Cephes' rational form of tanh below |x| = 0.625: `P(s) = P0 s² + P1 s + P2`,
/// `Q(s) = ((s + Q0) s + Q1) s + Q2`.
const TANH_P: [f64; 3] =
    [-9.643_991_794_250_523e-1, -9.928_772_310_019_186e1, -1.614_687_684_417_084_5e3];
const TANH_Q: [f64; 3] =
    [1.128_116_784_916_329_3e2, 2.235_488_390_601_004_5e3, 4.844_063_053_251_255e3];
/// ln 2 in two parts (fdlibm) for exp's range reduction.
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 1.5 × 2^52: adding it rounds to an integer held in the low mantissa bits.
const MAGIC: f64 = 6_755_399_441_055_744.0;
/// Taylor coefficients of e^r, `1/k!` for k = 0 … 12, evaluated by Estrin's scheme (pairs,
/// then r², r⁴, r⁸: a dependency chain four operations deep after r, where Horner's is
/// twelve).
const EXP_TAYLOR: [f64; 13] = [
    1.0,
    1.0,
    0.5,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5_040.0,
    1.0 / 40_320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
];

fn pad(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

#[derive(Debug, Clone, Copy)]
struct Layer {
    n_in: usize,
    n_out: usize,
    /// `n_out` rounded up to a multiple of [`LANES`].
    stride: usize,
    /// `n_in` rounded up to a multiple of [`LANES`].
    in_stride: usize,
    /// Fewer units than lanes: the weights are stored output-major, `W[u * in_stride + i]`,
    /// and each unit is a dot product across its inputs (four at a time) — a layer of one
    /// unit stored input-major would run one lane in four along a chain as long as its inputs.
    narrow: bool,
    act: Activation,
    bias: bool,
    /// Input-major weights `W[i * stride + u]` (output-major when `narrow`) start here in `w`.
    w: usize,
    /// Biases (`stride` of them) start here in `b`.
    b: usize,
    /// Offset of this layer's activations in `act` (and of its deltas in `delta`).
    a: usize,
    /// The network's parameter offset of this layer (row-major `units × (inputs + bias)`).
    p: usize,
}

impl Layer {
    /// Where weight (input `i`, unit `u`) is kept in `w`.
    fn widx(&self, i: usize, u: usize) -> usize {
        if self.narrow {
            self.w + u * self.in_stride + i
        } else {
            self.w + i * self.stride + u
        }
    }

    /// The length of this layer's weight block.
    fn w_len(&self) -> usize {
        if self.narrow {
            self.n_out * self.in_stride
        } else {
            self.n_in * self.stride
        }
    }
}

/// A dense chain compiled to fused passes (see the module docs).
#[derive(Debug, Clone)]
pub struct DensePlan {
    layers: Vec<Layer>,
    w: Vec<f64>,
    b: Vec<f64>,
    /// Inputs (padded) then each layer's outputs (padded).
    act: Vec<f64>,
    delta: Vec<f64>,
    n_inputs: usize,
    n_params: usize,
    /// The kernel chosen at compilation.
    native: Kernel,
    /// The kernel that runs: `native` or [`Kernel::Portable`].
    kernel: Kernel,
}

impl DensePlan {
    /// The plan of `net` for the fastest kernel of this processor ([`Kernel::best`]), or
    /// `None` when its graph is not a plain dense chain with every parameter trainable (then
    /// use the engine's passes).
    pub fn compile(net: &Network) -> Option<DensePlan> {
        DensePlan::compile_for(net, Kernel::best())
    }

    /// The plan of `net` for `kernel`; `None` as in [`DensePlan::compile`] or when this
    /// processor lacks the kernel's instructions.
    pub fn compile_for(net: &Network, kernel: Kernel) -> Option<DensePlan> {
        if !kernel.available() {
            return None;
        }
        let mut layers = Vec::new();
        let (mut prev, mut prev_len) = (0usize, net.n_inputs);
        let (mut wl, mut bl) = (0, 0);
        let mut a = pad(net.n_inputs);
        for op in &net.ops {
            let Op::Affine { kind: Affine::Dense(act), inputs, units, bias, w, out, .. } = op
            else {
                return None;
            };
            if inputs.len() != prev_len || inputs.iter().enumerate().any(|(k, &i)| i != prev + k) {
                return None;
            }
            let stride = pad(*units);
            let narrow = *units < LANES;
            let in_stride = pad(inputs.len());
            layers.push(Layer {
                n_in: inputs.len(),
                n_out: *units,
                stride,
                in_stride,
                narrow,
                act: *act,
                bias: *bias,
                w: wl,
                b: bl,
                a,
                p: *w,
            });
            wl += if narrow { *units * in_stride } else { inputs.len() * stride };
            bl += stride;
            a += stride;
            prev = *out;
            prev_len = *units;
        }
        let last = layers.last()?;
        let out_start = match net.ops.last() {
            Some(Op::Affine { out, .. }) => *out,
            _ => return None,
        };
        if net.outputs.len() != last.n_out
            || net.outputs.iter().enumerate().any(|(k, &i)| i != out_start + k)
            || !net.fully_trainable()
        {
            return None;
        }
        let mut plan = DensePlan {
            layers,
            w: vec![0.0; wl],
            b: vec![0.0; bl],
            act: vec![0.0; a],
            delta: vec![0.0; a],
            n_inputs: net.n_inputs,
            n_params: net.params().len(),
            native: kernel,
            kernel,
        };
        plan.load(net).ok()?;
        Some(plan)
    }

    /// Forces the portable kernels, or goes back to the vector kernel the plan was compiled
    /// for (for tests comparing the two).
    pub fn set_baseline(&mut self, baseline: bool) {
        self.kernel = if baseline { Kernel::Portable } else { self.native };
    }

    /// Whether a vector kernel runs.
    pub fn uses_simd(&self) -> bool {
        self.kernel != Kernel::Portable
    }

    /// The kernel that runs.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// Inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Outputs.
    pub fn n_outputs(&self) -> usize {
        self.layers.last().map_or(0, |l| l.n_out)
    }

    /// Layers (dense nodes), first to last.
    pub fn n_layers(&self) -> usize {
        self.layers.len()
    }

    /// Takes the parameters of `net` (the network this plan was compiled from, or one of the
    /// same shape).
    ///
    /// # Errors
    /// A parameter vector of another length.
    pub fn load(&mut self, net: &Network) -> Result<()> {
        self.load_params(net.params())
    }

    /// Takes parameters in the network's layout.
    ///
    /// # Errors
    /// A vector of another length.
    pub fn load_params(&mut self, p: &[f64]) -> Result<()> {
        if p.len() != self.n_params {
            return Err(NnError::Dimension {
                what: "plan parameters",
                expected: self.n_params,
                got: p.len(),
            });
        }
        self.w.iter_mut().for_each(|v| *v = 0.0);
        self.b.iter_mut().for_each(|v| *v = 0.0);
        for l in &self.layers {
            let row = l.n_in + l.bias as usize;
            for u in 0..l.n_out {
                for i in 0..l.n_in {
                    self.w[l.widx(i, u)] = p[l.p + u * row + i];
                }
                if l.bias {
                    self.b[l.b + u] = p[l.p + u * row + l.n_in];
                }
            }
        }
        Ok(())
    }

    /// Writes the parameters back in the network's layout.
    ///
    /// # Errors
    /// A vector of another length.
    pub fn store_params(&self, p: &mut [f64]) -> Result<()> {
        if p.len() != self.n_params {
            return Err(NnError::Dimension {
                what: "plan parameters",
                expected: self.n_params,
                got: p.len(),
            });
        }
        for l in &self.layers {
            let row = l.n_in + l.bias as usize;
            for u in 0..l.n_out {
                for i in 0..l.n_in {
                    p[l.p + u * row + i] = self.w[l.widx(i, u)];
                }
                if l.bias {
                    p[l.p + u * row + l.n_in] = self.b[l.b + u];
                }
            }
        }
        Ok(())
    }

    /// Writes the parameters back into `net`.
    ///
    /// # Errors
    /// A network of another size.
    pub fn store(&self, net: &mut Network) -> Result<()> {
        self.store_params(net.params_mut())
    }

    /// Forward pass: the outputs into `y`.
    ///
    /// # Errors
    /// Wrong input or output length.
    pub fn forward(&mut self, x: &[f64], y: &mut [f64]) -> Result<()> {
        if x.len() != self.n_inputs {
            return Err(NnError::Dimension {
                what: "network input",
                expected: self.n_inputs,
                got: x.len(),
            });
        }
        if y.len() != self.n_outputs() {
            return Err(NnError::Dimension {
                what: "network output",
                expected: self.n_outputs(),
                got: y.len(),
            });
        }
        let (layers, w, b, act) = (&self.layers, &self.w, &self.b, &mut self.act);
        match self.kernel {
            // SAFETY: a vector kernel is only chosen when its features were detected
            // (`compile_for`), and the layout was padded for it; the lengths were checked.
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => unsafe { simd::forward_avx2(layers, w, b, act, x, y) },
            _ => {
                act[..x.len()].copy_from_slice(x);
                forward_kernel(layers, w, b, act);
                let l = layers[layers.len() - 1];
                y.copy_from_slice(&act[l.a..l.a + l.n_out]);
            }
        }
        Ok(())
    }

    /// After [`DensePlan::forward`]: backpropagates `dy = ∂L/∂y` and takes one SGD step,
    /// `θ ← θ − rate[l] ∂L/∂θ` with `rate[l]` the step of layer `l` (first to last).
    /// Returns whether every updated parameter is finite.
    ///
    /// # Errors
    /// Wrong lengths of `dy` or `rate`.
    pub fn backward_sgd(&mut self, dy: &[f64], rate: &[f64]) -> Result<bool> {
        if dy.len() != self.n_outputs() {
            return Err(NnError::Dimension {
                what: "output gradient",
                expected: self.n_outputs(),
                got: dy.len(),
            });
        }
        if rate.len() != self.layers.len() {
            return Err(NnError::Dimension {
                what: "layer rates",
                expected: self.layers.len(),
                got: rate.len(),
            });
        }
        let (layers, w, b, act, delta) =
            (&self.layers, &mut self.w, &mut self.b, &self.act, &mut self.delta);
        Ok(match self.kernel {
            // SAFETY: as in `forward`.
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => unsafe { simd::backward_avx2(layers, w, b, act, delta, dy, rate) },
            _ => {
                let l = layers[layers.len() - 1];
                delta[l.a..l.a + l.stride].iter_mut().for_each(|d| *d = 0.0);
                delta[l.a..l.a + l.n_out].copy_from_slice(dy);
                backward_kernel(layers, w, b, act, delta, rate)
            }
        })
    }
}

#[inline(always)]
fn fma<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// Calls `$f::<C>($args)` with `C` the layer's chunk count as a constant (1 to 8, layers of
/// up to 32 units: accumulators in registers, loops unrolled), or `$f::<0>` — the same code
/// with the count read at run time — for wider layers.
macro_rules! by_chunks {
    ($chunks:expr, $f:ident, $($args:expr),*) => {
        match $chunks {
            1 => $f::<1>($($args),*),
            2 => $f::<2>($($args),*),
            3 => $f::<3>($($args),*),
            4 => $f::<4>($($args),*),
            5 => $f::<5>($($args),*),
            6 => $f::<6>($($args),*),
            7 => $f::<7>($($args),*),
            8 => $f::<8>($($args),*),
            _ => $f::<0>($($args),*),
        }
    };
}

/// The most chunks a layer keeps in registers.
const MAX_CHUNKS: usize = 8;

/// Up to this many chunks, a layer's forward sums run in two accumulators (even and odd
/// inputs) — halving the dependency chain while the registers last.
const SPLIT_MAX: usize = 5;

#[inline(always)]
fn forward_kernel(layers: &[Layer], w: &[f64], b: &[f64], act: &mut [f64]) {
    let mut x0 = 0usize;
    for l in layers {
        let (lo, hi) = act.split_at_mut(l.a);
        let z = &mut hi[..l.stride];
        let wl = &w[l.w..l.w + l.w_len()];
        let bl = &b[l.b..l.b + l.stride];
        if l.narrow {
            narrow_forward(*l, &lo[x0..x0 + l.in_stride], wl, bl, z);
        } else {
            let x = &lo[x0..x0 + l.n_in];
            by_chunks!(l.stride / LANES, layer_forward, l, x, wl, bl, z);
        }
        // Padded units stay exactly zero.
        z[l.n_out..].iter_mut().for_each(|v| *v = 0.0);
        x0 = l.a;
    }
}

#[inline(always)]
fn activate(act: Activation, v: [f64; LANES]) -> [f64; LANES] {
    match act {
        Activation::Tanh => tanh4::<false>(v),
        Activation::Sigmoid => v.map(|u| 1.0 / (1.0 + (-u).exp())),
        Activation::Linear => v,
    }
}

/// One layer's forward pass over `C` chunks of four units (`C = 0`: as many as `z` holds,
/// in groups of [`MAX_CHUNKS`]).
#[inline(always)]
fn layer_forward<const C: usize>(l: &Layer, x: &[f64], w: &[f64], b: &[f64], z: &mut [f64]) {
    let total = if C == 0 { l.stride / LANES } else { C };
    let group = if C == 0 { MAX_CHUNKS } else { C };
    let mut c0 = 0;
    while c0 < total {
        let n = group.min(total - c0);
        let split = n <= SPLIT_MAX;
        let mut acc = [[[0.0; LANES]; MAX_CHUNKS]; 2];
        if l.bias {
            for c in 0..n {
                acc[0][c].copy_from_slice(&b[(c0 + c) * LANES..(c0 + c + 1) * LANES]);
            }
        }
        for (i, (&xi, row)) in x.iter().zip(w.chunks_exact(l.stride)).enumerate() {
            let a = &mut acc[(split && i % 2 == 1) as usize];
            for c in 0..n {
                let wc: &[f64; LANES] =
                    row[(c0 + c) * LANES..(c0 + c + 1) * LANES].try_into().unwrap();
                for k in 0..LANES {
                    a[c][k] = fma::<false>(xi, wc[k], a[c][k]);
                }
            }
        }
        for c in 0..n {
            let sum: [f64; LANES] = if split {
                std::array::from_fn(|k| acc[0][c][k] + acc[1][c][k])
            } else {
                acc[0][c]
            };
            let out = activate(l.act, sum);
            z[(c0 + c) * LANES..(c0 + c + 1) * LANES].copy_from_slice(&out);
        }
        c0 += n;
    }
}

#[inline(always)]
fn backward_kernel(
    layers: &[Layer],
    w: &mut [f64],
    b: &mut [f64],
    act: &[f64],
    delta: &mut [f64],
    rate: &[f64],
) -> bool {
    // v − v is +0 for a finite v and NaN otherwise: the bits of it OR-ed together flag any
    // non-finite parameter without a branch in the loops (and, one accumulator a chunk, without
    // a long dependency chain).
    let mut check = [0u64; LANES];
    for li in (0..layers.len()).rev() {
        let l = layers[li];
        // δ = g ⊙ f'(z), with g (this layer's output gradient) already in `delta`.
        {
            let y = &act[l.a..l.a + l.stride];
            let d = &mut delta[l.a..l.a + l.stride];
            match l.act {
                Activation::Tanh => {
                    for (dk, &yk) in d.iter_mut().zip(y) {
                        *dk *= 1.0 - yk * yk;
                    }
                }
                Activation::Sigmoid => {
                    for (dk, &yk) in d.iter_mut().zip(y) {
                        *dk *= yk * (1.0 - yk);
                    }
                }
                Activation::Linear => {}
            }
            d[l.n_out..].iter_mut().for_each(|v| *v = 0.0);
        }
        let x0 = if li == 0 { 0 } else { layers[li - 1].a };
        let wl = &mut w[l.w..l.w + l.w_len()];
        let (lo, hi) = delta.split_at_mut(l.a);
        let d = &hi[..l.stride];
        let bl = &mut b[l.b..l.b + l.stride];
        if l.narrow {
            let g_in = if li > 0 { Some(&mut lo[x0..x0 + l.in_stride]) } else { None };
            let x = &act[x0..x0 + l.in_stride];
            narrow_backward(&l, x, d, wl, bl, g_in, rate[li], &mut check);
        } else {
            let g_in = if li > 0 { Some(&mut lo[x0..x0 + l.n_in]) } else { None };
            let x = &act[x0..x0 + l.n_in];
            by_chunks!(
                l.stride / LANES,
                layer_backward,
                &l,
                x,
                d,
                wl,
                bl,
                g_in,
                rate[li],
                &mut check
            );
        }
    }
    check.iter().all(|c| *c == 0)
}

/// One layer's backward pass and step over `C` chunks (`C = 0` as in [`layer_forward`]):
/// the input gradient `g_in[i] = Σ_u W[i][u] δ[u]` with the weights before the step, then
/// `W[i][u] −= r x[i] δ[u]`, `b[u] −= r δ[u]`.
#[inline(always)]
#[expect(
    clippy::too_many_arguments,
    reason = "a layer, its input and output slices, the step's rate and the gradient buffers, each borrowed differently"
)]
fn layer_backward<const C: usize>(
    l: &Layer,
    x: &[f64],
    d: &[f64],
    w: &mut [f64],
    b: &mut [f64],
    g_in: Option<&mut [f64]>,
    r: f64,
    check: &mut [u64; LANES],
) {
    let mut chk = [[0u64; LANES]; MAX_CHUNKS];
    let total = if C == 0 { l.stride / LANES } else { C };
    let mut dc = [[0.0; LANES]; MAX_CHUNKS];
    let mut g = g_in;
    if let Some(g) = g.as_deref_mut() {
        g.iter_mut().for_each(|v| *v = 0.0);
    }
    let group = if C == 0 { MAX_CHUNKS } else { C };
    let mut c0 = 0;
    while c0 < total {
        let n = group.min(total - c0);
        for c in 0..n {
            dc[c].copy_from_slice(&d[(c0 + c) * LANES..(c0 + c + 1) * LANES]);
        }
        for (i, (&xi, row)) in x.iter().zip(w.chunks_exact_mut(l.stride)).enumerate() {
            let s = -r * xi;
            // Products per chunk, independent, then summed as a tree: no long chain.
            let mut prod = [[0.0; LANES]; MAX_CHUNKS];
            for c in 0..n {
                let wc: &mut [f64; LANES] =
                    (&mut row[(c0 + c) * LANES..(c0 + c + 1) * LANES]).try_into().unwrap();
                for k in 0..LANES {
                    prod[c][k] = wc[k] * dc[c][k];
                    let v = fma::<false>(s, dc[c][k], wc[k]);
                    wc[k] = v;
                    #[expect(clippy::eq_op, reason = "NaN for a non-finite v: the point")]
                    {
                        chk[c][k] |= (v - v).to_bits();
                    }
                }
            }
            if let Some(g) = g.as_deref_mut() {
                let mut width = n;
                while width > 1 {
                    let half = width.div_ceil(2);
                    for c in 0..width / 2 {
                        for k in 0..LANES {
                            prod[c][k] += prod[c + half][k];
                        }
                    }
                    width = half;
                }
                let p = prod[0];
                g[i] += (p[0] + p[1]) + (p[2] + p[3]);
            }
        }
        if l.bias {
            for c in 0..n {
                let bc: &mut [f64; LANES] =
                    (&mut b[(c0 + c) * LANES..(c0 + c + 1) * LANES]).try_into().unwrap();
                for k in 0..LANES {
                    let v = fma::<false>(-r, dc[c][k], bc[k]);
                    bc[k] = v;
                    #[expect(clippy::eq_op, reason = "NaN for a non-finite v: the point")]
                    {
                        chk[c][k] |= (v - v).to_bits();
                    }
                }
            }
        }
        c0 += n;
    }
    for c in chk {
        for k in 0..LANES {
            check[k] |= c[k];
        }
    }
}

/// A narrow layer's forward pass (weights output-major, `x` padded with zeros to
/// `in_stride`): each unit's dot product four inputs at a time, in two accumulators (even and
/// odd chunks), then summed across the lanes as `(a₀ + a₁) + (a₂ + a₃)`.
#[inline(always)]
fn narrow_forward(l: Layer, x: &[f64], w: &[f64], b: &[f64], z: &mut [f64]) {
    let mut zs = [0.0; LANES];
    for (u, row) in w.chunks_exact(l.in_stride).enumerate().take(l.n_out) {
        let mut acc = [[0.0; LANES]; 2];
        for (c, (xc, wc)) in x.chunks_exact(LANES).zip(row.chunks_exact(LANES)).enumerate() {
            let a = &mut acc[c & 1];
            for k in 0..LANES {
                a[k] = fma::<false>(xc[k], wc[k], a[k]);
            }
        }
        let s: [f64; LANES] = std::array::from_fn(|k| acc[0][k] + acc[1][k]);
        let dot = (s[0] + s[1]) + (s[2] + s[3]);
        zs[u] = if l.bias { b[u] + dot } else { dot };
    }
    let out = activate(l.act, zs);
    z[..LANES].copy_from_slice(&out);
}

/// A narrow layer's backward pass and step: `g_in[i] = Σ_u W[u][i] δ[u]` (units in order,
/// four inputs at a time) with the weights before the step, then `W[u][i] −= (r δ[u]) x[i]`,
/// `b[u] −= r δ[u]`. The padded inputs are zero, so their weights stay zero.
#[inline(always)]
#[expect(
    clippy::too_many_arguments,
    reason = "a layer, its input and output slices, the step's rate and the gradient buffers, each borrowed differently"
)]
fn narrow_backward(
    l: &Layer,
    x: &[f64],
    d: &[f64],
    w: &mut [f64],
    b: &mut [f64],
    g_in: Option<&mut [f64]>,
    r: f64,
    check: &mut [u64; LANES],
) {
    let mut g = g_in;
    if let Some(g) = g.as_deref_mut() {
        g.iter_mut().for_each(|v| *v = 0.0);
    }
    let mut chk = [0u64; LANES];
    for (u, row) in w.chunks_exact_mut(l.in_stride).enumerate().take(l.n_out) {
        let du = d[u];
        let s = -r * du;
        match g.as_deref_mut() {
            Some(g) => {
                for ((wc, xc), gc) in row
                    .chunks_exact_mut(LANES)
                    .zip(x.chunks_exact(LANES))
                    .zip(g.chunks_exact_mut(LANES))
                {
                    for k in 0..LANES {
                        gc[k] = fma::<false>(wc[k], du, gc[k]);
                        let v = fma::<false>(s, xc[k], wc[k]);
                        wc[k] = v;
                        #[expect(clippy::eq_op, reason = "NaN for a non-finite v: the point")]
                        {
                            chk[k] |= (v - v).to_bits();
                        }
                    }
                }
            }
            None => {
                for (wc, xc) in row.chunks_exact_mut(LANES).zip(x.chunks_exact(LANES)) {
                    for k in 0..LANES {
                        let v = fma::<false>(s, xc[k], wc[k]);
                        wc[k] = v;
                        #[expect(clippy::eq_op, reason = "NaN for a non-finite v: the point")]
                        {
                            chk[k] |= (v - v).to_bits();
                        }
                    }
                }
            }
        }
        if l.bias {
            let v = fma::<false>(-r, du, b[u]);
            b[u] = v;
            #[expect(clippy::eq_op, reason = "NaN for a non-finite v: the point")]
            {
                chk[0] |= (v - v).to_bits();
            }
        }
    }
    for k in 0..LANES {
        check[k] |= chk[k];
    }
}

/// `tanh` of four lanes at once, branch-free (so the lanes vectorise): Cephes' rational form
/// for |x| ≤ 0.625, `1 − 2 / (e^{2|x|} + 1)` above with `e^y` by range reduction to
/// |r| ≤ ln 2 / 2 and a degree-12 Taylor polynomial (Estrin's scheme), one division serving both forms, |x| clamped at 22 (tanh = 1 in f64).
/// Within 4 ulp of libm's `tanh` (tested), NaN for NaN; `F` chooses fused multiply-adds.
#[inline(always)]
pub(crate) fn tanh4<const F: bool>(x: [f64; LANES]) -> [f64; LANES] {
    let mut out = [0.0; LANES];
    for k in 0..LANES {
        let xk = x[k];
        // The clamp as `minpd(22, |x|)` computes it: a NaN stays NaN.
        let ax = xk.abs();
        let a = if 22.0 < ax { 22.0 } else { ax };
        // Small |x|: x + x s P(s)/Q(s), s = x².
        let s = xk * xk;
        let p = fma::<F>(fma::<F>(TANH_P[0], s, TANH_P[1]), s, TANH_P[2]);
        let q = fma::<F>(fma::<F>(s + TANH_Q[0], s, TANH_Q[1]), s, TANH_Q[2]);
        // Large |x|: e^{2a} = 2^n e^r.
        // `a · 2log₂e` is `2a · log₂e` exactly (a power of two moved): t needs not wait for y.
        let y = 2.0 * a;
        let t = fma::<F>(a, 2.0 * std::f64::consts::LOG2_E, MAGIC);
        let n = t - MAGIC;
        let r = fma::<F>(n, -LN2_HI, y);
        let r = fma::<F>(n, -LN2_LO, r);
        let c = EXP_TAYLOR;
        let r2 = r * r;
        let r4 = r2 * r2;
        let r8 = r4 * r4;
        let p01 = fma::<F>(c[1], r, c[0]);
        let p23 = fma::<F>(c[3], r, c[2]);
        let p45 = fma::<F>(c[5], r, c[4]);
        let p67 = fma::<F>(c[7], r, c[6]);
        let p89 = fma::<F>(c[9], r, c[8]);
        let p1011 = fma::<F>(c[11], r, c[10]);
        let q0 = fma::<F>(p23, r2, p01);
        let q1 = fma::<F>(p67, r2, p45);
        let q2 = fma::<F>(p1011, r2, p89);
        let s0 = fma::<F>(q1, r4, q0);
        let s1 = fma::<F>(c[12], r4, q2);
        let e = fma::<F>(s1, r8, s0);
        let bits = (t.to_bits().wrapping_sub(MAGIC.to_bits())).wrapping_add(1023) << 52;
        // One division for both forms: P/Q below 0.625, 2/(e^{2a} + 1) above.
        let large = a > 0.625;
        let num = if large { 2.0 } else { p };
        let den = if large { fma::<F>(e, f64::from_bits(bits), 1.0) } else { q };
        let ratio = num / den;
        let small = fma::<F>(xk * s, ratio, xk);
        let big = (1.0 - ratio).copysign(xk);
        out[k] = if large { big } else { small.copysign(xk) };
    }
    out
}

/// The lane tanh of the fused plans on the baseline target (no FMA): four at once, within 4
/// ulp of libm.
pub fn tanh_lanes(x: [f64; LANES]) -> [f64; LANES] {
    tanh4::<false>(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64).wrapping_sub(b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn a_kernels_slice_tanh_is_its_lane_tanh_entry_by_entry() {
        // Every length across the four- and eight-entry steps and the padded tail; entries
        // from both forms, the clamp, signed zeros, infinities and NaN.
        let pool = [
            0.3,
            -0.7,
            0.625,
            -0.6250000000000001,
            2.5,
            -19.0,
            22.5,
            -40.0,
            0.0,
            -0.0,
            1e-300,
            -3e-9,
            f64::INFINITY,
            f64::NEG_INFINITY,
            5.0,
            -0.01,
            1.25,
            f64::NAN,
        ];
        for n in 0..=pool.len() {
            for shift in 0..3 {
                let z: Vec<f64> = (0..n).map(|i| pool[(i + shift) % pool.len()]).collect();
                let mut portable = vec![7.0; n];
                Kernel::Portable.tanh_slice(&z, &mut portable);
                for (k, (&x, &t)) in z.iter().zip(&portable).enumerate() {
                    assert_eq!(t.to_bits(), crate::tanh(x).to_bits(), "portable, n {n}, entry {k}");
                }
                let mut vector = vec![7.0; n];
                Kernel::Avx2.tanh_slice(&z, &mut vector);
                for (k, (&x, &t)) in z.iter().zip(&vector).enumerate() {
                    let want = if Kernel::Avx2.available() {
                        tanh4::<true>([x; 4])[0]
                    } else {
                        crate::tanh(x)
                    };
                    assert!(
                        t.to_bits() == want.to_bits() || (t.is_nan() && want.is_nan()),
                        "avx2, n {n}, entry {k}: {t} vs {want}"
                    );
                    if x.is_nan() {
                        assert!(t.is_nan());
                    } else {
                        assert!(
                            ulps(t, x.tanh()) <= 4,
                            "avx2, n {n}, entry {k}: {t} vs libm {}",
                            x.tanh()
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn lane_tanh_is_within_four_ulp_of_libm() {
        let mut worst = [0u64; 2];
        for i in 0..=200_000 {
            let x = -30.0 + 60.0 * i as f64 / 200_000.0;
            let xs = [x, x * 1e-3, -x * 0.37, x * 1e-9];
            let plain = tanh4::<false>(xs);
            let fused = tanh4::<true>(xs);
            for k in 0..4 {
                worst[0] = worst[0].max(ulps(plain[k], xs[k].tanh()));
                worst[1] = worst[1].max(ulps(fused[k], xs[k].tanh()));
            }
        }
        assert!(worst[0] <= 4 && worst[1] <= 4, "worst ulps (plain, fma): {worst:?}");
        assert_eq!(tanh_lanes([0.0, -0.0, 40.0, -40.0]), [0.0, -0.0, 1.0, -1.0]);
        assert!(tanh_lanes([f64::NAN; 4]).iter().all(|t| t.is_nan()), "NaN stays NaN");
        #[cfg(target_arch = "x86_64")]
        for i in 0..=20_000 {
            let x = -30.0 + 60.0 * i as f64 / 20_000.0;
            let xs = [x, x * 1e-3, -x * 0.37, x * 1e-9];
            let g = tanh4::<true>(xs);
            if Kernel::Avx2.available() {
                // SAFETY: AVX2 and FMA were detected.
                let v = unsafe { simd::tanh_avx2(xs) };
                assert_eq!(v.map(f64::to_bits), g.map(f64::to_bits), "{xs:?}");
            }
        }
    }
}
