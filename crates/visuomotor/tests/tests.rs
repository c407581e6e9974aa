//! Tests of the cameras, the scene and the reaching controller.

use nalgebra::Vector3;
use neuromotor_robot::Workspace;
use neuromotor_visuomotor::redundant::{Choice, MultiPosture, RedundantScene};
use neuromotor_visuomotor::scene::{along_line, segment_hits};
use neuromotor_visuomotor::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn a_camera_sees_its_look_at_point_at_the_image_centre_and_its_jacobian_is_the_derivative() {
    let cam = Camera::look_at([1.0, -1.0, 0.8], [0.5, 0.0, 0.3], 900.0, [1000.0, 800.0]);
    let c = cam.project(&Vector3::new(0.5, 0.0, 0.3)).unwrap();
    assert!((c[0] - 500.0).abs() < 1e-9 && (c[1] - 400.0).abs() < 1e-9, "{c:?}");
    // Up in the world is up in the image (smaller y).
    let up = cam.project(&Vector3::new(0.5, 0.0, 0.4)).unwrap();
    assert!(up[1] < c[1]);
    let p = Vector3::new(0.55, 0.07, 0.25);
    let j = cam.projection_jacobian(&p);
    for k in 0..3 {
        let mut e = Vector3::zeros();
        e[k] = 1e-6;
        let (a, b) = (cam.project(&(p + e)).unwrap(), cam.project(&(p - e)).unwrap());
        for r in 0..2 {
            let fd = (a[r] - b[r]) / 2e-6;
            assert!(
                (fd - j[r][k]).abs() < 1e-4 * fd.abs().max(1.0),
                "{r},{k}: {fd} vs {}",
                j[r][k]
            );
        }
    }
    // Behind the camera: not seen.
    assert!(cam.project(&Vector3::new(2.0, -2.0, 1.3)).is_none());
}

#[test]
fn three_images_of_a_line_give_the_exact_image_of_any_point_on_it() {
    let scene = Scene::standard(Sensor::IDEAL);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..100 {
        let cyl = scene.random_target(&mut rng);
        let at = [-0.11, 0.11, 0.14];
        for cam in &scene.cameras {
            let img = at.map(|t| cam.project(&(cyl.centre + t * cyl.axis)).unwrap());
            let [a, b] = along_line(&img, &at, &[-0.05, 0.05]).unwrap();
            let (ea, eb) = (
                cam.project(&(cyl.centre - 0.05 * cyl.axis)).unwrap(),
                cam.project(&(cyl.centre + 0.05 * cyl.axis)).unwrap(),
            );
            for k in 0..2 {
                assert!((a[k] - ea[k]).abs() < 1e-7 && (b[k] - eb[k]).abs() < 1e-7);
            }
        }
    }
}

#[test]
fn a_gripper_holding_the_target_is_seen_exactly_where_the_target_is() {
    // The target placed in the jaws at a posture: the two views agree (no perspective bias).
    let scene = Scene::standard(Sensor::IDEAL);
    let mut ws = Workspace::new(&scene.arm.chain);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut checked = 0;
    for _ in 0..200 {
        let q: [f64; 5] = [
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
            rng.random_range(0.5..1.5),
            rng.random_range(-1.0..0.5),
            rng.random_range(-1.0..1.0),
        ];
        let (c, z) = scene.gripper(&mut ws, &q);
        let cyl = Cylinder { centre: c, axis: z };
        let (Some(t), GripperView::Seen(g)) =
            (scene.see_target(&cyl, &mut rng), scene.see_gripper(&mut ws, &q, None, &mut rng))
        else {
            continue;
        };
        for k in 0..4 {
            assert!((t.pos[k] - g.pos[k]).abs() < 1e-6, "{t:?} vs {g:?}");
        }
        for k in 0..2 {
            assert!((t.angle[k] - g.angle[k]).abs() < 1e-8);
        }
        let (pe, oe) = scene.errors(&mut ws, &q, &cyl);
        assert!(pe < 1e-12 && oe < 1e-5);
        checked += 1;
    }
    assert!(checked > 50, "only {checked} postures in view");
}

#[test]
fn segments_through_and_past_a_cylinder() {
    let cyl = Cylinder { centre: Vector3::new(0.0, 0.0, 0.0), axis: Vector3::z() };
    let hit =
        |a: [f64; 3], b: [f64; 3]| segment_hits(Vector3::from(a), Vector3::from(b), &cyl, 0.1, 0.2);
    assert!(hit([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]));
    assert!(!hit([-1.0, 0.15, 0.0], [1.0, 0.15, 0.0]));
    assert!(!hit([-1.0, 0.0, 0.25], [1.0, 0.0, 0.25]));
    assert!(hit([0.0, 0.0, -1.0], [0.0, 0.0, 1.0]));
    assert!(!hit([0.05, 0.0, 0.3], [0.05, 0.0, 1.0]));
    // Stops short of it.
    assert!(!hit([-1.0, 0.0, 0.0], [-0.2, 0.0, 0.0]));
    // Starts inside.
    assert!(hit([0.0, 0.0, 0.0], [0.0, 0.5, 0.0]));
}

#[test]
fn a_marker_behind_the_target_is_detected_as_hidden() {
    let scene = Scene::standard(Sensor::IDEAL);
    let mut ws = Workspace::new(&scene.arm.chain);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let q = [0.0, -0.2, 1.2, -0.9, 0.0];
    let (c, z) = scene.gripper(&mut ws, &q);
    assert!(matches!(scene.see_gripper(&mut ws, &q, None, &mut rng), GripperView::Seen(_)));
    // A cylinder on camera 1's line of sight to the upper marker, halfway there.
    let marker = c + scene.marker_offsets()[1] * z;
    let eye = scene.cameras[0].eye();
    let blocker = Cylinder { centre: eye + 0.5 * (marker - eye), axis: Vector3::z() };
    match scene.see_gripper(&mut ws, &q, Some(&blocker), &mut rng) {
        GripperView::Hidden(lost) => assert_eq!(lost, [true, false]),
        GripperView::Seen(v) => panic!("not detected: {v:?}"),
    }
}

fn small_config() -> ReacherConfig {
    ReacherConfig { views: 5_000, ..ReacherConfig::default() }
}

#[test]
fn within_fifteen_hundred_trials_the_reaching_error_falls_below_two_millimetres_and_one_degree_and_no_path_touches_the_cylinder(
) {
    let scene = Scene::standard(Sensor::IDEAL);
    let mut r = Reacher::new(&scene, small_config()).unwrap();
    r.train(&scene, 1500, 2, |_, _| {});
    assert_eq!(r.trials(), 1500);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut ws = Workspace::new(&scene.arm.chain);
    let (mut coarse, mut fin, mut deg, mut touched, mut n) = (0.0, 0.0, 0.0, 0, 0);
    while n < 60 {
        let c = scene.random_target(&mut rng);
        let Some(rec) = r.reach(&scene, &mut ws, &c, &ReachOptions::default(), &mut rng) else {
            continue;
        };
        coarse += rec.position[0];
        fin += rec.position.last().unwrap();
        deg += rec.orientation.last().unwrap();
        touched += rec.collided as usize;
        if rec.collided {
            eprintln!(
                "touched at {:?}: coarse {:.1} mm final {:.2} mm, posture {:?}, target {:?} {:?}",
                rec.touched_at,
                rec.position[0] * 1e3,
                rec.position.last().unwrap() * 1e3,
                rec.posture,
                c.centre,
                c.axis
            );
        }
        n += 1;
    }
    let (coarse, fin, deg) = (coarse / 60.0, fin / 60.0, deg / 60.0);
    assert!(fin < 2e-3, "mean final error {:.3} mm", fin * 1e3);
    assert!(deg < 1.0, "mean orientation error {deg:.2}°");
    assert!(fin < 0.1 * coarse, "corrections: {:.2} → {:.2} mm", coarse * 1e3, fin * 1e3);
    // No reach path enters the cylinder (tucked moves, the stated gripper).
    assert_eq!(touched, 0, "{touched} of 60 paths touched the cylinder");
}

#[test]
fn an_untrained_reacher_does_not_reach_and_training_is_reproducible() {
    let scene = Scene::standard(Sensor::IDEAL);
    let cfg = ReacherConfig {
        outer: [3, 3, 2],
        inner: [2, 2],
        forward: [3, 3, 3],
        views: 1000,
        ..ReacherConfig::default()
    };
    let mut a = Reacher::new(&scene, cfg.clone()).unwrap();
    let mut ws = Workspace::new(&scene.arm.chain);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let c = scene.random_target(&mut rng);
    let rec = a.reach(&scene, &mut ws, &c, &ReachOptions::default(), &mut rng).unwrap();
    // Zero Jacobians: no corrective move changes anything.
    assert!(rec.position.windows(2).all(|w| w[0] == w[1]));
    let mut b = Reacher::new(&scene, cfg).unwrap();
    a.train(&scene, 60, 9, |_, _| {});
    b.train(&scene, 60, 9, |_, _| {});
    assert_eq!(a, b);
    let mut c2 = b.clone();
    c2.train(&scene, 1, 10, |_, _| {});
    assert_ne!(b, c2);
}

#[test]
fn a_reacher_file_round_trips_and_bad_files_are_refused_with_the_field() {
    let scene = Scene::standard(Sensor::IDEAL);
    let cfg = ReacherConfig {
        outer: [2, 2, 2],
        inner: [2, 2],
        forward: [2, 2, 2],
        views: 500,
        ..ReacherConfig::default()
    };
    let mut r = Reacher::new(&scene, cfg).unwrap();
    r.train(&scene, 20, 1, |_, _| {});
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.json");
    r.save(&path).unwrap();
    assert_eq!(Reacher::load(&path).unwrap(), r);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "a temporary file was left");
    let text = std::fs::read_to_string(&path).unwrap();
    let newer = text.replacen("\"version\":1", "\"version\":99", 1);
    assert!(matches!(
        Reacher::from_json(&newer, "f"),
        Err(VisuomotorError::Version { found: 99, .. })
    ));
    let other = text.replacen("neuromotor-reacher", "neuromotor-som", 1);
    assert!(Reacher::from_json(&other, "f")
        .unwrap_err()
        .to_string()
        .contains("not a reacher file"));
    let nan = text.replacen("\"theta\":[", "\"theta\":[1e999,", 1);
    let e = Reacher::from_json(&nan, "f.json").unwrap_err().to_string();
    assert!(e.starts_with("f.json:"), "{e}");
    let trunc = &text[..text.len() / 2];
    assert!(Reacher::from_json(trunc, "f.json").unwrap_err().to_string().contains("f.json"));
    assert!(Reacher::from_json("{}", "f").unwrap_err().to_string().contains("format"));
    // A config that cannot be.
    let zero = ReacherConfig { outer: [0, 2, 2], ..ReacherConfig::default() };
    assert!(Reacher::new(&scene, zero).unwrap_err().to_string().contains("outer"));
}

#[test]
fn a_redundant_arm_keeps_two_postures_and_the_least_travel_rule_travels_least() {
    let scene = RedundantScene::standard();
    let mut m = MultiPosture::new(&scene, [4, 4, 3], 3000, 1).unwrap();
    m.train(&scene, 1500, 4, 0.05, 0.05, 2);
    assert!(m.slot_distance() > 0.3, "the postures merged: {}", m.slot_distance());
    let mut ws = Workspace::new(&scene.arm.chain);
    let mut travel = |choice: Choice| {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut t, mut err, mut n) = (0.0, 0.0f64, 0);
        while n < 60 {
            let p = scene.random_target(&mut rng);
            let from = scene.homes[rng.random_range(0..2)];
            let Some((r, _)) = m.reach(&scene, &mut ws, &p, &from, 6, choice) else { continue };
            t += r.travel;
            err = err.max(r.error);
            n += 1;
        }
        (t, err)
    };
    let (least, e) = travel(Choice::LeastTravel);
    let (first, _) = travel(Choice::Slot(0));
    let (second, _) = travel(Choice::Slot(1));
    assert!(least < first.min(second), "least travel {least} vs {first}, {second}");
    assert!(e < 5e-3, "largest final error {e}");
}
