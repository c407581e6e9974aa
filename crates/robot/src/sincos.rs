//! Sines and cosines of a whole state at once (the joint transforms of one dynamics pass):
//! Cody–Waite reduction to the quadrant, `|r| ≤ π/4`, and Cephes' minimax polynomials, four
//! lanes at a time with AVX2 + FMA when the processor has them (detected at run time), the
//! same steps lane by lane otherwise. Within 2.3 × 10⁻¹⁶ (absolute) of libm for |x| ≤ 10⁴ (tested);
//! larger angles go to libm.

use crate::lanes::F4;

/// Beyond this |x| the reduction's three-part π/2 loses digits: libm takes over.
const LIMIT: f64 = 1.0e5;

const P1: f64 = 1.570_796_251_296_997; // π/2 in three parts (Cephes' DP1–DP3, doubled)
const P2: f64 = 7.549_789_415_861_596e-8;
const P3: f64 = 5.390_302_858_158_119e-15;
const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 × 2^52

const S: [f64; 6] = [
    1.589_623_015_765_465_7e-10,
    -2.505_074_776_285_780_7e-8,
    2.755_731_362_138_572_5e-6,
    -1.984_126_982_958_954e-4,
    8.333_333_333_322_118e-3,
    -1.666_666_666_666_663e-1,
];
const C: [f64; 6] = [
    -1.135_853_652_138_768_2e-11,
    2.087_570_084_197_473e-9,
    -2.755_731_417_929_674e-7,
    2.480_158_728_885_170_5e-5,
    -1.388_888_888_887_305_6e-3,
    4.166_666_666_666_659e-2,
];

/// `out[2k], out[2k+1] = sin q[k], cos q[k]`.
pub(crate) fn sincos_into(q: &[f64], out: &mut [f64]) {
    debug_assert!(out.len() >= 2 * q.len());
    #[cfg(target_arch = "x86_64")]
    if crate::lanes::avx2() {
        // SAFETY: AVX2 and FMA were detected.
        return unsafe { sincos_into_avx2(q, out) };
    }
    for (k, &x) in q.iter().enumerate() {
        let (s, c) = sincos1(x);
        out[2 * k] = s;
        out[2 * k + 1] = c;
    }
    libm_beyond_limit(q, out);
}

/// Angles beyond [`LIMIT`] (and NaN) are libm's, element by element, so that a value's sine
/// does not depend on the values computed beside it.
#[inline]
fn libm_beyond_limit(q: &[f64], out: &mut [f64]) {
    for (k, x) in q.iter().enumerate() {
        if !(x.abs() <= LIMIT) {
            let (s, c) = x.sin_cos();
            out[2 * k] = s;
            out[2 * k + 1] = c;
        }
    }
}

/// The four-state form: `out[2k], out[2k+1]` = the sines and cosines of the lanes of `q[k]`,
/// each lane equal to [`sincos_into`] of that value.
pub(crate) fn sincos_lanes(q: &[F4], out: &mut [F4]) {
    debug_assert!(out.len() >= 2 * q.len());
    for (k, x) in q.iter().enumerate() {
        #[cfg(target_arch = "x86_64")]
        let (s, c) = if crate::lanes::avx2() {
            // SAFETY: AVX2 and FMA were detected.
            unsafe { sincos4_avx2(x.0) }
        } else {
            sincos4_scalar(x.0)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let (s, c) = sincos4_scalar(x.0);
        out[2 * k] = F4(s);
        out[2 * k + 1] = F4(c);
        for l in 0..4 {
            if !(x.0[l].abs() <= LIMIT) {
                let (s, c) = x.0[l].sin_cos();
                out[2 * k].0[l] = s;
                out[2 * k + 1].0[l] = c;
            }
        }
    }
}

fn sincos4_scalar(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    let (mut s, mut c) = ([0.0; 4], [0.0; 4]);
    for l in 0..4 {
        (s[l], c[l]) = sincos1(x[l]);
    }
    (s, c)
}

/// One lane, the baseline build.
fn sincos1(x: f64) -> (f64, f64) {
    let t = x * std::f64::consts::FRAC_2_PI + MAGIC;
    let k = t - MAGIC;
    let quadrant = t.to_bits() & 3;
    let r = ((x - k * P1) - k * P2) - k * P3;
    let z = r * r;
    let ps = ((((S[0] * z + S[1]) * z + S[2]) * z + S[3]) * z + S[4]) * z + S[5];
    let pc = ((((C[0] * z + C[1]) * z + C[2]) * z + C[3]) * z + C[4]) * z + C[5];
    let sr = r + r * z * ps;
    let cr = 1.0 - 0.5 * z + z * z * pc;
    let (s, c) = if quadrant & 1 == 1 { (cr, sr) } else { (sr, cr) };
    let s = if quadrant & 2 == 2 { -s } else { s };
    let c = if (quadrant + 1) & 2 == 2 { -c } else { c };
    (s, c)
}

/// [`sincos_into`] with AVX2: four angles a step read and written in place (masked at the
/// end: a vector read of numbers just stored one by one would stall the processor's store
/// forwarding), the pairs interleaved in registers; the angles beyond [`LIMIT`] (rare)
/// found by one compare a step.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn sincos_into_avx2(q: &[f64], out: &mut [f64]) {
    use std::arch::x86_64::*;
    let n = q.len();
    assert!(out.len() >= 2 * n);
    let abs = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
    let limit = _mm256_set1_pd(LIMIT);
    let lanes =
        |m: usize| _mm256_setr_epi64x(-1, -((m > 1) as i64), -((m > 2) as i64), -((m > 3) as i64));
    let (mut beyond, mut k) = (0, 0);
    while k < n {
        let m = (n - k).min(4);
        // SAFETY: lanes k..k + m of q, and 2k..2(k + m) of out (asserted), are in bounds;
        // the masked lanes are neither read nor written.
        let xv = if m == 4 {
            _mm256_loadu_pd(q.as_ptr().add(k))
        } else {
            _mm256_maskload_pd(q.as_ptr().add(k), lanes(m))
        };
        // NaN compares "not ≤" too.
        beyond |= _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_NLE_UQ>(_mm256_and_pd(xv, abs), limit));
        let (s, c) = sincos4_v(xv);
        let (lo, hi) = (_mm256_unpacklo_pd(s, c), _mm256_unpackhi_pd(s, c));
        let first = _mm256_permute2f128_pd::<0x20>(lo, hi);
        let second = _mm256_permute2f128_pd::<0x31>(lo, hi);
        let o = out.as_mut_ptr().add(2 * k);
        if m == 4 {
            _mm256_storeu_pd(o, first);
            _mm256_storeu_pd(o.add(4), second);
        } else {
            _mm256_maskstore_pd(o, lanes(2 * m), first);
            if m > 2 {
                _mm256_maskstore_pd(o.add(4), lanes(2 * m - 4), second);
            }
        }
        k += m;
    }
    if beyond != 0 {
        libm_beyond_limit(q, out);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn sincos4_avx2(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    use std::arch::x86_64::*;
    let (s, c) = sincos4_v(_mm256_loadu_pd(x.as_ptr()));
    let (mut so, mut co) = ([0.0; 4], [0.0; 4]);
    _mm256_storeu_pd(so.as_mut_ptr(), s);
    _mm256_storeu_pd(co.as_mut_ptr(), c);
    (so, co)
}

/// The four-lane sine and cosine: Cody–Waite reduction and Cephes' polynomials.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn sincos4_v(
    xv: std::arch::x86_64::__m256d,
) -> (std::arch::x86_64::__m256d, std::arch::x86_64::__m256d) {
    use std::arch::x86_64::*;
    let v = |a: f64| _mm256_set1_pd(a);
    let t = _mm256_fmadd_pd(xv, v(std::f64::consts::FRAC_2_PI), v(MAGIC));
    let k = _mm256_sub_pd(t, v(MAGIC));
    let quadrant = _mm256_and_si256(_mm256_castpd_si256(t), _mm256_set1_epi64x(3));
    let r = _mm256_fnmadd_pd(k, v(P1), xv);
    let r = _mm256_fnmadd_pd(k, v(P2), r);
    let r = _mm256_fnmadd_pd(k, v(P3), r);
    let z = _mm256_mul_pd(r, r);
    let mut ps = v(S[0]);
    let mut pc = v(C[0]);
    for i in 1..6 {
        ps = _mm256_fmadd_pd(ps, z, v(S[i]));
        pc = _mm256_fmadd_pd(pc, z, v(C[i]));
    }
    let sr = _mm256_fmadd_pd(_mm256_mul_pd(r, z), ps, r);
    let cr = _mm256_fmadd_pd(_mm256_mul_pd(z, z), pc, _mm256_fnmadd_pd(v(0.5), z, v(1.0)));
    let one = _mm256_set1_epi64x(1);
    let two = _mm256_set1_epi64x(2);
    let swap = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(quadrant, one), one));
    let s = _mm256_blendv_pd(sr, cr, swap);
    let c = _mm256_blendv_pd(cr, sr, swap);
    let neg_s = _mm256_cmpeq_epi64(_mm256_and_si256(quadrant, two), two);
    let neg_c = _mm256_cmpeq_epi64(_mm256_and_si256(_mm256_add_epi64(quadrant, one), two), two);
    let sign = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MIN));
    let s = _mm256_xor_pd(s, _mm256_and_pd(sign, _mm256_castsi256_pd(neg_s)));
    let c = _mm256_xor_pd(c, _mm256_and_pd(sign, _mm256_castsi256_pd(neg_c)));
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_length_gives_each_angle_its_own_numbers_and_writes_only_its_pairs() {
        let values = [0.3, -2.0, 1e6, 7.5, f64::NAN, -0.0, 1e-9, 3.2, -1e5 - 1.0];
        for n in 0..=values.len() {
            for shift in 0..values.len() {
                let q: Vec<f64> = (0..n).map(|k| values[(k + shift) % values.len()]).collect();
                let mut out = vec![42.0; 2 * n + 3];
                sincos_into(&q, &mut out);
                for (k, x) in q.iter().enumerate() {
                    let mut one = [0.0; 2];
                    sincos_into(&[*x], &mut one);
                    let same =
                        |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
                    assert!(
                        same(out[2 * k], one[0]) && same(out[2 * k + 1], one[1]),
                        "{n} {k} {x}"
                    );
                }
                assert!(out[2 * n..].iter().all(|&v| v == 42.0), "{n}: wrote past its pairs");
            }
        }
    }

    #[test]
    fn batched_sincos_is_within_2_3e_16_of_libm() {
        let mut worst: f64 = 0.0;
        let mut worst1: f64 = 0.0;
        let mut out = [0.0; 14];
        for i in 0..200_000 {
            let base = -1.0e4 + 2.0e4 * i as f64 / 200_000.0;
            let q: Vec<f64> =
                (0..7).map(|k| base * (1.0 - 0.13 * k as f64) + 1e-3 * k as f64).collect();
            sincos_into(&q, &mut out);
            for (k, x) in q.iter().enumerate() {
                let (s, c) = x.sin_cos();
                worst = worst.max((out[2 * k] - s).abs()).max((out[2 * k + 1] - c).abs());
                let (s1, c1) = sincos1(*x);
                worst1 = worst1.max((s1 - s).abs()).max((c1 - c).abs());
            }
        }
        assert!(worst <= 2.3e-16 && worst1 <= 2.3e-16, "{worst:e} {worst1:e}");
        // Beyond the limit, libm; exact zeros and signs where they are exact.
        sincos_into(&[0.0, -0.0, 1e6, f64::NAN], &mut out[..8]);
        assert_eq!((out[0], out[1]), (0.0, 1.0));
        assert_eq!(out[4], 1e6f64.sin());
        assert!(out[6].is_nan());
    }
}
