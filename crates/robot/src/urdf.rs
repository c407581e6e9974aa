//! URDF loading (with `urdf-rs`) and export.
//!
//! The loader follows the kinematic tree from its root to a tip, merging links attached by
//! fixed joints into their parent body, and reports what it cannot use with the file, line and
//! joint or link name. Drive data that URDF has no element for (gear ratio, rotor inertia,
//! joint elasticity, Stribeck friction) travels in `<neuromotor joint="…" …/>` elements under
//! `<robot>`, which other URDF tools ignore.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::chain::{
    check_inertia, pose, Chain, Flexibility, Friction, Joint, JointKind, Limits, Link, Stribeck,
};
use crate::error::{Result, RobotError};
use crate::spatial::{skew, RigidInertia};

/// Options of [`load_urdf_with`].
#[derive(Debug, Clone, Default)]
pub struct UrdfOptions {
    /// The tip link: needed when the tree branches, to pick the chain from the root to it.
    /// Movable branches off that path are left out (held at zero).
    pub tip: Option<String>,
}

/// Loads a serial chain from a URDF file.
///
/// # Errors
/// [`RobotError::Io`], [`RobotError::Xml`] for unparsable XML, [`RobotError::Urdf`] naming the
/// joint or link (unknown or unsupported joint type, missing limits on a revolute or prismatic
/// joint, non-positive mass of a moving link, an inertia that is not positive definite or breaks
/// the triangle inequality, bad drive data), [`RobotError::NotSerialChain`].
pub fn load_urdf(path: impl AsRef<Path>) -> Result<Chain> {
    load_urdf_with(path, &UrdfOptions::default())
}

/// [`load_urdf`] with options.
pub fn load_urdf_with(path: impl AsRef<Path>, opt: &UrdfOptions) -> Result<Chain> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .map_err(|cause| RobotError::Io { path: path.to_path_buf(), cause })?;
    parse_urdf(&text, &path.display().to_string(), opt)
}

#[derive(Debug)]
struct XmlJoint {
    line: u32,
    kind: String,
    has_limit: bool,
}

#[derive(Debug, Default, Clone, Copy)]
struct Drive {
    gear_ratio: Option<f64>,
    rotor_inertia: Option<f64>,
    motor_inertia: Option<f64>,
    stiffness: Option<f64>,
    damping: Option<f64>,
    stribeck_static: Option<f64>,
    stribeck_velocity: Option<f64>,
}

/// Parses URDF text; `file` names it in errors.
pub fn parse_urdf(text: &str, file: &str, opt: &UrdfOptions) -> Result<Chain> {
    let xml_err = |message: String| RobotError::Xml { file: file.to_string(), message };
    let doc = roxmltree::Document::parse(text).map_err(|e| xml_err(e.to_string()))?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(xml_err(format!(
            "the root element is <{}>, not <robot>",
            root.tag_name().name()
        )));
    }
    let line_of = |n: &roxmltree::Node<'_, '_>| doc.text_pos_at(n.range().start).row;
    let urdf_err = |line: u32, element: &'static str, name: &str, message: String| {
        RobotError::Urdf { file: file.to_string(), line, element, name: name.to_string(), message }
    };

    let mut xjoints: HashMap<String, XmlJoint> = HashMap::new();
    let mut xlinks: HashMap<String, (u32, bool)> = HashMap::new();
    let mut drives: HashMap<String, (u32, Drive)> = HashMap::new();
    for n in root.children().filter(|n| n.is_element()) {
        let name = n.attribute("name").unwrap_or("").to_string();
        match n.tag_name().name() {
            "link" => {
                let has_inertial = n.children().any(|c| c.has_tag_name("inertial"));
                xlinks.insert(name, (line_of(&n), has_inertial));
            }
            "joint" => {
                let line = line_of(&n);
                let kind = n.attribute("type").unwrap_or("").to_string();
                match kind.as_str() {
                    "revolute" | "continuous" | "prismatic" | "fixed" => {}
                    "floating" | "planar" | "spherical" => {
                        return Err(urdf_err(line, "joint", &name, format!("joint type '{kind}' is not supported in a serial arm (use revolute, continuous, prismatic or fixed)")))
                    }
                    "" => return Err(urdf_err(line, "joint", &name, "has no type attribute".into())),
                    other => return Err(urdf_err(line, "joint", &name, format!("unknown joint type '{other}'"))),
                }
                let attr_of = |tag: &str| {
                    n.children()
                        .find(|c| c.has_tag_name(tag))
                        .and_then(|c| c.attribute("link").map(str::to_string))
                };
                attr_of("parent").ok_or_else(|| {
                    urdf_err(line, "joint", &name, "has no <parent link=…>".into())
                })?;
                attr_of("child").ok_or_else(|| {
                    urdf_err(line, "joint", &name, "has no <child link=…>".into())
                })?;
                let has_limit = n.children().any(|c| c.has_tag_name("limit"));
                xjoints.insert(name, XmlJoint { line, kind, has_limit });
            }
            "neuromotor" => {
                let line = line_of(&n);
                let joint = n.attribute("joint").ok_or_else(|| {
                    urdf_err(line, "joint", "", "<neuromotor> needs a joint attribute".into())
                })?;
                let mut d = Drive::default();
                for a in n.attributes() {
                    let slot = match a.name() {
                        "joint" => continue,
                        "gear_ratio" => &mut d.gear_ratio,
                        "rotor_inertia" => &mut d.rotor_inertia,
                        "motor_inertia" => &mut d.motor_inertia,
                        "stiffness" => &mut d.stiffness,
                        "damping" => &mut d.damping,
                        "stribeck_static" => &mut d.stribeck_static,
                        "stribeck_velocity" => &mut d.stribeck_velocity,
                        other => {
                            return Err(urdf_err(
                                line,
                                "joint",
                                joint,
                                format!("<neuromotor>: unknown attribute '{other}'"),
                            ))
                        }
                    };
                    let v: f64 = a.value().trim().parse().map_err(|_| {
                        urdf_err(
                            line,
                            "joint",
                            joint,
                            format!("<neuromotor>: {} = '{}' is not a number", a.name(), a.value()),
                        )
                    })?;
                    *slot = Some(v);
                }
                drives.insert(joint.to_string(), (line, d));
            }
            _ => {}
        }
    }

    let robot = urdf_rs::read_from_string(text).map_err(|e| xml_err(e.to_string()))?;
    let ulinks: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let ujoints: HashMap<&str, &urdf_rs::Joint> =
        robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();

    // Tree structure.
    let mut children: HashMap<&str, Vec<&str>> = HashMap::new();
    let mut parent_joint: HashMap<&str, &str> = HashMap::new();
    for j in &robot.joints {
        let xj = &xjoints[&j.name];
        for l in [&j.parent.link, &j.child.link] {
            if !ulinks.contains_key(l.as_str()) {
                return Err(urdf_err(
                    xj.line,
                    "joint",
                    &j.name,
                    format!("refers to link '{l}', which does not exist"),
                ));
            }
        }
        if let Some(other) = parent_joint.insert(&j.child.link, &j.name) {
            return Err(RobotError::NotSerialChain {
                file: file.into(),
                message: format!(
                    "link '{}' is the child of both '{other}' and '{}'",
                    j.child.link, j.name
                ),
            });
        }
        children.entry(j.parent.link.as_str()).or_default().push(&j.name);
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !parent_joint.contains_key(l))
        .collect();
    let base = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(RobotError::NotSerialChain {
                file: file.into(),
                message: "the joints form a loop (no root link)".into(),
            })
        }
        many => {
            return Err(RobotError::NotSerialChain {
                file: file.into(),
                message: format!("several root links: {}", many.join(", ")),
            })
        }
    };
    // Whether the subtree below a link holds a movable joint.
    fn movable_below(
        link: &str,
        children: &HashMap<&str, Vec<&str>>,
        ujoints: &HashMap<&str, &urdf_rs::Joint>,
    ) -> bool {
        children.get(link).into_iter().flatten().any(|j| {
            let uj = ujoints[j];
            uj.joint_type != urdf_rs::JointType::Fixed
                || movable_below(&uj.child.link, children, ujoints)
        })
    }

    // The path of joints from the root.
    let path: Vec<&str> = if let Some(tip) = &opt.tip {
        if !ulinks.contains_key(tip.as_str()) {
            return Err(RobotError::NotSerialChain {
                file: file.into(),
                message: format!("tip link '{tip}' does not exist"),
            });
        }
        let mut p = Vec::new();
        let mut l = tip.as_str();
        while let Some(j) = parent_joint.get(l) {
            p.push(*j);
            l = &ujoints[j].parent.link;
        }
        p.reverse();
        p
    } else {
        let mut p = Vec::new();
        let mut l = base;
        loop {
            let ch = children.get(l).cloned().unwrap_or_default();
            let moving: Vec<&str> = ch
                .iter()
                .copied()
                .filter(|j| {
                    ujoints[j].joint_type != urdf_rs::JointType::Fixed
                        || movable_below(&ujoints[j].child.link, &children, &ujoints)
                })
                .collect();
            let next = match moving.len() {
                0 if ch.len() == 1 => ch[0],
                0 => break,
                1 => moving[0],
                _ => {
                    return Err(RobotError::NotSerialChain {
                        file: file.into(),
                        message: format!(
                        "link '{l}' branches into joints {}; name the tip link to choose a chain",
                        moving.join(", ")
                    ),
                    })
                }
            };
            p.push(next);
            l = &ujoints[next].child.link;
        }
        p
    };

    let iso = |p: &urdf_rs::Pose| pose(p.xyz.0, p.rpy.0);
    // Rigid inertia of link `name` and of everything fixed to it off the path, in its frame.
    let on_path: std::collections::HashSet<&str> = path.iter().copied().collect();
    let link_inertia = |name: &str| -> Result<RigidInertia> {
        let mut total = RigidInertia::ZERO;
        let mut stack = vec![(name.to_string(), Isometry3::<f64>::identity())];
        while let Some((ln, t)) = stack.pop() {
            let ul = ulinks[ln.as_str()];
            let (line, has_inertial) = xlinks.get(&ln).copied().unwrap_or((0, false));
            if has_inertial {
                let m = ul.inertial.mass.value;
                if !m.is_finite() || m < 0.0 {
                    return Err(urdf_err(
                        line,
                        "link",
                        &ln,
                        format!("mass must be positive, got {m}"),
                    ));
                }
                if m > 0.0 {
                    let i = &ul.inertial.inertia;
                    let ic =
                        Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
                    check_inertia(&ic).map_err(|msg| urdf_err(line, "link", &ln, msg))?;
                    let o = t * iso(&ul.inertial.origin);
                    let r = o.rotation.to_rotation_matrix();
                    let ic_b = r.matrix() * ic * r.matrix().transpose();
                    total = total.add(&RigidInertia::from_com(m, &o.translation.vector, &ic_b));
                }
            }
            for j in children.get(ln.as_str()).into_iter().flatten() {
                let uj = ujoints[j];
                if uj.joint_type == urdf_rs::JointType::Fixed && !on_path.contains(j) {
                    stack.push((uj.child.link.clone(), t * iso(&uj.origin)));
                }
            }
        }
        Ok(total)
    };

    let mut joints = Vec::new();
    let mut links = Vec::new();
    let mut inertias: Vec<RigidInertia> = Vec::new();
    let mut pending = Isometry3::identity();
    for jn in &path {
        let uj = ujoints[jn];
        let xj = &xjoints[*jn];
        let child_inertia = link_inertia(&uj.child.link)?;
        if uj.joint_type == urdf_rs::JointType::Fixed {
            pending *= iso(&uj.origin);
            if let Some(last) = inertias.last_mut() {
                let x = crate::spatial::Xform {
                    rot: *pending.rotation.to_rotation_matrix().matrix(),
                    pos: pending.translation.vector,
                };
                *last = last.add(&child_inertia.in_parent(&x));
            }
            continue;
        }
        let kind = match uj.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            _ => JointKind::Prismatic,
        };
        let l = &uj.limit;
        let inf_if_zero = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
        let limits = match kind {
            JointKind::Continuous => xj.has_limit.then(|| Limits {
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
                effort: inf_if_zero(l.effort),
                velocity: inf_if_zero(l.velocity),
            }),
            _ => {
                if !xj.has_limit {
                    return Err(urdf_err(
                        xj.line,
                        "joint",
                        jn,
                        format!(
                            "a {} joint needs a <limit lower=… upper=… effort=… velocity=…/>",
                            xj.kind
                        ),
                    ));
                }
                if !(l.lower <= l.upper) {
                    return Err(urdf_err(
                        xj.line,
                        "joint",
                        jn,
                        format!("limit lower {} is above upper {}", l.lower, l.upper),
                    ));
                }
                Some(Limits {
                    lower: l.lower,
                    upper: l.upper,
                    effort: inf_if_zero(l.effort),
                    velocity: inf_if_zero(l.velocity),
                })
            }
        };
        let (dline, drive) = drives.get(*jn).copied().unwrap_or((xj.line, Drive::default()));
        let mut friction = Friction::default();
        if let Some(d) = &uj.dynamics {
            friction.viscous = d.damping;
            friction.coulomb = d.friction;
        }
        if let (Some(s), Some(v)) = (drive.stribeck_static, drive.stribeck_velocity) {
            friction.stribeck = Some(Stribeck { static_friction: s, velocity: v });
        }
        let flexibility = match (drive.motor_inertia, drive.stiffness) {
            (Some(motor_inertia), Some(stiffness)) => Some(Flexibility {
                motor_inertia,
                stiffness,
                damping: drive.damping.unwrap_or(0.0),
            }),
            (None, None) => None,
            _ => {
                return Err(urdf_err(
                    dline,
                    "joint",
                    jn,
                    "<neuromotor>: joint elasticity needs both motor_inertia and stiffness".into(),
                ))
            }
        };
        joints.push(Joint {
            name: jn.to_string(),
            kind,
            axis: Vector3::from(uj.axis.xyz.0),
            origin: pending * iso(&uj.origin),
            limits,
            friction,
            flexibility,
            gear_ratio: drive.gear_ratio.unwrap_or(1.0),
            rotor_inertia: drive.rotor_inertia.unwrap_or(0.0),
        });
        pending = Isometry3::identity();
        inertias.push(child_inertia);
        links.push(uj.child.link.clone());
    }
    if joints.is_empty() {
        return Err(RobotError::NotSerialChain {
            file: file.into(),
            message: "no movable joint between the root and the tip".into(),
        });
    }
    let mut out_links = Vec::new();
    for (name, ri) in links.iter().zip(&inertias) {
        let line = xlinks.get(name).map_or(0, |x| x.0);
        if !(ri.mass > 0.0) {
            return Err(urdf_err(
                line,
                "link",
                name,
                "a link moved by a joint needs a positive mass (it has no <inertial>, or mass 0)"
                    .into(),
            ));
        }
        let com = ri.h / ri.mass;
        let s = skew(&com);
        let ic = ri.inertia + s * s * ri.mass;
        let ic = (ic + ic.transpose()) * 0.5;
        out_links.push(Link { name: name.clone(), mass: ri.mass, com, inertia: ic });
    }
    let chain = Chain::new(&robot.name, base, joints, out_links).map_err(|e| match e {
        RobotError::InvalidModel { element, name, message } => {
            let line = if element == "joint" {
                xjoints.get(&name).map_or(0, |j| j.line)
            } else {
                xlinks.get(&name).map_or(0, |l| l.0)
            };
            urdf_err(line, element, &name, message)
        }
        other => other,
    })?;
    chain.with_tool(pending)
}

/// Writes a chain as URDF text (with `urdf-rs`), plus `<neuromotor>` elements for the drive data
/// URDF has no element for. The tool frame becomes a massless link `<name>_tool` on a fixed joint.
pub fn to_urdf(chain: &Chain) -> String {
    use urdf_rs as u;
    let to_pose = |iso: &Isometry3<f64>| {
        let (r, p, y) = iso.rotation.euler_angles();
        u::Pose { xyz: u::Vec3(iso.translation.vector.into()), rpy: u::Vec3([r, p, y]) }
    };
    let mut links = vec![u::Link {
        name: chain.base_name().to_string(),
        inertial: u::Inertial::default(),
        visual: vec![],
        collision: vec![],
    }];
    for l in chain.links() {
        let i = &l.inertia;
        links.push(u::Link {
            name: l.name.clone(),
            inertial: u::Inertial {
                origin: u::Pose { xyz: u::Vec3(l.com.into()), rpy: u::Vec3([0.0; 3]) },
                mass: u::Mass { value: l.mass },
                inertia: u::Inertia {
                    ixx: i[(0, 0)],
                    ixy: i[(0, 1)],
                    ixz: i[(0, 2)],
                    iyy: i[(1, 1)],
                    iyz: i[(1, 2)],
                    izz: i[(2, 2)],
                },
            },
            visual: vec![],
            collision: vec![],
        });
    }
    let mut joints = Vec::new();
    let mut parent = chain.base_name().to_string();
    for (j, l) in chain.joints().iter().zip(chain.links()) {
        let limit = j.limits.map_or(u::JointLimit::default(), |lim| u::JointLimit {
            lower: lim.lower,
            upper: lim.upper,
            effort: lim.effort,
            velocity: lim.velocity,
            ..u::JointLimit::default()
        });
        joints.push(u::Joint {
            name: j.name.clone(),
            joint_type: match j.kind {
                JointKind::Revolute => u::JointType::Revolute,
                JointKind::Continuous => u::JointType::Continuous,
                JointKind::Prismatic => u::JointType::Prismatic,
            },
            origin: to_pose(&j.origin),
            parent: u::LinkName { link: parent.clone() },
            child: u::LinkName { link: l.name.clone() },
            axis: u::Axis { xyz: u::Vec3(j.axis.into()) },
            limit,
            calibration: None,
            dynamics: (!(j.friction.viscous == 0.0 && j.friction.coulomb == 0.0)).then_some(
                u::Dynamics { damping: j.friction.viscous, friction: j.friction.coulomb },
            ),
            mimic: None,
            safety_controller: None,
        });
        parent = l.name.clone();
    }
    let tool_name = format!("{}_tool", chain.name());
    links.push(u::Link {
        name: tool_name.clone(),
        inertial: u::Inertial::default(),
        visual: vec![],
        collision: vec![],
    });
    joints.push(u::Joint {
        name: format!("{}_tool_joint", chain.name()),
        joint_type: u::JointType::Fixed,
        origin: to_pose(chain.tool()),
        parent: u::LinkName { link: parent },
        child: u::LinkName { link: tool_name },
        axis: u::Axis::default(),
        limit: u::JointLimit::default(),
        calibration: None,
        dynamics: None,
        mimic: None,
        safety_controller: None,
    });
    let robot = u::Robot {
        name: chain.name().to_string(),
        version: None,
        links,
        joints,
        materials: vec![],
    };
    let mut text = u::write_to_string(&robot).expect("a chain always serialises");
    let mut ext = String::new();
    for j in chain.joints() {
        let mut attrs = String::new();
        if j.gear_ratio != 1.0 {
            attrs.push_str(&format!(" gear_ratio=\"{:?}\"", j.gear_ratio));
        }
        if j.rotor_inertia != 0.0 {
            attrs.push_str(&format!(" rotor_inertia=\"{:?}\"", j.rotor_inertia));
        }
        if let Some(f) = j.flexibility {
            attrs.push_str(&format!(
                " motor_inertia=\"{:?}\" stiffness=\"{:?}\" damping=\"{:?}\"",
                f.motor_inertia, f.stiffness, f.damping
            ));
        }
        if let Some(s) = j.friction.stribeck {
            attrs.push_str(&format!(
                " stribeck_static=\"{:?}\" stribeck_velocity=\"{:?}\"",
                s.static_friction, s.velocity
            ));
        }
        if !attrs.is_empty() {
            ext.push_str(&format!("  <neuromotor joint=\"{}\"{attrs}/>\n", j.name));
        }
    }
    if let Some(pos) = text.rfind("</robot>") {
        text.insert_str(pos, &ext);
    }
    let mut out = String::from("<?xml version=\"1.0\"?>\n");
    out.push_str(&text);
    out.push('\n');
    out
}
