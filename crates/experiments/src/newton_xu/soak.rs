//! A soak of on-line feedback-error learning: Experiment I on the SM²-like arm trained on the
//! stochastic scheme for hours of simulated time, probed every `every` seconds on the fixed
//! test sequence (a copy, learning off), with the process's resident memory read at each
//! probe. For `examples/soak.rs`, not the test suite.

use neuromotor_control::{simulate, Architecture, RunConfig};
use neuromotor_robot::Plant;
use serde::{Deserialize, Serialize};

use super::{
    fel, run_on_sm2, sm2_plant, sm2_scheme, sm2_sensors, sm2_test_sequence, Offset, Sm2Setup,
    SM2_START,
};
use crate::Result;

/// One probe of the soak.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Probe {
    /// Simulated training time so far, s.
    pub t: f64,
    /// Test MSE per joint on the fixed test sequence, rad².
    pub mse: Vec<f64>,
    /// Resident memory of the process, bytes (0 where `/proc` is not available).
    pub rss: u64,
    /// Every torque of the chunk was finite.
    pub finite: bool,
    /// The divergence guard had tripped.
    pub diverged: bool,
}

/// The process's resident set size in bytes (Linux `/proc/self/statm`), 0 elsewhere.
pub fn resident_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1).and_then(|p| p.parse::<u64>().ok()))
        .map_or(0, |pages| pages * 4096)
}

/// Trains for `hours` of simulated time, probing every `every` seconds; `progress` gets each
/// probe as it is taken.
///
/// # Errors
/// Those of the plant and controller.
pub fn soak(
    s: &Sm2Setup,
    seed: u64,
    hours: f64,
    every: f64,
    mut progress: impl FnMut(&Probe),
) -> Result<Vec<Probe>> {
    let mut f = fel(s, Architecture::Standard, seed)?;
    let mut scheme = sm2_scheme(&SM2_START, seed)?;
    let mut plant = sm2_plant(s)?;
    plant.reset(&SM2_START, &[0.0; 3])?;
    let test = sm2_test_sequence(s)?;
    let chunks = (hours * 3600.0 / every).round() as usize;
    let mut out = Vec::with_capacity(chunks);
    let mut t0 = 0.0;
    for c in 0..chunks {
        let cfg = RunConfig {
            dt: s.dt,
            duration: every,
            sensors: sm2_sensors(s, seed + c as u64),
            log: false,
        };
        let r = simulate(&mut plant, &mut f, &mut Offset(&mut scheme, t0), &cfg)?;
        t0 += every;
        let finite = r.mse.iter().all(|m| m.is_finite()) && plant.q().iter().all(|q| q.is_finite());
        let mut probe = f.clone();
        probe.freeze(true);
        let mut seq = test.clone();
        let rt = run_on_sm2(&mut probe, &mut seq, s, test.duration(), false, seed)?;
        let p = Probe {
            t: t0,
            mse: rt.mse,
            rss: resident_bytes(),
            finite,
            diverged: f.status().diverged.is_some(),
        };
        progress(&p);
        out.push(p);
    }
    Ok(out)
}
