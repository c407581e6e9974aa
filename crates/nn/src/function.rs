//! Activation functions of dense layers and the known functions of preorganized units.

use serde::{Deserialize, Serialize};

/// `tanh(x)` to within 2 ulp (4e-16 relative), about twice as fast as libm's: Cephes' rational
/// approximation for |x| ≤ 0.625, `1 − 2 / (e^{2|x|} + 1)` above.
#[inline]
pub fn tanh(x: f64) -> f64 {
    let a = x.abs();
    if a > 0.625 {
        if a > 22.0 {
            return 1.0f64.copysign(x);
        }
        let s = (2.0 * a).exp();
        (1.0 - 2.0 / (s + 1.0)).copysign(x)
    } else {
        let s = x * x;
        let p = (-9.643_991_794_250_523e-1 * s - 9.928_772_310_019_186e1) * s
            - 1.614_687_684_417_084_5e3;
        let q = ((s + 1.128_116_784_916_329_3e2) * s + 2.235_488_390_601_004_5e3) * s
            + 4.844_063_053_251_255e3;
        x + x * s * (p / q)
    }
}

/// [`tanh`] of every entry of `z` into `a` (of the same length), each entry the number
/// [`tanh`] gives it, without a branch on the data: the rational form for every entry (a loop
/// the compiler vectorises), then the exponential form for the entries it does not serve,
/// gathered first. (On pre-activations near unit scale about half the entries take each form,
/// so the scalar function's branch is a coin toss the processor mispredicts half the time.)
///
/// Built for AVX2 when the processor has it (chosen at run time): four entries a step, the same
/// operations (no fused multiply-adds), so the same numbers.
pub fn tanh_slice(z: &[f64], a: &mut [f64]) {
    assert_eq!(z.len(), a.len(), "tanh_slice: lengths");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 was detected.
        return unsafe { tanh_slice_avx2(z, a) };
    }
    tanh_slice_impl(z, a);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn tanh_slice_avx2(z: &[f64], a: &mut [f64]) {
    tanh_slice_impl(z, a);
}

#[inline(always)]
fn tanh_slice_impl(z: &[f64], a: &mut [f64]) {
    const CHUNK: usize = 64;
    for (z, a) in z.chunks(CHUNK).zip(a.chunks_mut(CHUNK)) {
        for (&x, a) in z.iter().zip(a.iter_mut()) {
            let s = x * x;
            let p = (-9.643_991_794_250_523e-1 * s - 9.928_772_310_019_186e1) * s
                - 1.614_687_684_417_084_5e3;
            let q = ((s + 1.128_116_784_916_329_3e2) * s + 2.235_488_390_601_004_5e3) * s
                + 4.844_063_053_251_255e3;
            *a = x + x * s * (p / q);
        }
        let mut large = [0u8; CHUNK];
        let mut n = 0;
        for (i, &x) in z.iter().enumerate() {
            large[n] = i as u8;
            n += usize::from(x.abs() > 0.625);
        }
        for &i in &large[..n] {
            let x = z[usize::from(i)];
            let ax = x.abs();
            a[usize::from(i)] = if ax > 22.0 {
                1.0f64.copysign(x)
            } else {
                (1.0 - 2.0 / ((2.0 * ax).exp() + 1.0)).copysign(x)
            };
        }
    }
}

/// Activation of a dense layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// Logistic sigmoid `1 / (1 + e^−z)`, range (0, 1) (Tsuji & Ito's Eq. 3).
    Sigmoid,
    /// Tanh-like sigmoid, range (−1, 1) (Newton & Xu's hidden units).
    Tanh,
    /// Identity (output layers).
    Linear,
}

impl Activation {
    /// `f(z)`.
    #[inline]
    pub fn apply(self, z: f64) -> f64 {
        match self {
            Activation::Sigmoid => 1.0 / (1.0 + (-z).exp()),
            Activation::Tanh => tanh(z),
            Activation::Linear => z,
        }
    }

    /// `f'(z)` written in terms of the output `y = f(z)`.
    #[inline]
    pub fn derivative_from_output(self, y: f64) -> f64 {
        match self {
            Activation::Sigmoid => y * (1.0 - y),
            Activation::Tanh => 1.0 - y * y,
            Activation::Linear => 1.0,
        }
    }
}

/// A user-supplied differentiable function: `f` and its derivative `df`.
#[derive(Clone, Copy)]
pub struct UserFunction {
    /// Name used in specs (`{"custom": "name"}`).
    pub name: &'static str,
    /// The function.
    pub f: fn(f64) -> f64,
    /// Its derivative.
    pub df: fn(f64) -> f64,
}

impl std::fmt::Debug for UserFunction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "UserFunction({})", self.name)
    }
}

/// The known function of a preorganized unit, applied to a weighted sum of its inputs.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Function {
    /// `sin z`.
    Sin,
    /// `cos z`.
    Cos,
    /// `z²`.
    Square,
    /// `z` (a linear unit).
    Identity,
    /// `sgn z` (derivative taken as 0; for Coulomb friction terms).
    Sign,
    /// `tanh(z)`, a smooth sign.
    Tanh,
    /// A function registered under this name when the network is built
    /// ([`crate::Network::with_functions`]).
    Custom(String),
}

/// A function resolved for evaluation (custom ones bound to their code).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Resolved {
    Sin,
    Cos,
    Square,
    Identity,
    Sign,
    Tanh,
    User(UserFunction),
}

impl Resolved {
    #[inline]
    pub(crate) fn apply(self, z: f64) -> f64 {
        match self {
            Resolved::Sin => z.sin(),
            Resolved::Cos => z.cos(),
            Resolved::Square => z * z,
            Resolved::Identity => z,
            Resolved::Sign => {
                if z > 0.0 {
                    1.0
                } else if z < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Resolved::Tanh => tanh(z),
            Resolved::User(u) => (u.f)(z),
        }
    }

    #[inline]
    pub(crate) fn derivative(self, z: f64) -> f64 {
        match self {
            Resolved::Sin => z.cos(),
            Resolved::Cos => -z.sin(),
            Resolved::Square => 2.0 * z,
            Resolved::Identity => 1.0,
            Resolved::Sign => 0.0,
            Resolved::Tanh => {
                let t = tanh(z);
                1.0 - t * t
            }
            Resolved::User(u) => (u.df)(z),
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn fast_tanh_is_within_two_ulp_of_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..=400_000 {
            let x = -25.0 + 50.0 * i as f64 / 400_000.0;
            let t = x.tanh();
            if t != 0.0 {
                worst = worst.max(((super::tanh(x) - t) / t).abs());
            }
        }
        for x in [1e-300, 1e-12, 1e-6, 0.3, 0.625, 0.6250001, 21.9, 22.1, 1e3] {
            worst = worst.max(((super::tanh(x) - x.tanh()) / x.tanh()).abs());
            assert_eq!(super::tanh(-x), -super::tanh(x));
        }
        assert!(worst < 5e-16, "{worst:e}");
        assert!(super::tanh(f64::NAN).is_nan());
    }

    #[test]
    fn tanh_of_a_slice_is_tanh_of_each_entry_to_the_bit() {
        let mut values: Vec<f64> =
            (0..1000).map(|i| ((i * 7919) % 1000) as f64 / 40.0 - 12.5).collect();
        values.extend([0.0, -0.0, 0.625, -0.625, 0.6250001, 22.0, 22.5, -1e300, f64::INFINITY]);
        values.extend([f64::NEG_INFINITY, f64::NAN, 1e-300, -5e-324]);
        // Every length across the chunk boundaries, every value at every position.
        for len in [0, 1, 5, 63, 64, 65, 130, values.len()] {
            for start in [0, 17, 500] {
                let z: Vec<f64> = values.iter().cycle().skip(start).take(len).copied().collect();
                let mut a = vec![f64::NAN; len];
                super::tanh_slice(&z, &mut a);
                for (x, y) in z.iter().zip(&a) {
                    assert_eq!(super::tanh(*x).to_bits(), y.to_bits(), "tanh({x})");
                }
            }
        }
    }
}
