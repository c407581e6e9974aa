//! The fused plan's passes with AVX2 + FMA (`__m256d`, four lanes, wrapped as `V256`) and
//! compiled inside `#[target_feature]` entry points chosen at run time. The algorithm is
//! the portable kernels' (the same layouts and the same order of every sum; only the
//! multiply-adds are fused), with the layer loops over raw offsets that
//! [`DensePlan::compile`](super::DensePlan::compile) checked once, so the loop bodies are the
//! arithmetic alone — the portable kernels' iterators, options and bounds checks cost as many
//! instructions again as the arithmetic on a network of this size. Data cross between scalar
//! and vector form in registers, never as scalar stores read back as a vector (such a load
//! misses the processor's store forwarding and waits for the stores to reach the cache), and
//! no copy becomes a call to `memcpy`.
//!
//! An AVX-512 build of the same code (eight lanes, the layout padded to eight) was tried and
//! measured no faster: 208–230 ns an update of the 5-13-20-1 network against the AVX2 build's
//! 219–228 ns in the same runs, and slower with four outputs (265–267 against 236–252 ns); it
//! is not kept.
//!
//! Every function here is `unsafe`: callable only when AVX2 and FMA were detected, and with
//! the buffers of a compiled plan (the `debug_assert!`s restate what compilation guarantees).

use std::arch::x86_64::*;

use super::{Layer, EXP_TAYLOR, LN2_HI, LN2_LO, MAGIC, MAX_CHUNKS, SPLIT_MAX, TANH_P, TANH_Q};
use crate::function::Activation;
use std::ptr::{read, write_volatile};

/// `$body` once for each chunk `$c` in `0..$n` (`$n` a constant of at most [`MAX_CHUNKS`]),
/// written out: the loops over a layer's chunks unrolled for certain, so that the per-chunk
/// arrays live in registers (left to itself the compiler kept them on the stack).
macro_rules! each_chunk {
    ($n:expr, |$c:ident| $body:block) => {
        each_chunk!(@ $n, $c, $body, 0 1 2 3 4 5 6 7)
    };
    (@ $n:expr, $c:ident, $body:block, $($k:literal)*) => {
        $(
            if $k < $n {
                let $c: usize = $k;
                $body
            }
        )*
    };
}

/// Four f64 lanes and the operations the passes need, each one IEEE operation per lane (no
/// reassociation), so the lanes' tanh is bit-for-bit `tanh4::<true>`'s. Every method needs AVX2
/// and FMA.
#[derive(Clone, Copy)]
struct V256(__m256d);

/// The vector the passes run on.
type V = V256;

impl V256 {
    /// Lanes.
    const N: usize = 4;
    #[inline(always)]
    unsafe fn zero() -> Self {
        V256(_mm256_setzero_pd())
    }
    #[inline(always)]
    unsafe fn splat(v: f64) -> Self {
        V256(_mm256_set1_pd(v))
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self {
        V256(_mm256_loadu_pd(p))
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f64) {
        _mm256_storeu_pd(p, self.0)
    }
    #[inline(always)]
    unsafe fn add(self, o: Self) -> Self {
        V256(_mm256_add_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn sub(self, o: Self) -> Self {
        V256(_mm256_sub_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn mul(self, o: Self) -> Self {
        V256(_mm256_mul_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn div_by(self, o: Self) -> Self {
        V256(_mm256_div_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn fma(self, b: Self, c: Self) -> Self {
        V256(_mm256_fmadd_pd(self.0, b.0, c.0))
    }
    #[inline(always)]
    unsafe fn min(self, o: Self) -> Self {
        V256(_mm256_min_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn abs(self) -> Self {
        V256(_mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0))
    }
    #[inline(always)]
    unsafe fn copysign(self, s: Self) -> Self {
        let sign = _mm256_set1_pd(-0.0);
        V256(_mm256_or_pd(_mm256_andnot_pd(sign, self.0), _mm256_and_pd(sign, s.0)))
    }
    #[inline(always)]
    unsafe fn select_gt(self, t: Self, yes: Self, no: Self) -> Self {
        V256(_mm256_blendv_pd(no.0, yes.0, _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, t.0)))
    }
    #[inline(always)]
    unsafe fn pow2_of_magic(t: Self) -> Self {
        V256(_mm256_castsi256_pd(_mm256_slli_epi64::<52>(_mm256_add_epi64(
            _mm256_sub_epi64(_mm256_castpd_si256(t.0), _mm256_set1_epi64x(MAGIC.to_bits() as i64)),
            _mm256_set1_epi64x(1023),
        ))))
    }
    #[inline(always)]
    unsafe fn or_bits(self, o: Self) -> Self {
        V256(_mm256_or_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn is_clear(self) -> bool {
        _mm256_testz_si256(_mm256_castpd_si256(self.0), _mm256_castpd_si256(self.0)) == 1
    }
    /// `(s₀ + s₁) + (s₂ + s₃)`.
    #[inline(always)]
    unsafe fn hsum(self) -> f64 {
        let t = _mm_hadd_pd(_mm256_castpd256_pd128(self.0), _mm256_extractf128_pd::<1>(self.0));
        _mm_cvtsd_f64(_mm_add_sd(t, _mm_unpackhi_pd(t, t)))
    }
    /// The transpose of the four horizontal sums: `hadd` pairs each vector's lanes 0 + 1 and
    /// 2 + 3, the 128-bit halves are regrouped, and one addition finishes every sum as
    /// `(s₀ + s₁) + (s₂ + s₃)`.
    #[inline(always)]
    unsafe fn hsum4(v: [Self; 4]) -> Self {
        let h01 = _mm256_hadd_pd(v[0].0, v[1].0);
        let h23 = _mm256_hadd_pd(v[2].0, v[3].0);
        let lo = _mm256_permute2f128_pd::<0x20>(h01, h23);
        let hi = _mm256_permute2f128_pd::<0x31>(h01, h23);
        V256(_mm256_add_pd(lo, hi))
    }
    #[inline(always)]
    unsafe fn keep_first(self, n: usize) -> Self {
        let mask = _mm256_cmpgt_epi64(_mm256_set1_epi64x(n as i64), _mm256_setr_epi64x(0, 1, 2, 3));
        V256(_mm256_and_pd(self.0, _mm256_castsi256_pd(mask)))
    }
    #[inline(always)]
    unsafe fn from_first(a: [f64; 4]) -> Self {
        V256(_mm256_setr_pd(a[0], a[1], a[2], a[3]))
    }
    #[inline(always)]
    unsafe fn sigmoid(self) -> Self {
        let mut a = [0.0; 4];
        self.store(a.as_mut_ptr());
        let s = a.map(|u| 1.0 / (1.0 + (-u).exp()));
        Self::load(s.as_ptr())
    }
}

/// `tanh` per lane: the operations of `tanh4::<true>` in the same order, so the same bits
/// (tested in the parent module).
#[inline(always)]
unsafe fn tanh(x: V) -> V {
    let c = |v: f64| V::splat(v);
    // `minpd` returns its second operand when either is NaN: a NaN stays NaN.
    let a = c(22.0).min(x.abs());
    let s = x.mul(x);
    let p = c(TANH_P[0]).fma(s, c(TANH_P[1])).fma(s, c(TANH_P[2]));
    let q = s.add(c(TANH_Q[0])).fma(s, c(TANH_Q[1])).fma(s, c(TANH_Q[2]));
    let y = c(2.0).mul(a);
    let t = a.fma(c(2.0 * std::f64::consts::LOG2_E), c(MAGIC));
    let n = t.sub(c(MAGIC));
    let r = n.fma(c(-LN2_HI), y);
    let r = n.fma(c(-LN2_LO), r);
    let k = EXP_TAYLOR;
    let r2 = r.mul(r);
    let r4 = r2.mul(r2);
    let r8 = r4.mul(r4);
    let p01 = c(k[1]).fma(r, c(k[0]));
    let p23 = c(k[3]).fma(r, c(k[2]));
    let p45 = c(k[5]).fma(r, c(k[4]));
    let p67 = c(k[7]).fma(r, c(k[6]));
    let p89 = c(k[9]).fma(r, c(k[8]));
    let p1011 = c(k[11]).fma(r, c(k[10]));
    let q0 = p23.fma(r2, p01);
    let q1 = p67.fma(r2, p45);
    let q2 = p1011.fma(r2, p89);
    let s0 = q1.fma(r4, q0);
    let s1 = c(k[12]).fma(r4, q2);
    let e = s1.fma(r8, s0);
    let large = c(0.625);
    let num = a.select_gt(large, c(2.0), p);
    let den = a.select_gt(large, e.fma(V::pow2_of_magic(t), c(1.0)), q);
    let ratio = num.div_by(den);
    let small = x.mul(s).fma(ratio, x);
    let big = c(1.0).sub(ratio);
    a.select_gt(large, big, small).copysign(x)
}

#[inline(always)]
unsafe fn activate(act: Activation, v: V) -> V {
    match act {
        Activation::Tanh => tanh(v),
        Activation::Sigmoid => v.sigmoid(),
        Activation::Linear => v,
    }
}

/// `tanh` of four lanes with AVX2 + FMA (for the parent module's tests).
#[cfg(test)]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn tanh_avx2(x: [f64; 4]) -> [f64; 4] {
    let mut o = [0.0; 4];
    tanh(V256::load(x.as_ptr())).store(o.as_mut_ptr());
    o
}

/// [`tanh`] of every entry of `z` into `a` (of the same length), a vector at a time, the last
/// entries padded to a vector: each entry the bits the plans' lane tanh gives it.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn tanh_slice_avx2(z: &[f64], a: &mut [f64]) {
    debug_assert_eq!(z.len(), a.len());
    let n = z.len().min(a.len());
    let (zp, ap) = (z.as_ptr(), a.as_mut_ptr());
    let mut i = 0;
    while i + V::N <= n {
        tanh(V::load(zp.add(i))).store(ap.add(i));
        i += V::N;
    }
    if i < n {
        let mut t = [0.0; 4];
        t[..n - i].copy_from_slice(&z[i..n]);
        let mut o = [0.0; 4];
        tanh(V::load(t.as_ptr())).store(o.as_mut_ptr());
        a[i..n].copy_from_slice(&o[..n - i]);
    }
}

/// The forward pass, AVX2 + FMA (a plan padded to four lanes or a multiple).
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn forward_avx2(
    layers: &[Layer],
    w: &[f64],
    b: &[f64],
    act: &mut [f64],
    x: &[f64],
    y: &mut [f64],
) {
    forward(layers, w, b, act, x, y)
}

/// The backward pass and step, AVX2 + FMA.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn backward_avx2(
    layers: &[Layer],
    w: &mut [f64],
    b: &mut [f64],
    act: &[f64],
    delta: &mut [f64],
    dy: &[f64],
    rate: &[f64],
) -> bool {
    backward(layers, w, b, act, delta, dy, rate)
}

/// Zeroes a layer's padded units `n_out .. stride` in `v` (they lie in its last chunk): a
/// masked vector store, where a loop would become a call to `memset`.
#[inline(always)]
unsafe fn zero_padding(l: Layer, v: *mut f64) {
    if l.n_out < l.stride {
        let last = v.add(l.stride - V::N);
        V::load(last).keep_first(l.n_out + V::N - l.stride).store(last);
    }
}

/// Calls `$f::<V, C>(…, c0, …)` for the layer's chunks: one call of `C` chunks up to
/// [`MAX_CHUNKS`], groups of [`MAX_CHUNKS`] (the last one smaller) beyond.
macro_rules! by_chunks {
    ($chunks:expr, $f:ident, ($($pre:expr),*), ($($post:expr),*)) => {{
        let chunks = $chunks;
        let mut c0 = 0;
        while c0 < chunks {
            match chunks - c0 {
                1 => $f::<1>($($pre),*, c0, $($post),*),
                2 => $f::<2>($($pre),*, c0, $($post),*),
                3 => $f::<3>($($pre),*, c0, $($post),*),
                4 => $f::<4>($($pre),*, c0, $($post),*),
                5 => $f::<5>($($pre),*, c0, $($post),*),
                6 => $f::<6>($($pre),*, c0, $($post),*),
                7 => $f::<7>($($pre),*, c0, $($post),*),
                _ => $f::<8>($($pre),*, c0, $($post),*),
            }
            c0 += MAX_CHUNKS;
        }
    }};
}

#[inline(always)]
unsafe fn forward(
    layers: &[Layer],
    w: &[f64],
    b: &[f64],
    act: &mut [f64],
    x: &[f64],
    y: &mut [f64],
) {
    let (wp, bp, ap) = (w.as_ptr(), b.as_ptr(), act.as_mut_ptr());
    // The inputs into their slot (the padding stays zero), one scalar at a time: the first
    // layer reads them as scalars, or a narrow one as vectors of the copies.
    debug_assert!(x.len() <= layers[0].in_stride && layers[0].in_stride <= act.len());
    copy_scalars(x.as_ptr(), ap, x.len());
    let mut x0 = 0usize;
    for &l in layers {
        debug_assert!(l.w + l.w_len() <= w.len() && l.b + l.stride <= b.len());
        debug_assert!(l.a + l.stride <= act.len() && x0 + l.in_stride <= l.a);
        debug_assert!(l.stride % V::N == 0 && l.in_stride % V::N == 0);
        let (x, wl, bl, z) = (ap.add(x0) as *const f64, wp.add(l.w), bp.add(l.b), ap.add(l.a));
        if l.narrow {
            narrow_forward(l, x, wl, bl, z);
        } else {
            by_chunks!(l.stride / V::N, wide_forward, (l, x, wl, bl), (z));
        }
        // Padded units stay exactly zero (a sigmoid would make them ½).
        zero_padding(l, z);
        x0 = l.a;
    }
    debug_assert!(y.len() == layers[layers.len() - 1].n_out);
    copy_scalars(ap.add(x0), y.as_mut_ptr(), y.len());
}

/// `n` values from `src` to `dst`, one scalar at a time. The stores are volatile only so that
/// the compiler keeps them as they are: it would make the loop a call to `memcpy`, which for
/// the few values of a network's inputs or outputs costs more than the smallest layer's
/// arithmetic.
#[inline(always)]
unsafe fn copy_scalars(src: *const f64, dst: *mut f64, n: usize) {
    for k in 0..n {
        write_volatile(dst.add(k), read(src.add(k)));
    }
}

/// Chunks `c0 .. c0 + C` of a wide layer: the portable `layer_forward`'s sums (even and odd
/// inputs in two accumulators when `C ≤ SPLIT_MAX`, added at the end).
#[inline(always)]
unsafe fn wide_forward<const C: usize>(
    l: Layer,
    x: *const f64,
    w: *const f64,
    b: *const f64,
    c0: usize,
    z: *mut f64,
) {
    let n = V::N;
    let split = C <= SPLIT_MAX;
    let mut acc = [V::zero(); C];
    let mut odd = [V::zero(); C];
    if l.bias {
        each_chunk!(C, |c| {
            acc[c] = V::load(b.add((c0 + c) * n));
        });
    }
    let mut i = 0;
    if split {
        while i + 1 < l.n_in {
            let (xa, xb) = (V::splat(*x.add(i)), V::splat(*x.add(i + 1)));
            let (ra, rb) = (w.add(i * l.stride + c0 * n), w.add((i + 1) * l.stride + c0 * n));
            each_chunk!(C, |c| {
                acc[c] = xa.fma(V::load(ra.add(c * n)), acc[c]);
                odd[c] = xb.fma(V::load(rb.add(c * n)), odd[c]);
            });
            i += 2;
        }
    }
    while i < l.n_in {
        let xa = V::splat(*x.add(i));
        let ra = w.add(i * l.stride + c0 * n);
        each_chunk!(C, |c| {
            acc[c] = xa.fma(V::load(ra.add(c * n)), acc[c]);
        });
        i += 1;
    }
    each_chunk!(C, |c| {
        let s = if split { acc[c].add(odd[c]) } else { acc[c] };
        activate(l.act, s).store(z.add((c0 + c) * n));
    });
}

/// A narrow layer: each unit's dot product a vector of inputs at a time, in two accumulators
/// (even and odd chunks; see `narrow_forward`).
#[inline(always)]
unsafe fn narrow_forward(l: Layer, x: *const f64, w: *const f64, b: *const f64, z: *mut f64) {
    let n = V::N;
    let mut zs = [0.0; 4];
    let chunks = l.in_stride / n;
    for (u, zu) in zs.iter_mut().enumerate().take(l.n_out) {
        let row = w.add(u * l.in_stride);
        let (mut even, mut odd) = (V::zero(), V::zero());
        let mut c = 0;
        while c + 1 < chunks {
            even = V::load(x.add(c * n)).fma(V::load(row.add(c * n)), even);
            odd = V::load(x.add((c + 1) * n)).fma(V::load(row.add((c + 1) * n)), odd);
            c += 2;
        }
        if c < chunks {
            even = V::load(x.add(c * n)).fma(V::load(row.add(c * n)), even);
        }
        let dot = even.add(odd).hsum();
        *zu = if l.bias { *b.add(u) + dot } else { dot };
    }
    // The units' sums into one vector in registers (scalar stores read back as a vector would
    // miss the store forwarding).
    activate(l.act, V::from_first(zs)).store(z);
}

#[inline(always)]
unsafe fn backward(
    layers: &[Layer],
    w: &mut [f64],
    b: &mut [f64],
    act: &[f64],
    delta: &mut [f64],
    dy: &[f64],
    rate: &[f64],
) -> bool {
    let n = V::N;
    let (wp, bp, ap, dp) = (w.as_mut_ptr(), b.as_mut_ptr(), act.as_ptr(), delta.as_mut_ptr());
    let last = layers[layers.len() - 1];
    debug_assert!(dy.len() == last.n_out && last.a + last.stride <= delta.len());
    // The output layer's δ = dy ⊙ f'(y) in scalars (as the portable kernel computes it), its
    // padding zero: written one scalar at a time, read as scalars by a narrow layer.
    {
        let (y, d) = (ap.add(last.a), dp.add(last.a));
        for u in 0..last.stride {
            let v = if u < dy.len() {
                let (g, yu) = (dy[u], *y.add(u));
                match last.act {
                    Activation::Tanh => g * (1.0 - yu * yu),
                    Activation::Sigmoid => g * (yu * (1.0 - yu)),
                    Activation::Linear => g,
                }
            } else {
                0.0
            };
            write_volatile(d.add(u), v);
        }
    }
    let mut check = V::zero();
    for li in (0..layers.len()).rev() {
        let l = layers[li];
        debug_assert!(l.w + l.w_len() <= w.len() && l.b + l.stride <= b.len());
        debug_assert!(l.a + l.stride <= act.len() && act.len() == delta.len());
        let (y, d) = (ap.add(l.a), dp.add(l.a));
        let chunks = l.stride / n;
        // The output layer's δ is done (above); the others' derivative is applied here.
        let derivative = if li + 1 == layers.len() { Activation::Linear } else { l.act };
        match derivative {
            Activation::Tanh => {
                for c in 0..chunks {
                    let (yc, dc) = (V::load(y.add(c * n)), d.add(c * n));
                    V::load(dc).mul(V::splat(1.0).sub(yc.mul(yc))).store(dc);
                }
            }
            Activation::Sigmoid => {
                for c in 0..chunks {
                    let (yc, dc) = (V::load(y.add(c * n)), d.add(c * n));
                    V::load(dc).mul(yc.mul(V::splat(1.0).sub(yc))).store(dc);
                }
            }
            Activation::Linear => {}
        }
        if li + 1 < layers.len() {
            zero_padding(l, d);
        }
        let x0 = if li == 0 { 0 } else { layers[li - 1].a };
        let x = ap.add(x0);
        let g = if li > 0 { dp.add(x0) } else { std::ptr::null_mut() };
        let (wl, bl, r) = (wp.add(l.w), bp.add(l.b), rate[li]);
        if l.narrow {
            narrow_backward(l, x, d, wl, bl, g, r, &mut check);
        } else {
            let k = &mut check;
            by_chunks!(chunks, wide_backward, (l, x, d, wl, bl, g, r), (k));
        }
    }
    check.is_clear()
}

/// The portable kernel's tree over `C` chunks (halves added pairwise until one is left),
/// written out for each `C`.
#[inline(always)]
unsafe fn tree<const C: usize>(p: &[V; C]) -> V {
    let q = |k: usize| p[k.min(C - 1)];
    match C {
        1 => q(0),
        2 => q(0).add(q(1)),
        3 => q(0).add(q(2)).add(q(1)),
        4 => q(0).add(q(2)).add(q(1).add(q(3))),
        5 => q(0).add(q(3)).add(q(2)).add(q(1).add(q(4))),
        6 => q(0).add(q(3)).add(q(2).add(q(5))).add(q(1).add(q(4))),
        7 => q(0).add(q(4)).add(q(2).add(q(6))).add(q(1).add(q(5)).add(q(3))),
        _ => q(0).add(q(4)).add(q(2).add(q(6))).add(q(1).add(q(5)).add(q(3).add(q(7)))),
    }
}

/// `v − v`: +0 for a finite `v`, NaN otherwise; OR-ed into `check`.
#[inline(always)]
unsafe fn flag(check: V, v: V) -> V {
    check.or_bits(v.sub(v))
}

/// Chunks `c0 .. c0 + C` of a wide layer's backward pass and step (see `layer_backward`);
/// `g` (null for the first layer) receives `Σ_u W[i][u] δ[u]`, added to what it holds when
/// the layer is wider than one call (`c0 > 0`).
#[inline(always)]
#[expect(
    clippy::too_many_arguments,
    reason = "a layer's shape, its inputs, outputs and gradients as raw pointers: the hot loop's registers"
)]
unsafe fn wide_backward<const C: usize>(
    l: Layer,
    x: *const f64,
    d: *const f64,
    w: *mut f64,
    b: *mut f64,
    g: *mut f64,
    r: f64,
    c0: usize,
    check: &mut V,
) {
    let n = V::N;
    let mut dc = [V::zero(); C];
    each_chunk!(C, |c| {
        dc[c] = V::load(d.add((c0 + c) * n));
    });
    // One flag register for the layer: its OR chain is one cycle a link, and a register a
    // chunk would spill the chunks' products to the stack.
    let mut chk = *check;
    // Rows a vector at a time: their input gradients leave as one vector store (`hsum4`).
    let mut i0 = 0;
    while i0 < l.n_in {
        let mut sums = [V::zero(); 4];
        for (k, sum) in sums.iter_mut().enumerate().take(V::N) {
            let i = i0 + k;
            if i >= l.n_in {
                break;
            }
            let s = V::splat(-r * *x.add(i));
            let row = w.add(i * l.stride + c0 * n);
            let mut prod = [V::zero(); C];
            each_chunk!(C, |c| {
                let wc = V::load(row.add(c * n));
                prod[c] = wc.mul(dc[c]);
                let v = s.fma(dc[c], wc);
                v.store(row.add(c * n));
                chk = flag(chk, v);
            });
            *sum = tree(&prod);
        }
        if !g.is_null() {
            // `g` has the previous layer's padded length: a whole vector fits.
            let gv = V::hsum4(sums);
            let gp = g.add(i0);
            if c0 == 0 { gv } else { V::load(gp).add(gv) }.store(gp);
        }
        i0 += V::N;
    }
    if l.bias {
        each_chunk!(C, |c| {
            let bc = b.add((c0 + c) * n);
            let v = V::splat(-r).fma(dc[c], V::load(bc));
            v.store(bc);
            chk = flag(chk, v);
        });
    }
    *check = chk;
}

/// A narrow layer's backward pass and step (see `narrow_backward`).
#[inline(always)]
#[expect(
    clippy::too_many_arguments,
    reason = "a layer's shape, its inputs, outputs and gradients as raw pointers: the hot loop's registers"
)]
unsafe fn narrow_backward(
    l: Layer,
    x: *const f64,
    d: *const f64,
    w: *mut f64,
    b: *mut f64,
    g: *mut f64,
    r: f64,
    check: &mut V,
) {
    let n = V::N;
    let chunks = l.in_stride / n;
    let mut chk = V::zero();
    for u in 0..l.n_out {
        let du = *d.add(u);
        let (dv, s) = (V::splat(du), V::splat(-r * du));
        let row = w.add(u * l.in_stride);
        for c in 0..chunks {
            let wc = V::load(row.add(c * n));
            if !g.is_null() {
                let gc = g.add(c * n);
                let prev = if u == 0 { V::zero() } else { V::load(gc) };
                wc.fma(dv, prev).store(gc);
            }
            let v = s.fma(V::load(x.add(c * n)), wc);
            v.store(row.add(c * n));
            chk = flag(chk, v);
        }
        if l.bias {
            let v = (-r).mul_add(du, *b.add(u));
            *b.add(u) = v;
            chk = flag(chk, V::splat(v));
        }
    }
    *check = check.or_bits(chk);
}
