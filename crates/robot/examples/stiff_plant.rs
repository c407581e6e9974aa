//! The flexible plant's integrators against a fine RK4 reference: the SM² under a 25 Hz PD
//! loop along a 10 s two-move trajectory (torques held over each 40 ms tick), the largest
//! link-position error over the run and the wall time per tick, for each integrator and step.
//!
//! `cargo run --release -p neuromotor-robot --example stiff_plant`

use std::time::Instant;

use neuromotor_robot::{models, FlexibleArm, Integrator, Plant, PlantConfig};

/// The 10 s run: link positions after every tick.
pub fn run(integrator: Integrator, h: f64) -> (Vec<[f64; 3]>, f64) {
    let m = models::sm2();
    let cfg = PlantConfig { gravity: m.gravity, max_step: h, integrator, ..PlantConfig::default() };
    let mut p = FlexibleArm::new(m.chain, cfg).unwrap();
    let q0 = [0.0, -0.4, 0.9];
    p.reset(&q0, &[0.0; 3]).unwrap();
    let (kp, kd) = ([40.0, 40.0, 20.0], [15.0, 15.0, 6.0]);
    let goal = |t: f64| -> [f64; 3] {
        // Two smooth moves and rests: 0–3 s out, 5–8 s back.
        let s = |a: f64, b: f64| {
            let u = ((t - a) / (b - a)).clamp(0.0, 1.0);
            u - (2.0 * std::f64::consts::PI * u).sin() / (2.0 * std::f64::consts::PI)
        };
        let w = s(0.0, 3.0) - s(5.0, 8.0);
        [q0[0] + 0.8 * w, q0[1] + 0.5 * w, q0[2] - 0.6 * w]
    };
    let mut out = Vec::with_capacity(250);
    let start = Instant::now();
    for k in 0..250 {
        let t = k as f64 * 0.04;
        let g = goal(t);
        let tau: Vec<f64> = (0..3).map(|i| kp[i] * (g[i] - p.q()[i]) - kd[i] * p.qd()[i]).collect();
        p.step(&tau, 0.04).unwrap();
        out.push([p.q()[0], p.q()[1], p.q()[2]]);
    }
    (out, start.elapsed().as_secs_f64() / 250.0)
}

fn main() {
    let (reference, _) = run(Integrator::Rk4, 1e-4);
    println!("integrator,step_ms,max_error_rad,tick_us");
    for (integ, name, steps) in [
        (Integrator::Rk4, "rk4", &[1e-3, 2e-3, 3e-3][..]),
        (Integrator::SemiImplicitEuler, "semi_implicit_euler", &[1e-3, 2e-3][..]),
        (
            Integrator::ImexEuler,
            "imex_euler",
            &[1e-4, 2e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 4e-2][..],
        ),
    ] {
        for &h in steps {
            let (q, mut tick) = run(integ, h);
            for _ in 0..4 {
                tick = tick.min(run(integ, h).1);
            }
            let err = q
                .iter()
                .zip(&reference)
                .flat_map(|(a, b)| (0..3).map(move |i| (a[i] - b[i]).abs()))
                .fold(0.0, f64::max);
            let err = if err.is_finite() { err } else { f64::INFINITY };
            println!("{name},{},{err:.3e},{:.2}", h * 1e3, tick * 1e6);
        }
    }
}
