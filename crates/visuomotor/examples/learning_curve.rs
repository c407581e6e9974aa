//! A learning curve on the console: mean errors after each move for 200 test targets at
//! checkpoints of one training run.
//! `cargo run --release -p neuromotor-visuomotor --example learning_curve -- TRIALS`
use neuromotor_robot::Workspace;
use neuromotor_visuomotor::*;
use rand::SeedableRng;

fn main() {
    let trials: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let scene = Scene::standard(Sensor::IDEAL);
    let t0 = std::time::Instant::now();
    let corrections: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(4);
    let mut r =
        Reacher::new(&scene, ReacherConfig { corrections, ..ReacherConfig::default() }).unwrap();
    eprintln!("ordered in {:?}", t0.elapsed());
    let checkpoints = [0usize, 50, 100, 200, 288, 500, 1000, 2000, 5000, 10000, 20000];
    let eval = |r: &Reacher, label: usize| {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
        let mut ws = Workspace::new(&scene.arm.chain);
        let (mut pos, mut ori) = (Vec::new(), Vec::new());
        let (mut hidden, mut coll) = (0, 0);
        for _ in 0..200 {
            let c = scene.random_target(&mut rng);
            if let Some(rec) = r.reach(
                &scene,
                &mut ws,
                &c,
                &ReachOptions { moves: 8, ..ReachOptions::default() },
                &mut rng,
            ) {
                hidden += (rec.hidden > 0) as usize;
                coll += rec.collided as usize;
                pos.push(rec.position);
                ori.push(rec.orientation);
            }
        }
        let mut fin: Vec<f64> = pos.iter().map(|p| *p.last().unwrap()).collect();
        fin.sort_by(|a, b| a.total_cmp(b));
        println!(
            "   median final {:.2} mm, p90 {:.2} mm, reaches cut short {}",
            fin[fin.len() / 2] * 1e3,
            fin[fin.len() * 9 / 10] * 1e3,
            pos.iter().filter(|p| p.len() < 9).count()
        );
        let p = mean_curve(&pos);
        let o = mean_curve(&ori);
        println!(
            "{label:6} pos mm {:?} ori deg {:?} hidden {hidden} coll {coll}",
            p.iter().map(|v| (v * 1e4).round() / 10.0).collect::<Vec<_>>(),
            o.iter().map(|v| (v * 10.0).round() / 10.0).collect::<Vec<_>>()
        );
    };
    eval(&r, 0);
    r.train(&scene, trials, 5, |t, r| {
        if checkpoints.contains(&t) {
            eval(r, t)
        }
    });
    eprintln!("total {:?}", t0.elapsed());
}
