//! URDF export: a chain as URDF text, with `<neuromotor>` elements for the drive data URDF
//! has no element for.

use nalgebra::Isometry3;
use urdf_rs as u;

use crate::chain::{Chain, Joint, JointKind, Link};

/// Writes a chain as URDF text (with `urdf-rs`), plus `<neuromotor>` elements for the drive data
/// URDF has no element for. The tool frame becomes a massless link `<name>_tool` on a fixed joint.
pub fn to_urdf(chain: &Chain) -> String {
    let mut links = vec![massless(chain.base_name())];
    links.extend(chain.links().iter().map(link));
    let body = |p: Option<usize>| p.map_or(chain.base_name(), |p| chain.links()[p].name.as_str());
    let mut joints = Vec::new();
    for (i, (j, l)) in chain.joints().iter().zip(chain.links()).enumerate() {
        joints.push(joint(j, body(chain.parent(i)), &l.name));
    }
    // Named fixed frames come back as massless links on fixed joints.
    for f in chain.frames() {
        links.push(massless(&f.name));
        joints.push(fixed(&format!("{}_frame_joint", f.name), body(f.link), &f.name, &f.pose));
    }
    // A chain loaded from an exported URDF has the last export's tool link among its frames:
    // the new tool link takes a name not yet used (a URDF's names must be unique).
    let taken = |n: &str| links.iter().any(|l| l.name == n) || joints.iter().any(|j| j.name == n);
    let mut tool_name = format!("{}_tool", chain.name());
    let mut k = 1;
    while taken(&tool_name) || taken(&format!("{tool_name}_joint")) {
        k += 1;
        tool_name = format!("{}_tool{k}", chain.name());
    }
    let tool_joint = format!("{tool_name}_joint");
    links.push(massless(&tool_name));
    let tool_body = body(Some(chain.tool_link()));
    joints.push(fixed(&tool_joint, tool_body, &tool_name, chain.tool()));
    let robot = u::Robot {
        name: chain.name().to_string(),
        version: None,
        links,
        joints,
        materials: vec![],
    };
    let mut text = u::write_to_string(&robot).expect("a chain always serialises");
    let ext: String = chain.joints().iter().map(drive_element).collect();
    if let Some(pos) = text.rfind("</robot>") {
        text.insert_str(pos, &ext);
    }
    let mut out = String::from("<?xml version=\"1.0\"?>\n");
    out.push_str(&text);
    out.push('\n');
    out
}

fn to_pose(iso: &Isometry3<f64>) -> u::Pose {
    let (r, p, y) = iso.rotation.euler_angles();
    u::Pose { xyz: u::Vec3(iso.translation.vector.into()), rpy: u::Vec3([r, p, y]) }
}

fn fixed(name: &str, parent: &str, child: &str, pose: &Isometry3<f64>) -> u::Joint {
    u::Joint {
        name: name.to_string(),
        joint_type: u::JointType::Fixed,
        origin: to_pose(pose),
        parent: u::LinkName { link: parent.to_string() },
        child: u::LinkName { link: child.to_string() },
        axis: u::Axis::default(),
        limit: u::JointLimit::default(),
        calibration: None,
        dynamics: None,
        mimic: None,
        safety_controller: None,
    }
}

fn massless(name: &str) -> u::Link {
    u::Link {
        name: name.to_string(),
        inertial: u::Inertial::default(),
        visual: vec![],
        collision: vec![],
    }
}

fn link(l: &Link) -> u::Link {
    let i = &l.inertia;
    u::Link {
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
    }
}

fn joint(j: &Joint, parent: &str, child: &str) -> u::Joint {
    let limit = j.limits.map_or(u::JointLimit::default(), |lim| u::JointLimit {
        lower: lim.lower,
        upper: lim.upper,
        effort: lim.effort,
        velocity: lim.velocity,
        ..u::JointLimit::default()
    });
    u::Joint {
        name: j.name.clone(),
        joint_type: match j.kind {
            JointKind::Revolute => u::JointType::Revolute,
            JointKind::Continuous => u::JointType::Continuous,
            JointKind::Prismatic => u::JointType::Prismatic,
        },
        origin: to_pose(&j.origin),
        parent: u::LinkName { link: parent.to_string() },
        child: u::LinkName { link: child.to_string() },
        axis: u::Axis { xyz: u::Vec3(j.axis.into()) },
        limit,
        calibration: None,
        dynamics: (!(j.friction.viscous == 0.0 && j.friction.coulomb == 0.0))
            .then_some(u::Dynamics { damping: j.friction.viscous, friction: j.friction.coulomb }),
        mimic: None,
        safety_controller: None,
    }
}

/// The `<neuromotor>` element of a joint's drive data, or nothing when it has none.
fn drive_element(j: &Joint) -> String {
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
    if attrs.is_empty() {
        String::new()
    } else {
        format!("  <neuromotor joint=\"{}\"{attrs}/>\n", j.name)
    }
}
