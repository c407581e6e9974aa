//! `neuromotor reach`: train a camera-guided reacher, or run one on random targets.

use anyhow::Context as _;
use neuromotor_robot::Workspace;
use neuromotor_som::Blend;
use neuromotor_visuomotor::{ReachOptions, Reacher, ReacherConfig, Scene, Sensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::args::{CameraArgs, ReachAction, ReachArgs};
use crate::output::write_atomic;

fn scene(c: &CameraArgs) -> Scene {
    let mut s = Scene::standard(Sensor { noise_px: c.noise, quantize: c.quantize });
    s.marker_reach = c.marker_reach;
    s
}

pub(crate) fn run(a: ReachArgs) -> anyhow::Result<()> {
    match a.action {
        ReachAction::Train { outer, inner, trials, corrections, cameras, seed, out } => {
            let scene = scene(&cameras);
            let config =
                ReacherConfig { outer, inner, corrections, seed, ..ReacherConfig::default() };
            let mut r = Reacher::new(&scene, config)?;
            let stats = r.train(&scene, trials, seed + 1, |_, _| {});
            let moves: usize = stats.iter().map(|s| s.movements).sum();
            let hidden = stats.iter().filter(|s| s.hidden).count();
            write_atomic(&out, r.to_json()?.as_bytes())
                .with_context(|| format!("writing {}", out.display()))?;
            let n: usize = outer.iter().product();
            eprintln!(
                "{trials} trials ({:.2} per outer neuron), {moves} movements, {hidden} trials lost a view; wrote {}",
                trials as f64 / n as f64,
                out.display()
            );
            Ok(())
        }
        ReachAction::Run { model, targets, moves, blend, cameras, seed } => {
            let r = Reacher::load(&model)?;
            let scene = scene(&cameras);
            let opts = ReachOptions {
                moves,
                blend: if blend > 0.0 { Blend::Neighbours { sigma: blend } } else { Blend::Winner },
                ..ReachOptions::default()
            };
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut ws = Workspace::new(&scene.arm.chain);
            println!("target,x,y,z,coarse_mm,final_mm,coarse_deg,final_deg,movements,lost_views,path_touches");
            let (mut k, mut sum_mm, mut sum_deg) = (0, 0.0, 0.0);
            while k < targets {
                let c = scene.random_target(&mut rng);
                let Some(rec) = r.reach(&scene, &mut ws, &c, &opts, &mut rng) else { continue };
                let (fm, fd) = (
                    rec.position.last().copied().unwrap_or(f64::NAN) * 1e3,
                    rec.orientation.last().copied().unwrap_or(f64::NAN),
                );
                println!(
                    "{k},{:.4},{:.4},{:.4},{:.4},{fm:.4},{:.3},{fd:.3},{},{},{}",
                    c.centre.x,
                    c.centre.y,
                    c.centre.z,
                    rec.position[0] * 1e3,
                    rec.orientation[0],
                    rec.movements,
                    rec.hidden,
                    rec.collided
                );
                sum_mm += fm;
                sum_deg += fd;
                k += 1;
            }
            eprintln!(
                "mean final error {:.3} mm ({:.4} % of the workspace), {:.3}°",
                sum_mm / targets.max(1) as f64,
                100.0 * sum_mm / targets.max(1) as f64 / (1e3 * scene.workspace_size()),
                sum_deg / targets.max(1) as f64
            );
            Ok(())
        }
    }
}
