//! The fused plan's passes written with AVX2 + FMA intrinsics: the same algorithm as the
//! portable kernels of the parent module (the same layouts, the same order of every sum: only
//! the multiply-adds are fused), with the layer loops over raw offsets that
//! [`DensePlan::compile`](super::DensePlan::compile) checked once, so that the loop bodies are
//! the arithmetic alone — the portable kernels' iterators, options and bounds checks cost as
//! many instructions again as the arithmetic on a network of this size.
//!
//! Every function here is `unsafe`: callable only when AVX2 and FMA were detected, and with the
//! buffers of a compiled plan (the `debug_assert!`s restate what compilation guarantees).

use std::arch::x86_64::*;

use super::{
    Layer, EXP_TAYLOR, LANES, LN2_HI, LN2_LO, MAGIC, MAX_CHUNKS, SPLIT_MAX, TANH_P, TANH_Q,
};
use crate::function::Activation;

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

#[inline(always)]
unsafe fn splat(v: f64) -> __m256d {
    _mm256_set1_pd(v)
}

/// `tanh` of four lanes: the operations of `tanh4::<true>` in the same order, so the same
/// bits (tested in the parent module).
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn tanh(xv: __m256d) -> __m256d {
    let c = |v: f64| splat(v);
    let sign = c(-0.0);
    let a = _mm256_min_pd(_mm256_andnot_pd(sign, xv), c(22.0));
    let s = _mm256_mul_pd(xv, xv);
    let p = _mm256_fmadd_pd(_mm256_fmadd_pd(c(TANH_P[0]), s, c(TANH_P[1])), s, c(TANH_P[2]));
    let q = _mm256_fmadd_pd(
        _mm256_fmadd_pd(_mm256_add_pd(s, c(TANH_Q[0])), s, c(TANH_Q[1])),
        s,
        c(TANH_Q[2]),
    );
    let y = _mm256_mul_pd(c(2.0), a);
    let t = _mm256_fmadd_pd(y, c(std::f64::consts::LOG2_E), c(MAGIC));
    let n = _mm256_sub_pd(t, c(MAGIC));
    let r = _mm256_fmadd_pd(n, c(-LN2_HI), y);
    let r = _mm256_fmadd_pd(n, c(-LN2_LO), r);
    let k = EXP_TAYLOR;
    let r2 = _mm256_mul_pd(r, r);
    let r4 = _mm256_mul_pd(r2, r2);
    let r8 = _mm256_mul_pd(r4, r4);
    let p01 = _mm256_fmadd_pd(c(k[1]), r, c(k[0]));
    let p23 = _mm256_fmadd_pd(c(k[3]), r, c(k[2]));
    let p45 = _mm256_fmadd_pd(c(k[5]), r, c(k[4]));
    let p67 = _mm256_fmadd_pd(c(k[7]), r, c(k[6]));
    let p89 = _mm256_fmadd_pd(c(k[9]), r, c(k[8]));
    let p1011 = _mm256_fmadd_pd(c(k[11]), r, c(k[10]));
    let q0 = _mm256_fmadd_pd(p23, r2, p01);
    let q1 = _mm256_fmadd_pd(p67, r2, p45);
    let q2 = _mm256_fmadd_pd(p1011, r2, p89);
    let s0 = _mm256_fmadd_pd(q1, r4, q0);
    let s1 = _mm256_fmadd_pd(c(k[12]), r4, q2);
    let e = _mm256_fmadd_pd(s1, r8, s0);
    let bits = _mm256_slli_epi64::<52>(_mm256_add_epi64(
        _mm256_sub_epi64(_mm256_castpd_si256(t), _mm256_set1_epi64x(MAGIC.to_bits() as i64)),
        _mm256_set1_epi64x(1023),
    ));
    let large = _mm256_cmp_pd::<_CMP_GT_OQ>(a, c(0.625));
    let num = _mm256_blendv_pd(p, c(2.0), large);
    let den = _mm256_blendv_pd(q, _mm256_fmadd_pd(e, _mm256_castsi256_pd(bits), c(1.0)), large);
    let ratio = _mm256_div_pd(num, den);
    let small = _mm256_fmadd_pd(_mm256_mul_pd(xv, s), ratio, xv);
    let big = _mm256_sub_pd(c(1.0), ratio);
    let res = _mm256_blendv_pd(small, big, large);
    _mm256_or_pd(_mm256_andnot_pd(sign, res), _mm256_and_pd(sign, xv))
}

#[inline(always)]
unsafe fn activate(act: Activation, v: __m256d) -> __m256d {
    match act {
        Activation::Tanh => tanh(v),
        Activation::Sigmoid => {
            let mut a = [0.0; LANES];
            _mm256_storeu_pd(a.as_mut_ptr(), v);
            let s = a.map(|u| 1.0 / (1.0 + (-u).exp()));
            _mm256_loadu_pd(s.as_ptr())
        }
        Activation::Linear => v,
    }
}

/// Zeroes a layer's padded units `n_out .. stride` in `v` (they lie in its last chunk): a
/// masked vector store, where a loop would become a call to `memset`.
#[inline(always)]
unsafe fn zero_padding(l: Layer, v: *mut f64) {
    if l.n_out < l.stride {
        let last = v.add(l.stride - LANES);
        let keep = (l.n_out + LANES - l.stride) as i64;
        let mask = _mm256_cmpgt_epi64(_mm256_set1_epi64x(keep), _mm256_setr_epi64x(0, 1, 2, 3));
        let kept = _mm256_and_pd(_mm256_loadu_pd(last), _mm256_castsi256_pd(mask));
        _mm256_storeu_pd(last, kept);
    }
}

/// `(s₀ + s₁) + (s₂ + s₃)`.
#[inline(always)]
unsafe fn hsum(s: __m256d) -> f64 {
    let t = _mm_hadd_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd::<1>(s));
    _mm_cvtsd_f64(_mm_add_sd(t, _mm_unpackhi_pd(t, t)))
}

/// The forward pass of every layer (see `forward_kernel`).
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn forward(layers: &[Layer], w: &[f64], b: &[f64], act: &mut [f64]) {
    let (wp, bp, ap) = (w.as_ptr(), b.as_ptr(), act.as_mut_ptr());
    let mut x0 = 0usize;
    for &l in layers {
        debug_assert!(l.w + l.w_len() <= w.len() && l.b + l.stride <= b.len());
        debug_assert!(l.a + l.stride <= act.len() && x0 + l.in_stride <= l.a);
        let (x, wl, bl, z) = (ap.add(x0) as *const f64, wp.add(l.w), bp.add(l.b), ap.add(l.a));
        if l.narrow {
            narrow_forward(l, x, wl, bl, z);
        } else {
            match l.stride / LANES {
                1 => wide_forward::<1>(l, x, wl, bl, z, 0),
                2 => wide_forward::<2>(l, x, wl, bl, z, 0),
                3 => wide_forward::<3>(l, x, wl, bl, z, 0),
                4 => wide_forward::<4>(l, x, wl, bl, z, 0),
                5 => wide_forward::<5>(l, x, wl, bl, z, 0),
                6 => wide_forward::<6>(l, x, wl, bl, z, 0),
                7 => wide_forward::<7>(l, x, wl, bl, z, 0),
                8 => wide_forward::<8>(l, x, wl, bl, z, 0),
                chunks => {
                    let mut c0 = 0;
                    while c0 < chunks {
                        match chunks - c0 {
                            1 => wide_forward::<1>(l, x, wl, bl, z, c0),
                            2 => wide_forward::<2>(l, x, wl, bl, z, c0),
                            3 => wide_forward::<3>(l, x, wl, bl, z, c0),
                            4 => wide_forward::<4>(l, x, wl, bl, z, c0),
                            5 => wide_forward::<5>(l, x, wl, bl, z, c0),
                            6 => wide_forward::<6>(l, x, wl, bl, z, c0),
                            7 => wide_forward::<7>(l, x, wl, bl, z, c0),
                            _ => wide_forward::<8>(l, x, wl, bl, z, c0),
                        }
                        c0 += MAX_CHUNKS;
                    }
                }
            }
        }
        // Padded units stay exactly zero (a sigmoid would make them ½).
        zero_padding(l, z);
        x0 = l.a;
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
    z: *mut f64,
    c0: usize,
) {
    let split = C <= SPLIT_MAX;
    let mut acc = [_mm256_setzero_pd(); C];
    let mut odd = [_mm256_setzero_pd(); C];
    if l.bias {
        each_chunk!(C, |c| {
            acc[c] = _mm256_loadu_pd(b.add((c0 + c) * LANES));
        });
    }
    let mut i = 0;
    if split {
        while i + 1 < l.n_in {
            let (xa, xb) = (splat(*x.add(i)), splat(*x.add(i + 1)));
            let (ra, rb) =
                (w.add(i * l.stride + c0 * LANES), w.add((i + 1) * l.stride + c0 * LANES));
            each_chunk!(C, |c| {
                acc[c] = _mm256_fmadd_pd(xa, _mm256_loadu_pd(ra.add(c * LANES)), acc[c]);
                odd[c] = _mm256_fmadd_pd(xb, _mm256_loadu_pd(rb.add(c * LANES)), odd[c]);
            });
            i += 2;
        }
    }
    while i < l.n_in {
        let xa = splat(*x.add(i));
        let ra = w.add(i * l.stride + c0 * LANES);
        each_chunk!(C, |c| {
            acc[c] = _mm256_fmadd_pd(xa, _mm256_loadu_pd(ra.add(c * LANES)), acc[c]);
        });
        i += 1;
    }
    each_chunk!(C, |c| {
        let s = if split { _mm256_add_pd(acc[c], odd[c]) } else { acc[c] };
        _mm256_storeu_pd(z.add((c0 + c) * LANES), activate(l.act, s));
    });
}

/// A narrow layer: each unit's dot product four inputs at a time (see `narrow_forward`).
#[inline(always)]
unsafe fn narrow_forward(l: Layer, x: *const f64, w: *const f64, b: *const f64, z: *mut f64) {
    let mut zs = [0.0; LANES];
    for (u, zu) in zs.iter_mut().enumerate().take(l.n_out) {
        let row = w.add(u * l.in_stride);
        let (mut even, mut odd) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        let chunks = l.in_stride / LANES;
        let mut c = 0;
        while c + 1 < chunks {
            even = _mm256_fmadd_pd(
                _mm256_loadu_pd(x.add(c * LANES)),
                _mm256_loadu_pd(row.add(c * LANES)),
                even,
            );
            odd = _mm256_fmadd_pd(
                _mm256_loadu_pd(x.add((c + 1) * LANES)),
                _mm256_loadu_pd(row.add((c + 1) * LANES)),
                odd,
            );
            c += 2;
        }
        if c < chunks {
            even = _mm256_fmadd_pd(
                _mm256_loadu_pd(x.add(c * LANES)),
                _mm256_loadu_pd(row.add(c * LANES)),
                even,
            );
        }
        let dot = hsum(_mm256_add_pd(even, odd));
        *zu = if l.bias { *b.add(u) + dot } else { dot };
    }
    _mm256_storeu_pd(z, activate(l.act, _mm256_loadu_pd(zs.as_ptr())));
}

/// The backward pass and SGD step of every layer (see `backward_kernel`); whether every updated
/// parameter is finite.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn backward(
    layers: &[Layer],
    w: &mut [f64],
    b: &mut [f64],
    act: &[f64],
    delta: &mut [f64],
    rate: &[f64],
) -> bool {
    let (wp, bp, ap, dp) = (w.as_mut_ptr(), b.as_mut_ptr(), act.as_ptr(), delta.as_mut_ptr());
    let mut check = _mm256_setzero_pd();
    for li in (0..layers.len()).rev() {
        let l = layers[li];
        debug_assert!(l.w + l.w_len() <= w.len() && l.b + l.stride <= b.len());
        debug_assert!(l.a + l.stride <= act.len() && act.len() == delta.len());
        let (y, d) = (ap.add(l.a), dp.add(l.a));
        let chunks = l.stride / LANES;
        match l.act {
            Activation::Tanh => {
                for c in 0..chunks {
                    let (yc, dc) = (_mm256_loadu_pd(y.add(c * LANES)), d.add(c * LANES));
                    let f = _mm256_sub_pd(splat(1.0), _mm256_mul_pd(yc, yc));
                    _mm256_storeu_pd(dc, _mm256_mul_pd(_mm256_loadu_pd(dc), f));
                }
            }
            Activation::Sigmoid => {
                for c in 0..chunks {
                    let (yc, dc) = (_mm256_loadu_pd(y.add(c * LANES)), d.add(c * LANES));
                    let f = _mm256_mul_pd(yc, _mm256_sub_pd(splat(1.0), yc));
                    _mm256_storeu_pd(dc, _mm256_mul_pd(_mm256_loadu_pd(dc), f));
                }
            }
            Activation::Linear => {}
        }
        zero_padding(l, d);
        let x0 = if li == 0 { 0 } else { layers[li - 1].a };
        let x = ap.add(x0);
        let g = if li > 0 { dp.add(x0) } else { std::ptr::null_mut() };
        let (wl, bl, r) = (wp.add(l.w), bp.add(l.b), rate[li]);
        if l.narrow {
            narrow_backward(l, x, d, wl, bl, g, r, &mut check);
        } else {
            match l.stride / LANES {
                1 => wide_backward::<1>(l, x, d, wl, bl, g, r, 0, &mut check),
                2 => wide_backward::<2>(l, x, d, wl, bl, g, r, 0, &mut check),
                3 => wide_backward::<3>(l, x, d, wl, bl, g, r, 0, &mut check),
                4 => wide_backward::<4>(l, x, d, wl, bl, g, r, 0, &mut check),
                5 => wide_backward::<5>(l, x, d, wl, bl, g, r, 0, &mut check),
                6 => wide_backward::<6>(l, x, d, wl, bl, g, r, 0, &mut check),
                7 => wide_backward::<7>(l, x, d, wl, bl, g, r, 0, &mut check),
                8 => wide_backward::<8>(l, x, d, wl, bl, g, r, 0, &mut check),
                chunks => {
                    let mut c0 = 0;
                    while c0 < chunks {
                        let k = &mut check;
                        match chunks - c0 {
                            1 => wide_backward::<1>(l, x, d, wl, bl, g, r, c0, k),
                            2 => wide_backward::<2>(l, x, d, wl, bl, g, r, c0, k),
                            3 => wide_backward::<3>(l, x, d, wl, bl, g, r, c0, k),
                            4 => wide_backward::<4>(l, x, d, wl, bl, g, r, c0, k),
                            5 => wide_backward::<5>(l, x, d, wl, bl, g, r, c0, k),
                            6 => wide_backward::<6>(l, x, d, wl, bl, g, r, c0, k),
                            7 => wide_backward::<7>(l, x, d, wl, bl, g, r, c0, k),
                            _ => wide_backward::<8>(l, x, d, wl, bl, g, r, c0, k),
                        }
                        c0 += MAX_CHUNKS;
                    }
                }
            }
        }
    }
    let mut c = [0.0; LANES];
    _mm256_storeu_pd(c.as_mut_ptr(), check);
    c.iter().all(|v| v.to_bits() == 0)
}

/// The portable kernel's tree over `C` chunks (halves added pairwise until one is left),
/// written out for each `C`.
#[inline(always)]
unsafe fn tree<const C: usize>(p: &[__m256d; C]) -> __m256d {
    let a = |x, y| _mm256_add_pd(x, y);
    let q = |k: usize| p[k.min(C - 1)];
    match C {
        1 => q(0),
        2 => a(q(0), q(1)),
        3 => a(a(q(0), q(2)), q(1)),
        4 => a(a(q(0), q(2)), a(q(1), q(3))),
        5 => a(a(a(q(0), q(3)), q(2)), a(q(1), q(4))),
        6 => a(a(a(q(0), q(3)), a(q(2), q(5))), a(q(1), q(4))),
        7 => a(a(a(q(0), q(4)), a(q(2), q(6))), a(a(q(1), q(5)), q(3))),
        _ => a(a(a(q(0), q(4)), a(q(2), q(6))), a(a(q(1), q(5)), a(q(3), q(7)))),
    }
}

/// `v − v`: +0 for a finite `v`, NaN otherwise; OR-ed into `check`.
#[inline(always)]
unsafe fn flag(check: __m256d, v: __m256d) -> __m256d {
    _mm256_or_pd(check, _mm256_sub_pd(v, v))
}

/// Chunks `c0 .. c0 + C` of a wide layer's backward pass and step (see `layer_backward`);
/// `g` (null for the first layer) receives `Σ_u W[i][u] δ[u]`, added to what it holds when
/// the layer is wider than one call (`c0 > 0`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn wide_backward<const C: usize>(
    l: Layer,
    x: *const f64,
    d: *const f64,
    w: *mut f64,
    b: *mut f64,
    g: *mut f64,
    r: f64,
    c0: usize,
    check: &mut __m256d,
) {
    let mut dc = [_mm256_setzero_pd(); C];
    each_chunk!(C, |c| {
        dc[c] = _mm256_loadu_pd(d.add((c0 + c) * LANES));
    });
    // One flag register for the layer: its OR chain is one cycle a link, and a register a
    // chunk would spill the chunks' products to the stack.
    let mut chk = *check;
    for i in 0..l.n_in {
        let s = splat(-r * *x.add(i));
        let row = w.add(i * l.stride + c0 * LANES);
        let mut prod = [_mm256_setzero_pd(); C];
        each_chunk!(C, |c| {
            let wc = _mm256_loadu_pd(row.add(c * LANES));
            prod[c] = _mm256_mul_pd(wc, dc[c]);
            let v = _mm256_fmadd_pd(s, dc[c], wc);
            _mm256_storeu_pd(row.add(c * LANES), v);
            chk = flag(chk, v);
        });
        if !g.is_null() {
            let s = hsum(tree(&prod));
            *g.add(i) = if c0 == 0 { s } else { *g.add(i) + s };
        }
    }
    if l.bias {
        each_chunk!(C, |c| {
            let bc = b.add((c0 + c) * LANES);
            let v = _mm256_fmadd_pd(splat(-r), dc[c], _mm256_loadu_pd(bc));
            _mm256_storeu_pd(bc, v);
            chk = flag(chk, v);
        });
    }
    *check = chk;
}

/// A narrow layer's backward pass and step (see `narrow_backward`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn narrow_backward(
    l: Layer,
    x: *const f64,
    d: *const f64,
    w: *mut f64,
    b: *mut f64,
    g: *mut f64,
    r: f64,
    check: &mut __m256d,
) {
    let chunks = l.in_stride / LANES;
    let mut chk = _mm256_setzero_pd();
    for u in 0..l.n_out {
        let du = *d.add(u);
        let (dv, s) = (splat(du), splat(-r * du));
        let row = w.add(u * l.in_stride);
        for c in 0..chunks {
            let wc = _mm256_loadu_pd(row.add(c * LANES));
            if !g.is_null() {
                let gc = g.add(c * LANES);
                let prev = if u == 0 { _mm256_setzero_pd() } else { _mm256_loadu_pd(gc) };
                _mm256_storeu_pd(gc, _mm256_fmadd_pd(wc, dv, prev));
            }
            let v = _mm256_fmadd_pd(s, _mm256_loadu_pd(x.add(c * LANES)), wc);
            _mm256_storeu_pd(row.add(c * LANES), v);
            chk = flag(chk, v);
        }
        if l.bias {
            let v = (-r).mul_add(du, *b.add(u));
            *b.add(u) = v;
            chk = flag(chk, _mm256_set1_pd(v));
        }
    }
    *check = _mm256_or_pd(*check, chk);
}
