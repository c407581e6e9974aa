//! The sensor chain between a plant and its controller: noise, quantization, low-pass filter.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::error::{Result, RobotError};

/// Settings of the sensor chain between a plant and its controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorConfig {
    /// Standard deviation of Gaussian noise on positions, rad.
    pub position_noise: f64,
    /// Standard deviation of Gaussian noise on velocities, rad/s.
    pub velocity_noise: f64,
    /// Encoder resolution (quantization step of positions), rad; `None` for none.
    pub encoder_resolution: Option<f64>,
    /// Cut-off of a first-order low-pass filter on positions and velocities, Hz; `None` for none.
    pub lowpass_cutoff_hz: Option<f64>,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            position_noise: 0.0,
            velocity_noise: 0.0,
            encoder_resolution: None,
            lowpass_cutoff_hz: None,
            seed: 0,
        }
    }
}

/// Sensor chain: noise → encoder quantization → first-order low-pass filter. What the
/// controller sees.
#[derive(Debug, Clone)]
pub struct Sensors {
    cfg: SensorConfig,
    rng: ChaCha8Rng,
    q: Vec<f64>,
    qd: Vec<f64>,
    primed: bool,
}

impl Sensors {
    /// A sensor chain for `dof` joints.
    pub fn new(cfg: SensorConfig, dof: usize) -> Result<Self> {
        let bad = |field, message: &str| {
            Err(RobotError::InvalidConfig { field, message: message.into() })
        };
        if !(cfg.position_noise >= 0.0 && cfg.position_noise.is_finite()) {
            return bad("position_noise", "must be finite and ≥ 0");
        }
        if !(cfg.velocity_noise >= 0.0 && cfg.velocity_noise.is_finite()) {
            return bad("velocity_noise", "must be finite and ≥ 0");
        }
        if cfg.encoder_resolution.is_some_and(|r| !(r > 0.0 && r.is_finite())) {
            return bad("encoder_resolution", "must be positive");
        }
        if cfg.lowpass_cutoff_hz.is_some_and(|f| !(f > 0.0 && f.is_finite())) {
            return bad("lowpass_cutoff_hz", "must be positive");
        }
        Ok(Sensors {
            cfg,
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            primed: false,
        })
    }

    /// Clears the filter (the next measurement initialises it) and reseeds the noise.
    pub fn reset(&mut self) {
        self.primed = false;
        self.rng = ChaCha8Rng::seed_from_u64(self.cfg.seed);
    }

    /// Measures `(q, q̇)` sampled every `dt` seconds into `q_out`, `qd_out`.
    pub fn measure(
        &mut self,
        q: &[f64],
        qd: &[f64],
        dt: f64,
        q_out: &mut [f64],
        qd_out: &mut [f64],
    ) {
        let alpha = match self.cfg.lowpass_cutoff_hz {
            Some(fc) if self.primed => 1.0 - (-std::f64::consts::TAU * fc * dt).exp(),
            _ => 1.0,
        };
        for i in 0..q.len() {
            let mut p = q[i];
            let mut v = qd[i];
            if self.cfg.position_noise > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                p += self.cfg.position_noise * z;
            }
            if self.cfg.velocity_noise > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                v += self.cfg.velocity_noise * z;
            }
            if let Some(r) = self.cfg.encoder_resolution {
                p = (p / r).round() * r;
            }
            self.q[i] += alpha * (p - self.q[i]);
            self.qd[i] += alpha * (v - self.qd[i]);
            q_out[i] = self.q[i];
            qd_out[i] = self.qd[i];
        }
        self.primed = true;
    }
}
