//! The real-time runner with and without load: PD control of the Tsuji–Ito arm at 1 kHz for
//! SECONDS (default 10) against the wall clock, once on an idle machine and once while two
//! other processes spin, one per core; prints ticks, missed deadlines, the worst lateness and
//! the wake-up jitter of each.
//!
//!     cargo run --release -p neuromotor-control --example realtime_load -- [SECONDS]
use std::process::{Child, Command};

use neuromotor_control::{run_realtime, Cycloid, Pid, PidGains, RunConfig, Sequence};
use neuromotor_robot::{models, Plant, PlantConfig, RigidArm, SensorConfig};

fn spin() -> ! {
    let mut x = 0u64;
    loop {
        x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
    }
}

fn run(seconds: f64) -> Result<neuromotor_control::RealtimeStats, Box<dyn std::error::Error>> {
    let m = models::tsuji_ito();
    let mut plant =
        RigidArm::new(m.chain, PlantConfig { gravity: m.gravity, ..PlantConfig::default() })?;
    plant.reset(&[0.0, 0.5], &[0.0; 2])?;
    let mut pd = Pid::new(PidGains::pd(&[60.0, 20.0], &[4.0, 1.5]))?;
    let moves: Vec<Cycloid> = (0..(seconds / 1.0).ceil() as usize)
        .map(|k| {
            let s = if k % 2 == 0 { 1.0 } else { -1.0 };
            Cycloid::between(&[-0.5 * s, 0.5 + 0.3 * s], &[0.5 * s, 0.5 - 0.3 * s], &[1.5, 1.5])
        })
        .collect::<Result<_, _>>()?;
    let mut seq = Sequence::new(moves, 0.5);
    let cfg =
        RunConfig { dt: 1e-3, duration: seconds, sensors: SensorConfig::default(), log: false };
    Ok(run_realtime(&mut plant, &mut pd, &mut seq, &cfg)?)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    if std::env::args().nth(1).as_deref() == Some("--spin") {
        spin();
    }
    let seconds: f64 = std::env::args().nth(1).map_or(Ok(10.0), |s| s.parse())?;
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    println!("PD on the Tsuji–Ito arm at 1 kHz, {seconds} s against the wall clock, {cores} cores");
    println!("| load | ticks | missed | worst lateness | start jitter RMS | start jitter max |");
    println!("|---|---|---|---|---|---|");
    for load in [0, cores] {
        let me = std::env::current_exe()?;
        let mut spinners: Vec<Child> =
            (0..load).map(|_| Command::new(&me).arg("--spin").spawn()).collect::<Result<_, _>>()?;
        std::thread::sleep(std::time::Duration::from_millis(200));
        let s = run(seconds);
        for c in &mut spinners {
            let _ = c.kill();
            let _ = c.wait();
        }
        let s = s?;
        println!(
            "| {} | {} | {} ({:.2} %) | {:.3} ms | {:.1} µs | {:.3} ms |",
            if load == 0 { "idle".to_string() } else { format!("{load} spinning processes") },
            s.ticks,
            s.missed,
            100.0 * s.missed as f64 / s.ticks.max(1) as f64,
            s.worst_lateness * 1e3,
            s.start_jitter_rms * 1e6,
            s.start_jitter_max * 1e3
        );
    }
    Ok(())
}
