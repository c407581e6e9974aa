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
}
