//! From the path of joints to a chain: each movable joint with its limits, friction and drive
//! data; each moved link with the inertia of everything fixed to it (fixed joints lumped into
//! their parent body).

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::scan::{Drive, Scan, XmlJoint};
use super::tree::Tree;
use super::Source;
use crate::chain::{
    check_inertia, pose, Chain, Flexibility, Frame, Friction, Joint, JointKind, Limits, Link,
    Stribeck,
};
use crate::error::{InertiaError, Result, RobotError};
use crate::spatial::{skew, RigidInertia};

fn iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    pose(p.xyz.0, p.rpy.0)
}

/// What the loader did that the file does not say: bodies lumped into others, joints locked,
/// mimic joints taken as independent.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum UrdfNote {
    /// A movable joint held at a value (asked for with a lock, or off the path to the tip),
    /// the bodies beyond it lumped into `into` (`None`: the base).
    Locked {
        /// The joint.
        joint: String,
        /// Its value, rad or m.
        value: f64,
        /// The body that carries what hangs from it.
        into: Option<String>,
        /// The mass lumped, kg.
        mass: f64,
    },
    /// Elements the file carries that take no part in the dynamics, ignored.
    Ignored {
        /// Top-level elements and their counts (`transmission`, `gazebo`…).
        elements: Vec<(String, usize)>,
        /// `<mesh>` references (visual and collision geometry).
        meshes: usize,
    },
    /// A movable joint off the path to the tip, left out with everything beyond it (asked for
    /// with `drop_branches`).
    Dropped {
        /// The joint.
        joint: String,
        /// The mass left out, kg.
        mass: f64,
    },
    /// A link whose inertia no real body has, kept as given (`balanced` `None`) or with its
    /// principal moments set to their mean.
    Inertia {
        /// The link.
        link: String,
        /// Its principal moments as the file gives them, kg·m², ascending.
        moments: [f64; 3],
        /// The moment each was set to, when balanced.
        balanced: Option<f64>,
    },
    /// A `<mimic>` joint, kept as an independent coordinate: a model of one coordinate for
    /// both would need a constrained dynamics no plant or controller here uses; set its value
    /// (or lock it) as the mimic relation says.
    Mimic {
        /// The mimic joint.
        joint: String,
        /// The joint it follows in the file.
        follows: String,
        /// `q = multiplier · q_followed + offset`.
        multiplier: f64,
        /// See `multiplier`.
        offset: f64,
    },
}

impl std::fmt::Display for UrdfNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            UrdfNote::Locked { joint, value, into, mass } => write!(
                f,
                "joint '{joint}' locked at {value}: {mass:.4} kg lumped into {}",
                into.as_deref().map_or("the base (it no longer moves)".to_string(), |b| {
                    format!("link '{b}'")
                })
            ),
            UrdfNote::Inertia { link, moments: m, balanced: None } => write!(
                f,
                "link '{link}': inertia kept as the file gives it (principal moments {:.3e}, \
                 {:.3e}, {:.3e}; no real body has them)",
                m[0], m[1], m[2]
            ),
            UrdfNote::Inertia { link, moments: m, balanced: Some(b) } => write!(
                f,
                "link '{link}': inertia balanced, principal moments {:.3e}, {:.3e}, {:.3e} → \
                 {b:.3e} each (changes of {:+.3e}, {:+.3e}, {:+.3e})",
                m[0],
                m[1],
                m[2],
                b - m[0],
                b - m[1],
                b - m[2]
            ),
            UrdfNote::Ignored { elements, meshes } => {
                let e: Vec<String> = elements.iter().map(|(t, n)| format!("{n} <{t}>")).collect();
                write!(f, "ignored, no part of the dynamics: ")?;
                if !e.is_empty() {
                    write!(f, "{}; ", e.join(", "))?;
                }
                write!(f, "{meshes} mesh references (geometry)")
            }
            UrdfNote::Dropped { joint, mass } => {
                write!(f, "joint '{joint}' and the {mass:.4} kg beyond it left out")
            }
            UrdfNote::Mimic { joint, follows, multiplier, offset } => write!(
                f,
                "joint '{joint}' mimics '{follows}' (× {multiplier} + {offset}) in the file; \
                 here it is an independent coordinate"
            ),
        }
    }
}

/// Which movable joints stay movable, and the value of the others.
pub(super) struct Selection {
    /// Locked joints and their values.
    pub(super) locked: HashMap<String, f64>,
    /// Locked joints whose bodies are left out rather than lumped.
    pub(super) dropped: std::collections::HashSet<String>,
    /// The link the tool frame is at (the tip), if one was named.
    pub(super) tip: Option<String>,
    /// What to do with an inertia no real body has.
    pub(super) inertia: super::InertiaPolicy,
}

/// The moving bodies so far, and what the traversal lumped.
#[derive(Default)]
struct Bodies {
    joints: Vec<Joint>,
    parents: Vec<Option<usize>>,
    links: Vec<String>,
    inertias: Vec<RigidInertia>,
    frames: Vec<Frame>,
    notes: Vec<UrdfNote>,
}

/// The tree as a chain: every movable joint that is not locked is a joint, in depth-first
/// order (children in the file's order, as urdfdom and Pinocchio number them); every link
/// attached by a fixed or locked joint is lumped into the moving body above it and becomes a
/// named frame.
pub(super) fn chain(
    robot: &urdf_rs::Robot,
    scan: &Scan,
    tree: &Tree<'_>,
    sel: &Selection,
    src: &Source<'_>,
) -> Result<(Chain, Vec<UrdfNote>)> {
    let mut b = Bodies::default();
    // The base's own inertia does not move and is not part of the model.
    let mut base_sink = RigidInertia::ZERO;
    visit(tree.base, None, Isometry3::identity(), &mut base_sink, &mut b, scan, tree, sel, src)?;
    if b.joints.is_empty() {
        return Err(src.not_serial("no movable joint between the root and the tip".into()));
    }
    let out_links = moved_links(&b.links, &b.inertias, scan, src)?;
    let n = b.joints.len();
    let build =
        if sel.inertia == super::InertiaPolicy::AsIs { Chain::tree_as_is } else { Chain::tree };
    let chain =
        build(&robot.name, tree.base, b.joints, out_links, b.parents).map_err(|e| match e {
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
    let (tool_link, tool) = tool_frame(&chain, &b.frames, sel, tree, n, src)?;
    if !scan.ignored.is_empty() || scan.meshes > 0 {
        b.notes.push(UrdfNote::Ignored { elements: scan.ignored.clone(), meshes: scan.meshes });
    }
    Ok((chain.with_frames(b.frames)?.with_tool_at(tool_link, tool)?, b.notes))
}

/// Depth-first from `link`, which sits at `pose` in body `body`'s frame (`None`: the base);
/// `sink` collects the inertia of what is rigidly attached to that body.
// Over 80 lines: the depth-first walk keeps a moving joint, lumps a fixed or
// locked one, or drops a branch, each sharing the traversal's position and outputs.
#[expect(
    clippy::too_many_arguments,
    reason = "the traversal's position, its outputs, and the file"
)]
fn visit(
    link: &str,
    body: Option<usize>,
    pose: Isometry3<f64>,
    sink: &mut RigidInertia,
    b: &mut Bodies,
    scan: &Scan,
    tree: &Tree<'_>,
    sel: &Selection,
    src: &Source<'_>,
) -> Result<()> {
    *sink = sink.add(&link_inertia(link, &pose, (scan, tree, sel), &mut b.notes, src)?);
    for jn in tree.children.get(link).cloned().unwrap_or_default() {
        let uj = tree.joints[jn];
        let child = uj.child.link.as_str();
        let movable = !tree.is_fixed(jn);
        if let Some(m) = &uj.mimic {
            if movable && !sel.locked.contains_key(jn) {
                b.notes.push(UrdfNote::Mimic {
                    joint: jn.to_string(),
                    follows: m.joint.clone(),
                    multiplier: m.multiplier.unwrap_or(1.0),
                    offset: m.offset.unwrap_or(0.0),
                });
            }
        }
        if movable && !sel.locked.contains_key(jn) {
            // Present: the tree has checked every joint against the scan.
            let Some(xj) = scan.joints.get(jn) else {
                return Err(src.urdf(
                    0,
                    "joint",
                    jn,
                    "is not found where the XML was scanned".into(),
                ));
            };
            let mut j = joint(jn, uj, xj, scan, src)?;
            j.origin = pose * iso(&uj.origin);
            let k = b.joints.len();
            b.joints.push(j);
            b.parents.push(body);
            b.links.push(child.to_string());
            b.inertias.push(RigidInertia::ZERO);
            let mut own = RigidInertia::ZERO;
            visit(child, Some(k), Isometry3::identity(), &mut own, b, scan, tree, sel, src)?;
            b.inertias[k] = own;
            continue;
        }
        // A fixed joint, or a movable one held at its locked value.
        let value = sel.locked.get(jn).copied().unwrap_or(0.0);
        let motion = if movable { joint_motion_pose(uj, value) } else { Isometry3::identity() };
        let child_pose = pose * iso(&uj.origin) * motion;
        b.frames.push(Frame { name: child.to_string(), link: body, pose: child_pose });
        if sel.dropped.contains(jn) {
            // Walk the branch into a scratch model, to report its mass, and keep none of it.
            let mut scratch = Bodies::default();
            let mut lost = RigidInertia::ZERO;
            visit(child, None, child_pose, &mut lost, &mut scratch, scan, tree, sel, src)?;
            b.frames.pop();
            let nested: f64 = scratch
                .notes
                .iter()
                .map(|n| if let UrdfNote::Dropped { mass, .. } = n { *mass } else { 0.0 })
                .sum();
            let mass = lost.mass + scratch.inertias.iter().map(|i| i.mass).sum::<f64>() + nested;
            b.notes.push(UrdfNote::Dropped { joint: jn.to_string(), mass });
            continue;
        }
        let before = sink.mass;
        visit(child, body, child_pose, sink, b, scan, tree, sel, src)?;
        if movable {
            b.notes.push(UrdfNote::Locked {
                joint: jn.to_string(),
                value,
                into: body.map(|k| b.links[k].clone()),
                mass: sink.mass - before,
            });
        }
    }
    Ok(())
}

/// The pose a movable joint adds at `value` (rotation about, or translation along, its axis).
fn joint_motion_pose(uj: &urdf_rs::Joint, value: f64) -> Isometry3<f64> {
    let axis = Vector3::from(uj.axis.xyz.0);
    let n = axis.norm();
    if n == 0.0 || !n.is_finite() {
        return Isometry3::identity();
    }
    let axis = axis / n;
    match uj.joint_type {
        urdf_rs::JointType::Prismatic => {
            Isometry3::from_parts((axis * value).into(), nalgebra::UnitQuaternion::identity())
        }
        _ => Isometry3::from_parts(
            Vector3::zeros().into(),
            nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), value),
        ),
    }
}

/// The tool frame: at the tip when one is named; else, as for a serial chain, at the end of
/// the single line of fixed links that follows the last joint (a TCP), or the last body itself.
fn tool_frame(
    chain: &Chain,
    frames: &[Frame],
    sel: &Selection,
    tree: &Tree<'_>,
    n: usize,
    src: &Source<'_>,
) -> Result<(usize, Isometry3<f64>)> {
    if let Some(tip) = &sel.tip {
        return match chain
            .frame(tip)
            .or_else(|| frames.iter().find(|f| &f.name == tip).map(|f| (f.link, f.pose)))
        {
            Some((Some(l), pose)) => Ok((l, pose)),
            _ => Err(src.not_serial(format!("tip link '{tip}' does not move with any joint"))),
        };
    }
    let last = n - 1;
    let mut link = chain.links()[last].name.as_str();
    let mut pose = Isometry3::identity();
    while let Some(ch) = tree.children.get(link) {
        let [only] = ch.as_slice() else { break };
        if !tree.is_fixed(only) {
            break;
        }
        let uj = tree.joints[only];
        pose *= iso(&uj.origin);
        link = &uj.child.link;
    }
    Ok((last, pose))
}

/// The rigid inertia of link `name` at `pose` in its body's frame.
fn link_inertia(
    name: &str,
    pose: &Isometry3<f64>,
    (scan, tree, sel): (&Scan, &Tree<'_>, &Selection),
    notes: &mut Vec<UrdfNote>,
    src: &Source<'_>,
) -> Result<RigidInertia> {
    let ul = tree.links[name];
    let (line, has_inertial) = scan.links.get(name).copied().unwrap_or((0, false));
    if !has_inertial {
        return Ok(RigidInertia::ZERO);
    }
    let m = ul.inertial.mass.value;
    if !m.is_finite() || m < 0.0 {
        return Err(src.urdf(line, "link", name, format!("mass must be positive, got {m}")));
    }
    if m == 0.0 {
        return Ok(RigidInertia::ZERO);
    }
    let i = &ul.inertial.inertia;
    let ic = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    let ic = physical_inertia(name, ic, sel.inertia, notes)
        .map_err(|e| src.urdf(line, "link", name, e))?;
    let o = pose * iso(&ul.inertial.origin);
    let r = o.rotation.to_rotation_matrix();
    let ic_b = r.matrix() * ic * r.matrix().transpose();
    Ok(RigidInertia::from_com(m, &o.translation.vector, &ic_b))
}

/// A link's inertia about its centre of mass under `policy`: as given when a real body has
/// it; otherwise refused (naming the options), kept, or balanced, with a note.
fn physical_inertia(
    name: &str,
    ic: Matrix3<f64>,
    policy: super::InertiaPolicy,
    notes: &mut Vec<UrdfNote>,
) -> std::result::Result<Matrix3<f64>, String> {
    use super::InertiaPolicy;
    let why = match check_inertia(&ic) {
        Ok(()) => return Ok(ic),
        Err(e @ (InertiaError::NonFinite | InertiaError::NotSymmetric)) => {
            return Err(e.to_string())
        }
        Err(e) => e,
    };
    let moments = match why {
        InertiaError::NotPositiveDefinite(m) | InertiaError::Triangle(m) => m,
        _ => [f64::NAN; 3],
    };
    match policy {
        InertiaPolicy::Refuse => Err(format!(
            "{why}; `--inertia as-is` computes with it as Pinocchio does, `--inertia balance` \
             evens its principal moments as MuJoCo's balanceinertia does"
        )),
        InertiaPolicy::AsIs => {
            notes.push(UrdfNote::Inertia { link: name.to_string(), moments, balanced: None });
            Ok(ic)
        }
        InertiaPolicy::Balance => {
            let mean = moments.iter().sum::<f64>() / 3.0;
            if !(mean > 0.0) {
                return Err(format!(
                    "{why}; their mean is not positive, so balancing cannot make a body of it"
                ));
            }
            notes.push(UrdfNote::Inertia { link: name.to_string(), moments, balanced: Some(mean) });
            // Equal principal moments: the same about every axis.
            Ok(Matrix3::identity() * mean)
        }
    }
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
