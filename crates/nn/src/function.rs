//! Activation functions of dense layers and the known functions of preorganized units.

use serde::{Deserialize, Serialize};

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
            Activation::Tanh => z.tanh(),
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
            Resolved::Tanh => z.tanh(),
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
                let t = z.tanh();
                1.0 - t * t
            }
            Resolved::User(u) => (u.df)(z),
        }
    }
}
