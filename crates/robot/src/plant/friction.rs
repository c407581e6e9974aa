//! Joint friction: viscous, Coulomb (smoothed by tanh) and an optional Stribeck effect.

use crate::chain::Friction;

/// Friction torque opposing motion at velocity `v`: `b v + F(v) tanh(v / ε)`, with
/// `F(v) = Fc + (Fs − Fc) exp(−(v/vs)²)` when a Stribeck effect is given.
///
/// `smoothing` (ε, rad/s) replaces `sgn` by `tanh(v/ε)`, so the equations stay smooth enough for
/// an explicit integrator; `ε = 0` gives the discontinuous `sgn`.
#[inline]
pub fn friction_torque(f: &Friction, v: f64, smoothing: f64) -> f64 {
    let level = match f.stribeck {
        Some(s) => f.coulomb + (s.static_friction - f.coulomb) * (-(v / s.velocity).powi(2)).exp(),
        None => f.coulomb,
    };
    let sign = if smoothing > 0.0 {
        (v / smoothing).tanh()
    } else {
        v.signum() * (v != 0.0) as i32 as f64
    };
    f.viscous * v + level * sign
}

/// `d friction_torque / dv` at `v` (for implicit integration); with `smoothing` 0 the
/// derivative of the viscous part only.
#[inline]
pub fn friction_slope(f: &Friction, v: f64, smoothing: f64) -> f64 {
    let (level, dlevel) = match f.stribeck {
        Some(s) => {
            let e = (-(v / s.velocity).powi(2)).exp();
            let d = s.static_friction - f.coulomb;
            (f.coulomb + d * e, d * e * (-2.0 * v / (s.velocity * s.velocity)))
        }
        None => (f.coulomb, 0.0),
    };
    if smoothing > 0.0 {
        let t = (v / smoothing).tanh();
        f.viscous + dlevel * t + level * (1.0 - t * t) / smoothing
    } else {
        f.viscous + dlevel * v.signum()
    }
}
