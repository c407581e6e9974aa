//! `neuromotor plan`: a path around obstacles on a motion map.

use neuromotor_experiments::{Figure, Series, Style};
use neuromotor_som::plan::{plan, ArmGeometry, Obstacle, PlanConfig};
use neuromotor_som::Som;

use crate::args::PlanArgs;
use crate::output::write_atomic;
use crate::render::plot;
use crate::values::ObstacleArg;

pub(crate) fn run(a: PlanArgs) -> anyhow::Result<()> {
    let map = Som::load(&a.map)?;
    let arm = &a.model;
    let obstacles: Vec<Obstacle> = a
        .obstacles
        .iter()
        .map(|o| match *o {
            ObstacleArg::Circle([x, y, r]) => Obstacle::Circle { center: [x, y], radius: r },
            ObstacleArg::Box([x0, y0, x1, y1]) => Obstacle::Box { min: [x0, y0], max: [x1, y1] },
        })
        .collect();
    let cfg = PlanConfig { search: a.search.into(), ..PlanConfig::default() };
    let p = plan(&map, &arm.chain, a.from, a.to, &obstacles, &cfg)?;
    println!("# {} waypoints through {} neurons; joint-space length {:.4} rad; duration {:.3} s at {} rad/s", p.waypoints.len(), p.neurons.len(), p.length, p.times.last().copied().unwrap_or(0.0), cfg.speed);
    println!(
        "# exact check: {} (smallest clearance {:.4} m){}",
        if p.collision_free { "collision-free" } else { "COLLIDES" },
        p.min_clearance,
        if p.smoothed { "; smoothed" } else { "" }
    );
    println!("t,theta1,theta2");
    for (t, w) in p.times.iter().zip(&p.waypoints) {
        println!("{t:?},{:?},{:?}", w[0], w[1]);
    }
    if let Some(path) = &a.out {
        write_atomic(path, serde_json::to_string_pretty(&p)?.as_bytes())?;
    }
    if let Some(path) = &a.plot {
        let mut geo = ArmGeometry::new(&arm.chain);
        let mut series: Vec<Series> = Vec::new();
        for o in &obstacles {
            let pts = o.outline(48);
            series.push(Series { label: String::new(), style: Style::Obstacle, points: pts });
        }
        let step = (p.waypoints.len() / 15).max(1);
        for w in p.waypoints.iter().step_by(step).chain(p.waypoints.last()) {
            series.push(Series {
                label: String::new(),
                style: Style::Mesh,
                points: geo.points(w).iter().map(|q| (q[0], q[1])).collect(),
            });
        }
        series.push(Series::line(
            "tip path",
            p.waypoints
                .iter()
                .map(|w| *geo.points(w).last().expect("tip"))
                .map(|q| (q[0], q[1]))
                .collect(),
        ));
        series.push(Series {
            label: "disabled neurons (Cartesian weights)".into(),
            style: Style::Points,
            points: (0..map.len())
                .filter(|&i| p.disabled[i])
                .map(|i| (map.weight(i)[2], map.weight(i)[3]))
                .collect(),
        });
        let fig = Figure {
            name: "plan".into(),
            caption: "Planned path: the arm along it, obstacles (red), disabled neurons".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            equal_axes: true,
            series,
            ..Figure::default()
        };
        if path.extension().is_some_and(|e| e == "svg") {
            plot::write_svg(path, &fig)?;
        } else {
            plot::write_png(path, &fig, plot::FULL)?;
        }
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
