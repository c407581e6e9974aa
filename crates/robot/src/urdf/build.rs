//! From the path of joints to a chain: each movable joint with its limits, friction and drive
//! data; each moved link with the inertia of everything fixed to it (fixed joints lumped into
//! their parent body).

use std::collections::HashSet;

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::scan::{Drive, Scan, XmlJoint};
use super::tree::Tree;
use super::Source;
use crate::chain::{
    check_inertia, pose, Chain, Flexibility, Friction, Joint, JointKind, Limits, Link, Stribeck,
};
use crate::error::{Result, RobotError};
use crate::spatial::{skew, RigidInertia, Xform};

fn iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    pose(p.xyz.0, p.rpy.0)
}

/// The chain along `path`.
pub(super) fn chain(
    robot: &urdf_rs::Robot,
    scan: &Scan,
    tree: &Tree<'_>,
    path: &[&str],
    src: &Source<'_>,
) -> Result<Chain> {
    let on_path: HashSet<&str> = path.iter().copied().collect();
    let mut joints = Vec::new();
    let mut links = Vec::new();
    let mut inertias: Vec<RigidInertia> = Vec::new();
    let mut pending = Isometry3::identity();
    for jn in path {
        let uj = tree.joints[jn];
        let child_inertia = lumped_inertia(&uj.child.link, scan, tree, &on_path, src)?;
        if uj.joint_type == urdf_rs::JointType::Fixed {
            pending *= iso(&uj.origin);
            if let Some(last) = inertias.last_mut() {
                let x = Xform {
                    rot: *pending.rotation.to_rotation_matrix().matrix(),
                    pos: pending.translation.vector,
                };
                *last = last.add(&child_inertia.in_parent(&x));
            }
            continue;
        }
        let mut j = joint(jn, uj, &scan.joints[*jn], scan, src)?;
        j.origin = pending * iso(&uj.origin);
        joints.push(j);
        pending = Isometry3::identity();
        inertias.push(child_inertia);
        links.push(uj.child.link.clone());
    }
    if joints.is_empty() {
        return Err(src.not_serial("no movable joint between the root and the tip".into()));
    }
    let out_links = moved_links(&links, &inertias, scan, src)?;
    let chain = Chain::new(&robot.name, tree.base, joints, out_links).map_err(|e| match e {
        RobotError::InvalidModel { element, name, message } => {
            let line = if element == "joint" {
                scan.joints.get(&name).map_or(0, |j| j.line)
            } else {
                scan.links.get(&name).map_or(0, |l| l.0)
            };
            src.urdf(line, element, &name, message)
        }
        other => other,
    })?;
    chain.with_tool(pending)
}

/// The rigid inertia of link `name` and of everything fixed to it off the path, in its frame.
fn lumped_inertia(
    name: &str,
    scan: &Scan,
    tree: &Tree<'_>,
    on_path: &HashSet<&str>,
    src: &Source<'_>,
) -> Result<RigidInertia> {
    let mut total = RigidInertia::ZERO;
    let mut stack = vec![(name.to_string(), Isometry3::<f64>::identity())];
    while let Some((ln, t)) = stack.pop() {
        let ul = tree.links[ln.as_str()];
        let (line, has_inertial) = scan.links.get(&ln).copied().unwrap_or((0, false));
        if has_inertial {
            let m = ul.inertial.mass.value;
            if !m.is_finite() || m < 0.0 {
                return Err(src.urdf(line, "link", &ln, format!("mass must be positive, got {m}")));
            }
            if m > 0.0 {
                let i = &ul.inertial.inertia;
                let ic =
                    Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
                check_inertia(&ic).map_err(|e| src.urdf(line, "link", &ln, e.to_string()))?;
                let o = t * iso(&ul.inertial.origin);
                let r = o.rotation.to_rotation_matrix();
                let ic_b = r.matrix() * ic * r.matrix().transpose();
                total = total.add(&RigidInertia::from_com(m, &o.translation.vector, &ic_b));
            }
        }
        for j in tree.children.get(ln.as_str()).into_iter().flatten() {
            let uj = tree.joints[j];
            if uj.joint_type == urdf_rs::JointType::Fixed && !on_path.contains(j) {
                stack.push((uj.child.link.clone(), t * iso(&uj.origin)));
            }
        }
    }
    Ok(total)
}

/// A movable joint (its origin is set by the caller, after the fixed joints before it).
fn joint(
    jn: &str,
    uj: &urdf_rs::Joint,
    xj: &XmlJoint,
    scan: &Scan,
    src: &Source<'_>,
) -> Result<Joint> {
    let kind = match uj.joint_type {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        _ => JointKind::Prismatic,
    };
    let limits = limits(jn, kind, &uj.limit, xj, src)?;
    let (dline, drive) = scan.drives.get(jn).copied().unwrap_or((xj.line, Drive::default()));
    let mut friction = Friction::default();
    if let Some(d) = &uj.dynamics {
        friction.viscous = d.damping;
        friction.coulomb = d.friction;
    }
    if let (Some(s), Some(v)) = (drive.stribeck_static, drive.stribeck_velocity) {
        friction.stribeck = Some(Stribeck { static_friction: s, velocity: v });
    }
    let flexibility = match (drive.motor_inertia, drive.stiffness) {
        (Some(motor_inertia), Some(stiffness)) => {
            Some(Flexibility { motor_inertia, stiffness, damping: drive.damping.unwrap_or(0.0) })
        }
        (None, None) => None,
        _ => {
            return Err(src.urdf(
                dline,
                "joint",
                jn,
                "<neuromotor>: joint elasticity needs both motor_inertia and stiffness".into(),
            ))
        }
    };
    Ok(Joint {
        name: jn.to_string(),
        kind,
        axis: Vector3::from(uj.axis.xyz.0),
        origin: Isometry3::identity(),
        limits,
        friction,
        flexibility,
        gear_ratio: drive.gear_ratio.unwrap_or(1.0),
        rotor_inertia: drive.rotor_inertia.unwrap_or(0.0),
    })
}

/// A joint's limits: required on revolute and prismatic joints, optional (effort and velocity
/// only) on continuous ones; an effort or velocity of 0 means none.
fn limits(
    jn: &str,
    kind: JointKind,
    l: &urdf_rs::JointLimit,
    xj: &XmlJoint,
    src: &Source<'_>,
) -> Result<Option<Limits>> {
    let inf_if_zero = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
    if kind == JointKind::Continuous {
        return Ok(xj.has_limit.then(|| Limits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            effort: inf_if_zero(l.effort),
            velocity: inf_if_zero(l.velocity),
        }));
    }
    if !xj.has_limit {
        return Err(src.urdf(
            xj.line,
            "joint",
            jn,
            format!("a {} joint needs a <limit lower=… upper=… effort=… velocity=…/>", xj.kind),
        ));
    }
    if !(l.lower <= l.upper) {
        return Err(src.urdf(
            xj.line,
            "joint",
            jn,
            format!("limit lower {} is above upper {}", l.lower, l.upper),
        ));
    }
    Ok(Some(Limits {
        lower: l.lower,
        upper: l.upper,
        effort: inf_if_zero(l.effort),
        velocity: inf_if_zero(l.velocity),
    }))
}

/// The moved links, each with a positive mass, its inertia about its centre of mass.
fn moved_links(
    names: &[String],
    inertias: &[RigidInertia],
    scan: &Scan,
    src: &Source<'_>,
) -> Result<Vec<Link>> {
    names
        .iter()
        .zip(inertias)
        .map(|(name, ri)| {
            let line = scan.links.get(name).map_or(0, |x| x.0);
            if !(ri.mass > 0.0) {
                return Err(src.urdf(
                    line,
                    "link",
                    name,
                    "a link moved by a joint needs a positive mass (it has no <inertial>, or \
                     mass 0)"
                        .into(),
                ));
            }
            let com = ri.h / ri.mass;
            let s = skew(&com);
            let ic = ri.inertia + s * s * ri.mass;
            let ic = (ic + ic.transpose()) * 0.5;
            Ok(Link { name: name.clone(), mass: ri.mass, com, inertia: ic })
        })
        .collect()
}
