//! What the arm follows: a `trajectory_msgs/JointTrajectory` from `/neuromotor/reference`
//! ([`TopicReference`]), or a built-in scheme for unattended on-line training (the cycloidal
//! random moves of `learn`, or Newton & Xu's stochastic rule, [`CriticalBox`]).

use neuromotor_control::{Endpoints, JointBox, Trajectory};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::joints::Refusal;
use crate::msgs::JointTrajectory;

/// Newton & Xu's stochastic training rule (their Section 3.3) in joint space: endpoints
/// uniform in a box of joint positions, a draw kept only when some joint moves more than its
/// critical difference — so that every move teaches the networks something. (Their own
/// endpoints are drawn in the polar workspace of their yaw–pitch–pitch arm,
/// `neuromotor_control::PolarEndpoints`; a box of joints is what any URDF gives.)
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalBox {
    /// The box.
    pub joints: JointBox,
    /// Each joint's critical difference, rad (or m).
    pub critical: Vec<f64>,
}

impl Endpoints for CriticalBox {
    fn dof(&self) -> usize {
        self.critical.len()
    }

    fn draw(&self, rng: &mut ChaCha8Rng, from: &[f64]) -> Option<Vec<f64>> {
        let q: Vec<f64> =
            self.joints.limits.iter().map(|&(lo, hi)| rng.random_range(lo..=hi)).collect();
        q.iter().zip(from).zip(&self.critical).any(|((a, b), c)| (a - b).abs() > *c).then_some(q)
    }
}

/// One point of a received trajectory, in the arm's joint order.
#[derive(Debug, Clone, PartialEq)]
struct Knot {
    /// From the trajectory's start, s.
    t: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
}

/// The reference a `JointTrajectory` gives, as ros2_control's joint trajectory controller
/// takes it: joints by name, the first segment from where the reference is when it arrives,
/// cubic (position and velocity) between points — a point without velocities is reached at
/// rest — and the last point held. Before any trajectory, the arm holds where it was first
/// measured.
#[derive(Debug, Clone)]
pub struct TopicReference {
    names: Vec<String>,
    knots: Vec<Knot>,
    start: f64,
    hold: Option<(Vec<f64>, Vec<f64>)>,
}

impl TopicReference {
    /// For the arm's joints (the URDF's order).
    pub fn new(names: Vec<String>) -> TopicReference {
        TopicReference { names, knots: Vec::new(), start: 0.0, hold: None }
    }

    /// Joints.
    pub fn dof(&self) -> usize {
        self.names.len()
    }

    /// Whether a trajectory has been taken.
    pub fn has_trajectory(&self) -> bool {
        !self.knots.is_empty()
    }

    /// Holds `q` (the first measured posture) until a trajectory arrives.
    pub fn hold_at(&mut self, q: &[f64]) {
        if self.hold.is_none() && self.knots.is_empty() {
            self.hold = Some((q.to_vec(), vec![0.0; q.len()]));
        }
    }

    /// Takes a trajectory at `now` (s, the loop's clock), starting from the reference
    /// `(q, qd)` as it is at that moment.
    ///
    /// # Errors
    /// A joint of the arm missing or one it does not have, a name twice, no points, a point
    /// whose positions (or non-empty velocities) are not one per joint, a value not finite,
    /// times not increasing.
    pub fn take(
        &mut self,
        m: &JointTrajectory,
        now: f64,
        q: &[f64],
        qd: &[f64],
    ) -> Result<(), Refusal> {
        let mut index = Vec::with_capacity(self.names.len());
        for (i, a) in m.joint_names.iter().enumerate() {
            if m.joint_names[..i].contains(a) {
                return Err(Refusal::Twice(a.clone()));
            }
            if !self.names.contains(a) {
                return Err(Refusal::Unknown(a.clone()));
            }
        }
        for n in &self.names {
            match m.joint_names.iter().position(|x| x == n) {
                Some(i) => index.push(i),
                None => return Err(Refusal::Missing(n.clone())),
            }
        }
        if m.points.is_empty() {
            return Err(Refusal::Empty);
        }
        let k = m.joint_names.len();
        let mut knots = vec![Knot { t: 0.0, q: q.to_vec(), qd: qd.to_vec() }];
        for p in &m.points {
            if p.positions.len() != k {
                return Err(Refusal::Length {
                    field: "positions",
                    got: p.positions.len(),
                    names: k,
                });
            }
            if !p.velocities.is_empty() && p.velocities.len() != k {
                let got = p.velocities.len();
                return Err(Refusal::Length { field: "velocities", got, names: k });
            }
            let t = p.time_from_start.as_secs_f64();
            let last = knots.last().map_or(0.0, |k| k.t);
            if !(t.is_finite() && t > last) {
                return Err(Refusal::Time { at: t, after: last });
            }
            let pick = |v: &[f64], field: &'static str| -> Result<Vec<f64>, Refusal> {
                index
                    .iter()
                    .enumerate()
                    .map(|(j, &i)| {
                        let x = v.get(i).copied().unwrap_or(0.0);
                        if x.is_finite() {
                            Ok(x)
                        } else {
                            Err(Refusal::NotFinite {
                                field,
                                joint: self.names[j].clone(),
                                value: x,
                            })
                        }
                    })
                    .collect()
            };
            knots.push(Knot {
                t,
                q: pick(&p.positions, "positions")?,
                qd: pick(&p.velocities, "velocities")?,
            });
        }
        self.knots = knots;
        self.start = now;
        Ok(())
    }

    /// The reference at `now` (s, the loop's clock); false when there is none (no trajectory
    /// and no posture to hold yet).
    pub fn sample(&self, now: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) -> bool {
        qdd.fill(0.0);
        let Some(last) = self.knots.last() else {
            let Some((hq, hqd)) = &self.hold else { return false };
            q.copy_from_slice(hq);
            qd.copy_from_slice(hqd);
            return true;
        };
        let t = now - self.start;
        if t >= last.t {
            // The last point held, at rest.
            q.copy_from_slice(&last.q);
            qd.fill(0.0);
            return true;
        }
        let i = self.knots.partition_point(|k| k.t <= t).max(1);
        let (a, b) = (&self.knots[i - 1], &self.knots[i]);
        let h = b.t - a.t;
        let s = ((t - a.t) / h).clamp(0.0, 1.0);
        // Cubic Hermite basis and its derivatives in s.
        let (s2, s3) = (s * s, s * s * s);
        let (h00, h10, h01, h11) =
            (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
        let (d00, d10, d01, d11) =
            (6.0 * s2 - 6.0 * s, 3.0 * s2 - 4.0 * s + 1.0, -6.0 * s2 + 6.0 * s, 3.0 * s2 - 2.0 * s);
        let (e00, e10, e01, e11) = (12.0 * s - 6.0, 6.0 * s - 4.0, -12.0 * s + 6.0, 6.0 * s - 2.0);
        for j in 0..q.len() {
            let (p0, m0, p1, m1) = (a.q[j], a.qd[j] * h, b.q[j], b.qd[j] * h);
            q[j] = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1;
            qd[j] = (d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1) / h;
            qdd[j] = (e00 * p0 + e10 * m0 + e01 * p1 + e11 * m1) / (h * h);
        }
        true
    }
}

/// Where the loop's reference comes from.
#[derive(Debug)]
pub enum ReferenceSource {
    /// A built-in trajectory, its time from the first command.
    Builtin(Box<dyn Trajectory>),
    /// Trajectories from the reference topic.
    Topic(TopicReference),
}

impl ReferenceSource {
    /// Joints.
    pub fn dof(&self) -> usize {
        match self {
            ReferenceSource::Builtin(t) => t.dof(),
            ReferenceSource::Topic(t) => t.dof(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{Duration, JointTrajectoryPoint};

    fn point(q: &[f64], qd: &[f64], t: f64) -> JointTrajectoryPoint {
        JointTrajectoryPoint {
            positions: q.to_vec(),
            velocities: qd.to_vec(),
            time_from_start: Duration { sec: t.floor() as i32, nanosec: (t.fract() * 1e9) as u32 },
            ..Default::default()
        }
    }

    fn names() -> Vec<String> {
        vec!["a".into(), "b".into()]
    }

    #[test]
    fn a_trajectory_is_followed_by_name_from_where_the_reference_was() {
        let mut r = TopicReference::new(names());
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        assert!(!r.sample(0.0, &mut q, &mut qd, &mut qdd), "nothing to follow yet");
        r.hold_at(&[0.1, 0.2]);
        assert!(r.sample(0.5, &mut q, &mut qd, &mut qdd));
        assert_eq!(q, [0.1, 0.2]);
        // Joints in the other order; the points reached at rest.
        let m = JointTrajectory {
            joint_names: vec!["b".into(), "a".into()],
            points: vec![point(&[1.2, 1.1], &[], 1.0), point(&[2.2, 2.1], &[], 2.0)],
            ..Default::default()
        };
        r.take(&m, 10.0, &[0.1, 0.2], &[0.0; 2]).unwrap();
        r.sample(10.0, &mut q, &mut qd, &mut qdd);
        assert_eq!(q, [0.1, 0.2], "it starts where the reference was");
        r.sample(11.0, &mut q, &mut qd, &mut qdd);
        assert!((q[0] - 1.1).abs() < 1e-12 && (q[1] - 1.2).abs() < 1e-12, "{q:?}");
        assert!(qd.iter().all(|v| v.abs() < 1e-12), "a point without velocity is at rest");
        r.sample(10.5, &mut q, &mut qd, &mut qdd);
        assert!((q[0] - 0.6).abs() < 1e-12, "half-way of a symmetric cubic: {q:?}");
        assert!((qd[0] - 1.5).abs() < 1e-12, "its peak velocity 1.5 Δq/T: {qd:?}");
        // Velocity and acceleration are the position's derivatives.
        let f = |t: f64| {
            let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
            r.sample(t, &mut q, &mut qd, &mut qdd);
            (q[1], qd[1], qdd[1])
        };
        let (t, h) = (11.3, 1e-5);
        let (_, v, a) = f(t);
        assert!(((f(t + h).0 - f(t - h).0) / (2.0 * h) - v).abs() < 1e-6);
        assert!(((f(t + h).1 - f(t - h).1) / (2.0 * h) - a).abs() < 1e-5);
        r.sample(99.0, &mut q, &mut qd, &mut qdd);
        assert_eq!(q, [2.1, 2.2], "the last point is held");
    }

    #[test]
    fn a_bad_trajectory_is_refused_by_its_reason_and_the_old_one_kept() {
        let mut r = TopicReference::new(names());
        let ok = JointTrajectory {
            joint_names: names(),
            points: vec![point(&[1.0, 1.0], &[], 1.0)],
            ..Default::default()
        };
        r.take(&ok, 0.0, &[0.0; 2], &[0.0; 2]).unwrap();
        let bad = |f: &dyn Fn(&mut JointTrajectory)| {
            let mut m = ok.clone();
            f(&mut m);
            r.clone().take(&m, 0.0, &[0.0; 2], &[0.0; 2]).unwrap_err()
        };
        assert_eq!(bad(&|m| m.joint_names[1] = "c".into()), Refusal::Unknown("c".into()));
        assert_eq!(bad(&|m| m.joint_names.truncate(1)), Refusal::Missing("b".into()));
        assert_eq!(bad(&|m| m.joint_names[1] = "a".into()), Refusal::Twice("a".into()));
        assert_eq!(bad(&|m| m.points.clear()), Refusal::Empty);
        assert!(matches!(
            bad(&|m| m.points[0].positions.push(0.0)),
            Refusal::Length { field: "positions", got: 3, names: 2 }
        ));
        assert!(matches!(
            bad(&|m| m.points[0].positions[1] = f64::NAN),
            Refusal::NotFinite { field: "positions", .. }
        ));
        assert!(matches!(
            bad(&|m| m.points.push(point(&[0.0, 0.0], &[], 0.5))),
            Refusal::Time { .. }
        ));
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        r.sample(5.0, &mut q, &mut qd, &mut qdd);
        assert_eq!(q, [1.0, 1.0]);
    }

    #[test]
    fn the_stochastic_rule_keeps_only_moves_beyond_a_critical_difference() {
        use rand::SeedableRng;
        let e = CriticalBox {
            joints: JointBox { limits: vec![(-1.0, 1.0); 2] },
            critical: vec![0.5, 0.5],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut kept, mut draws) = (0, 0);
        for _ in 0..2000 {
            draws += 1;
            if let Some(q) = e.draw(&mut rng, &[0.0, 0.0]) {
                kept += 1;
                assert!(q.iter().any(|v| v.abs() > 0.5) && q.iter().all(|v| v.abs() <= 1.0));
            }
        }
        // Both joints within ±0.5 of the start: a quarter of the box is refused.
        let share = kept as f64 / draws as f64;
        assert!((share - 0.75).abs() < 0.04, "{share}");
    }
}
