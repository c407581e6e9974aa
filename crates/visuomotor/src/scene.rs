//! The simulated scene: the 5-DOF reaching arm, a cylinder at a random position and
//! orientation, and two pinhole cameras that report image positions and axis angles of the
//! target and of the gripper — the only things the learner sees.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Vector3};
use neuromotor_robot::models::{self, Model};
use neuromotor_robot::{joint_positions, tool_pose, Workspace};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::camera::{line_angle, Camera};

/// Joints the outer level moves (base yaw, shoulder and elbow pitch).
pub const POSITIONING: usize = 3;
/// Joints the inner level moves (wrist pitch and roll).
pub const WRIST: usize = 2;
/// All joints.
pub const JOINTS: usize = POSITIONING + WRIST;

/// A cylinder to grasp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cylinder {
    /// Centre, m (world).
    pub centre: Vector3<f64>,
    /// Unit axis.
    pub axis: Vector3<f64>,
}

/// Pixel noise of the image measurements.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sensor {
    /// Gaussian noise on every image coordinate, px (σ).
    pub noise_px: f64,
    /// Round every image coordinate to the pixel grid.
    pub quantize: bool,
}

impl Sensor {
    /// Exact measurements.
    pub const IDEAL: Sensor = Sensor { noise_px: 0.0, quantize: false };
}

/// What the two cameras report of a cylinder (the target, or the imaginary one in the jaws).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct View {
    /// Image position of the centre in camera 1 (x, y) and camera 2 (x, y), px: the midpoint
    /// of the images of the two ends.
    pub pos: [f64; 4],
    /// Image angle of the axis in camera 1 and camera 2, rad, from the image's up direction.
    pub angle: [f64; 2],
}

/// What the cameras report of the gripper at a posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GripperView {
    /// Both markers seen by both cameras.
    Seen(View),
    /// A marker hidden behind the target (or out of the image) in the cameras marked true.
    Hidden([bool; 2]),
}

/// The scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The arm (reach5).
    pub arm: Model,
    /// The two cameras.
    pub cameras: [Camera; 2],
    /// Box of cylinder centres, m: low and high corners.
    pub workspace: [[f64; 3]; 2],
    /// Largest tilt of a cylinder's axis from vertical, rad.
    pub max_tilt: f64,
    /// Cylinder radius, m.
    pub radius: f64,
    /// Cylinder half length, m (also the gripper's fingertip markers' distance from its centre).
    pub half_length: f64,
    /// Pixel noise.
    pub sensor: Sensor,
    /// The posture every reach starts from.
    pub home: [f64; JOINTS],
    /// How far beyond the grasped target's ends the gripper's markers reach, m (the shorter,
    /// the more often the target hides one).
    pub marker_reach: f64,
}

/// A rod of the arm for the collision check: from point `from` to `to` of the drawn arm, radius.
const RODS: [(usize, usize, f64); 3] = [(1, 2, 0.03), (2, 3, 0.025), (3, 6, 0.02)];

impl Scene {
    /// The default scene: reach5 (its tool point is the centre of the jaws, 0.15 m beyond the
    /// wrist pitch axis), cylinders of radius 25 mm and length 100 mm with centres in
    /// x ∈ [0.45, 0.75], y ∈ [−0.25, 0.25], z ∈ [0.15, 0.45] m and axes tilted up to 40° from
    /// vertical; camera 1 at (0.6, −1.3, 0.6) m and camera 2 at (1.9, 0, 0.6) m, both looking
    /// at (0.6, 0, 0.3) m, focal length 1000 px, 1280 × 960 px images; the gripper's markers
    /// 60 mm beyond the grasped target's ends.
    pub fn standard(sensor: Sensor) -> Scene {
        let size = [1280.0, 960.0];
        Scene {
            arm: models::reach5(),
            cameras: [
                Camera::look_at([0.6, -1.3, 0.6], [0.6, 0.0, 0.3], 1000.0, size),
                Camera::look_at([1.9, 0.0, 0.6], [0.6, 0.0, 0.3], 1000.0, size),
            ],
            workspace: [[0.45, -0.25, 0.15], [0.75, 0.25, 0.45]],
            max_tilt: 40f64.to_radians(),
            radius: 0.025,
            half_length: 0.05,
            sensor,
            home: [0.0, -1.4, 2.5, -1.1, 0.0],
            marker_reach: 0.06,
        }
    }

    /// The diagonal of the workspace box, m (the "workspace size" of the errors in %).
    pub fn workspace_size(&self) -> f64 {
        let [lo, hi] = self.workspace;
        (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
    }

    /// A random cylinder: centre uniform in the box, axis uniform over the cap of directions
    /// within `max_tilt` of vertical.
    pub fn random_target(&self, rng: &mut impl Rng) -> Cylinder {
        let [lo, hi] = self.workspace;
        let centre = Vector3::from_fn(|k, _| rng.random_range(lo[k]..hi[k]));
        let cos_t = rng.random_range(self.max_tilt.cos()..1.0);
        let sin_t = (1.0 - cos_t * cos_t).sqrt();
        let az = rng.random_range(-PI..PI);
        Cylinder { centre, axis: Vector3::new(sin_t * az.cos(), sin_t * az.sin(), cos_t) }
    }

    fn pixel(&self, p: [f64; 2], rng: &mut impl Rng) -> [f64; 2] {
        let mut q = p;
        if self.sensor.noise_px > 0.0 {
            for v in &mut q {
                let n: f64 = StandardNormal.sample(rng);
                *v += self.sensor.noise_px * n;
            }
        }
        if self.sensor.quantize {
            for v in &mut q {
                *v = v.round();
            }
        }
        q
    }

    /// The view of the segment `centre ± half_length · axis` (its ends' images); `None` for a
    /// camera where an end is out of the image.
    fn view_of(
        &self,
        ends: [Vector3<f64>; 2],
        rng: &mut impl Rng,
        hidden: impl Fn(usize, &Vector3<f64>) -> bool,
    ) -> std::result::Result<View, [bool; 2]> {
        let mut view = View { pos: [0.0; 4], angle: [0.0; 2] };
        let mut lost = [false; 2];
        for (c, cam) in self.cameras.iter().enumerate() {
            let img: Vec<Option<[f64; 2]>> =
                ends.iter().map(|e| if hidden(c, e) { None } else { cam.project(e) }).collect();
            match (img[0], img[1]) {
                (Some(a), Some(b)) => {
                    let (a, b) = (self.pixel(a, rng), self.pixel(b, rng));
                    view.pos[2 * c] = 0.5 * (a[0] + b[0]);
                    view.pos[2 * c + 1] = 0.5 * (a[1] + b[1]);
                    view.angle[c] = line_angle(a, b);
                }
                _ => lost[c] = true,
            }
        }
        if lost.iter().any(|&l| l) {
            Err(lost)
        } else {
            Ok(view)
        }
    }

    /// What the cameras report of the target (its ends from the silhouette); `None` when it is
    /// not wholly in both images.
    pub fn see_target(&self, cyl: &Cylinder, rng: &mut impl Rng) -> Option<View> {
        let h = self.half_length * cyl.axis;
        self.view_of([cyl.centre - h, cyl.centre + h], rng, |_, _| false).ok()
    }

    /// The gripper's imaginary cylinder at posture `q`: (centre, unit axis) — the tool point
    /// and the tool frame's z axis, along which its two fingertip markers sit at
    /// ± `half_length`.
    pub fn gripper(&self, ws: &mut Workspace, q: &[f64; JOINTS]) -> (Vector3<f64>, Vector3<f64>) {
        let pose = tool_pose(&self.arm.chain, ws, q).expect("five joints");
        (pose.translation.vector, pose.rotation * Vector3::z())
    }

    /// Where the gripper's markers sit along its axis from the jaws' centre, m: one on the
    /// lower finger, two on the upper, `marker_reach` and `marker_reach + 30 mm` beyond the
    /// target's ends when grasped.
    pub fn marker_offsets(&self) -> [f64; 3] {
        let (h, m) = (self.half_length, self.marker_reach);
        [-(h + m), h + m, h + m + 0.03]
    }

    /// What the cameras report of the gripper at `q`: from the images of its three markers
    /// (collinear, at known offsets along its axis, so the 1-D projective map along the image
    /// line is fixed by them) the images of the two points at ± `half_length` — where the
    /// target's ends are when it is grasped — and from those, as for the target, the image
    /// position (their midpoint) and angle. `target` (when given) can hide a marker: it is
    /// hidden from a camera when the straight line to it passes through the cylinder.
    pub fn see_gripper(
        &self,
        ws: &mut Workspace,
        q: &[f64; JOINTS],
        target: Option<&Cylinder>,
        rng: &mut impl Rng,
    ) -> GripperView {
        let (c, z) = self.gripper(ws, q);
        let offsets = self.marker_offsets();
        let mut view = View { pos: [0.0; 4], angle: [0.0; 2] };
        let mut lost = [false; 2];
        for (k, cam) in self.cameras.iter().enumerate() {
            let mut img = [[0.0; 2]; 3];
            for (m, &t) in offsets.iter().enumerate() {
                let p = c + t * z;
                let hidden = target.is_some_and(|tg| {
                    segment_hits(cam.eye(), p, tg, self.radius, self.half_length)
                });
                match (hidden, cam.project(&p)) {
                    (false, Some(px)) => img[m] = self.pixel(px, rng),
                    _ => lost[k] = true,
                }
            }
            if lost[k] {
                continue;
            }
            match along_line(&img, &offsets, &[-self.half_length, self.half_length]) {
                Some([a, b]) => {
                    view.pos[2 * k] = 0.5 * (a[0] + b[0]);
                    view.pos[2 * k + 1] = 0.5 * (a[1] + b[1]);
                    view.angle[k] = line_angle(a, b);
                }
                None => lost[k] = true,
            }
        }
        if lost.iter().any(|&l| l) {
            GripperView::Hidden(lost)
        } else {
            GripperView::Seen(view)
        }
    }

    /// True errors at `q` for target `cyl`: the distance from the jaws' centre to the
    /// cylinder's centre (m) and the angle between the jaws' axis and the cylinder's (degrees,
    /// as lines).
    pub fn errors(&self, ws: &mut Workspace, q: &[f64; JOINTS], cyl: &Cylinder) -> (f64, f64) {
        let (c, z) = self.gripper(ws, q);
        let cos = z.dot(&cyl.axis).abs().min(1.0);
        ((c - cyl.centre).norm(), cos.acos().to_degrees())
    }

    /// Clamps a posture to the joint limits.
    pub fn clamp(&self, q: &mut [f64; JOINTS]) {
        for (v, j) in q.iter_mut().zip(self.arm.chain.joints()) {
            if let Some(l) = j.limits {
                *v = v.clamp(l.lower, l.upper);
            }
        }
    }

    /// Whether the arm at `q` touches the cylinder: the upper arm, forearm and hand (up to the
    /// palm, `radius + 60 mm` behind the jaws' centre) as rods of 30, 25 and 20 mm radius.
    pub fn collides(&self, ws: &mut Workspace, q: &[f64; JOINTS], cyl: &Cylinder) -> bool {
        let mut pts = [Vector3::zeros(); JOINTS + 1];
        joint_positions(&self.arm.chain, ws, q, &mut pts).expect("five joints");
        let pose = tool_pose(&self.arm.chain, ws, q).expect("five joints");
        let palm = pose.translation.vector - (self.radius + 0.06) * (pose.rotation * Vector3::x());
        let point = |i: usize| if i == 6 { palm } else { pts[i] };
        RODS.iter().any(|&(a, b, r)| {
            let (p, e) = (point(a), point(b));
            let len = (e - p).norm();
            // The distance to the solid cylinder is 1-Lipschitz: no point of the rod is
            // nearer than the midpoint's distance less half the rod, so a rod that far away
            // cannot touch (the same answer as sampling it, without the samples).
            let mid = distance_to_cylinder((p + e) * 0.5, cyl, self.radius, self.half_length);
            if mid - 0.5 * len > r + 1e-9 {
                return false;
            }
            let n = ((len / 0.005).ceil() as usize).max(1);
            (0..=n).any(|k| {
                distance_to_cylinder(
                    p + (e - p) * (k as f64 / n as f64),
                    cyl,
                    self.radius,
                    self.half_length,
                ) < r
            })
        })
    }

    /// Whether the straight joint-space path from `a` to `b` touches the cylinder anywhere
    /// (checked every 0.01 rad of the largest joint step).
    pub fn path_collides(
        &self,
        ws: &mut Workspace,
        a: &[f64; JOINTS],
        b: &[f64; JOINTS],
        cyl: &Cylinder,
    ) -> bool {
        let span = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        let n = ((span / 0.01).ceil() as usize).max(1);
        (0..=n).any(|k| {
            let s = k as f64 / n as f64;
            let q: [f64; JOINTS] = std::array::from_fn(|i| a[i] + s * (b[i] - a[i]));
            self.collides(ws, &q, cyl)
        })
    }

    /// The error floor the cameras set at `p`: the RMS position error (m) of a point placed by
    /// driving its image position onto a target's when every image coordinate of both carries
    /// independent errors of σ px (each position is the midpoint of two end images, so σ/√2
    /// per coordinate; gripper and target both, so √2 of that): `σ · sqrt(trace((JᵀJ)⁻¹))`,
    /// `J` the 4 × 3 Jacobian of the two cameras' projections.
    pub fn floor(&self, p: &Vector3<f64>, sigma_px: f64) -> f64 {
        let mut jtj = Matrix3::zeros();
        for cam in &self.cameras {
            let j = cam.projection_jacobian(p);
            for r in 0..2 {
                let row = Vector3::from(j[r]);
                jtj += row * row.transpose();
            }
        }
        jtj.try_inverse().map_or(f64::INFINITY, |inv| sigma_px * inv.trace().sqrt())
    }
}

/// The images of the points at parameters `want` along a 3-D line, from the images `img` of
/// three points at parameters `at` on it: the image coordinate along the image line is a 1-D
/// projective function of the parameter, `s(t) = (α t + β) / (γ t + 1)`, which three points
/// fix. `None` when the three images are degenerate.
pub fn along_line(img: &[[f64; 2]; 3], at: &[f64; 3], want: &[f64; 2]) -> Option<[[f64; 2]; 2]> {
    let dir = [img[1][0] - img[0][0], img[1][1] - img[0][1]];
    let len = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
    if !(len > 1e-9) {
        return None;
    }
    let e = [dir[0] / len, dir[1] / len];
    let s: Vec<f64> =
        img.iter().map(|p| (p[0] - img[0][0]) * e[0] + (p[1] - img[0][1]) * e[1]).collect();
    // α t + β − s γ t = s for each of the three points.
    let m = Matrix3::from_fn(|r, c| match c {
        0 => at[r],
        1 => 1.0,
        _ => -s[r] * at[r],
    });
    let x = m.lu().solve(&Vector3::new(s[0], s[1], s[2]))?;
    let mut out = [[0.0; 2]; 2];
    for (o, &t) in out.iter_mut().zip(want) {
        let d = x[2] * t + 1.0;
        if d.abs() < 1e-12 {
            return None;
        }
        let st = (x[0] * t + x[1]) / d;
        *o = [img[0][0] + st * e[0], img[0][1] + st * e[1]];
    }
    Some(out)
}

/// Distance from `p` to the solid cylinder (0 inside).
pub fn distance_to_cylinder(p: Vector3<f64>, cyl: &Cylinder, radius: f64, half: f64) -> f64 {
    let d = p - cyl.centre;
    let a = d.dot(&cyl.axis);
    let radial = (d - a * cyl.axis).norm();
    let (oa, or) = ((a.abs() - half).max(0.0), (radial - radius).max(0.0));
    (oa * oa + or * or).sqrt()
}

/// Whether the segment from `a` to `b` passes through the solid cylinder of `radius` and
/// `half` length around `cyl`'s axis (exact: the segment's parameter interval inside the
/// infinite cylinder intersected with the slab between the caps).
pub fn segment_hits(
    a: Vector3<f64>,
    b: Vector3<f64>,
    cyl: &Cylinder,
    radius: f64,
    half: f64,
) -> bool {
    let (d, m) = (b - a, a - cyl.centre);
    let (ax, dd, md) = (cyl.axis, d.dot(&cyl.axis), m.dot(&cyl.axis));
    // Slab |(m + t d)·axis| ≤ half.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    if dd.abs() < 1e-15 {
        if md.abs() > half {
            return false;
        }
    } else {
        let (t1, t2) = ((-half - md) / dd, (half - md) / dd);
        lo = lo.max(t1.min(t2));
        hi = hi.min(t1.max(t2));
    }
    if lo > hi {
        return false;
    }
    // Radial: |(m + t d)⊥|² ≤ r².
    let (dp, mp) = (d - dd * ax, m - md * ax);
    let (qa, qb, qc) = (dp.dot(&dp), 2.0 * mp.dot(&dp), mp.dot(&mp) - radius * radius);
    if qa < 1e-15 {
        return qc <= 0.0;
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return false;
    }
    let s = disc.sqrt();
    let (r1, r2) = ((-qb - s) / (2.0 * qa), (-qb + s) / (2.0 * qa));
    r1.max(lo) <= r2.min(hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// What `collides` answered before its cull: every rod sampled every 5 mm.
    fn sampled(scene: &Scene, ws: &mut Workspace, q: &[f64; JOINTS], cyl: &Cylinder) -> bool {
        let mut pts = [Vector3::zeros(); JOINTS + 1];
        joint_positions(&scene.arm.chain, ws, q, &mut pts).unwrap();
        let pose = tool_pose(&scene.arm.chain, ws, q).unwrap();
        let palm = pose.translation.vector - (scene.radius + 0.06) * (pose.rotation * Vector3::x());
        let point = |i: usize| if i == 6 { palm } else { pts[i] };
        RODS.iter().any(|&(a, b, r)| {
            let (p, e) = (point(a), point(b));
            let n = (((e - p).norm() / 0.005).ceil() as usize).max(1);
            (0..=n).any(|k| {
                let x = p + (e - p) * (k as f64 / n as f64);
                distance_to_cylinder(x, cyl, scene.radius, scene.half_length) < r
            })
        })
    }

    #[test]
    fn the_culled_collision_check_answers_as_the_sampled_one() {
        let scene = Scene::standard(Sensor::IDEAL);
        let mut ws = Workspace::new(&scene.arm.chain);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let lim = scene.arm.chain.position_limits();
        let mut hits = 0;
        for _ in 0..20_000 {
            let q: [f64; JOINTS] = std::array::from_fn(|i| rng.random_range(lim[i].0..lim[i].1));
            let mut cyl = scene.random_target(&mut rng);
            // Half the cylinders near a random point of the arm, where answers flip.
            if rng.random_bool(0.5) {
                let mut pts = [Vector3::zeros(); JOINTS + 1];
                joint_positions(&scene.arm.chain, &mut ws, &q, &mut pts).unwrap();
                let k = rng.random_range(1..JOINTS);
                let t = rng.random_range(0.0..1.0);
                let off = Vector3::from_fn(|_, _| rng.random_range(-0.08..0.08));
                cyl.centre = pts[k] + (pts[k + 1] - pts[k]) * t + off;
            }
            let c = scene.collides(&mut ws, &q, &cyl);
            assert_eq!(c, sampled(&scene, &mut ws, &q, &cyl), "q {q:?}");
            hits += c as usize;
        }
        // Both answers occur often enough to mean something.
        assert!((2_000..18_000).contains(&hits), "{hits} collisions");
        eprintln!("{hits} of 20000 collide");
    }
}
