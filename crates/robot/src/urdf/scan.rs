//! The XML pass: what `urdf-rs` does not keep — each element's source line, each joint's type
//! and whether it has limits, each link's `<inertial>` — and the `<neuromotor>` drive data.
//! Unsupported joint types are refused here, naming the line.

use std::collections::HashMap;

use super::Source;
use crate::error::Result;

/// A joint as the XML has it.
#[derive(Debug)]
pub(super) struct XmlJoint {
    pub(super) line: u32,
    pub(super) kind: String,
    pub(super) has_limit: bool,
}

/// Drive data of a `<neuromotor joint="…" …/>` element.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct Drive {
    pub(super) gear_ratio: Option<f64>,
    pub(super) rotor_inertia: Option<f64>,
    pub(super) motor_inertia: Option<f64>,
    pub(super) stiffness: Option<f64>,
    pub(super) damping: Option<f64>,
    pub(super) stribeck_static: Option<f64>,
    pub(super) stribeck_velocity: Option<f64>,
}

/// What the XML pass found.
#[derive(Debug, Default)]
pub(super) struct Scan {
    pub(super) joints: HashMap<String, XmlJoint>,
    /// Per link: its line and whether it has an `<inertial>`.
    pub(super) links: HashMap<String, (u32, bool)>,
    /// Per joint: the line of its `<neuromotor>` element and the drive data.
    pub(super) drives: HashMap<String, (u32, Drive)>,
    /// Top-level elements that carry nothing for the dynamics (`<transmission>`, `<gazebo>`,
    /// `<ros2_control>`…), with their counts, in order of first appearance.
    pub(super) ignored: Vec<(String, usize)>,
    /// `<mesh>` references (visual and collision geometry; no part of the dynamics).
    pub(super) meshes: usize,
}

/// Reads the document's elements.
pub(super) fn scan(text: &str, src: &Source<'_>) -> Result<Scan> {
    let doc = roxmltree::Document::parse(text).map_err(|e| src.xml(e.to_string()))?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(
            src.xml(format!("the root element is <{}>, not <robot>", root.tag_name().name()))
        );
    }
    let mut out = Scan::default();
    let mut materials: HashMap<String, u32> = HashMap::new();
    for n in root.children().filter(|n| n.is_element()) {
        let line = doc.text_pos_at(n.range().start).row;
        let name = n.attribute("name").unwrap_or("").to_string();
        match n.tag_name().name() {
            "link" => {
                if let Some(&(first, _)) = out.links.get(&name) {
                    return Err(duplicate(src, line, "link", &name, first));
                }
                let has_inertial = n.children().any(|c| c.has_tag_name("inertial"));
                out.links.insert(name, (line, has_inertial));
            }
            "joint" => {
                if let Some(first) = out.joints.get(&name) {
                    return Err(duplicate(src, line, "joint", &name, first.line));
                }
                let joint = joint(&n, line, &name, src)?;
                out.joints.insert(name, joint);
            }
            "neuromotor" => {
                let (joint, d) = drive(&n, line, src)?;
                if let Some(&(first, _)) = out.drives.get(&joint) {
                    return Err(src.urdf(
                        line,
                        "joint",
                        &joint,
                        format!("a second <neuromotor> element for this joint (the first is on line {first})"),
                    ));
                }
                out.drives.insert(joint, (line, d));
            }
            "material" => {
                if let Some(&first) = materials.get(&name) {
                    return Err(duplicate(src, line, "material", &name, first));
                }
                materials.insert(name, line);
            }
            other => match out.ignored.iter_mut().find(|(t, _)| t == other) {
                Some(e) => e.1 += 1,
                None => out.ignored.push((other.to_string(), 1)),
            },
        }
    }
    out.meshes = root.descendants().filter(|n| n.has_tag_name("mesh")).count();
    Ok(out)
}

/// A second top-level element of a kind under a name already taken: urdfdom refuses the file
/// ("… is not unique"), and so do we — keeping either silently would drop a body or a joint.
fn duplicate(
    src: &Source<'_>,
    line: u32,
    element: &'static str,
    name: &str,
    first: u32,
) -> crate::error::RobotError {
    src.urdf(
        line,
        element,
        name,
        format!("is not unique: a {element} of this name is already on line {first}"),
    )
}

fn joint(n: &roxmltree::Node<'_, '_>, line: u32, name: &str, src: &Source<'_>) -> Result<XmlJoint> {
    let kind = n.attribute("type").unwrap_or("").to_string();
    match kind.as_str() {
        "revolute" | "continuous" | "prismatic" | "fixed" => {}
        "floating" | "planar" | "spherical" => {
            return Err(src.urdf(
                line,
                "joint",
                name,
                format!(
                    "joint type '{kind}' is not supported in a serial arm (use revolute, \
                     continuous, prismatic or fixed)"
                ),
            ))
        }
        "" => return Err(src.urdf(line, "joint", name, "has no type attribute".into())),
        other => {
            return Err(src.urdf(line, "joint", name, format!("unknown joint type '{other}'")))
        }
    }
    let link_of =
        |tag: &str| n.children().find(|c| c.has_tag_name(tag)).and_then(|c| c.attribute("link"));
    link_of("parent")
        .ok_or_else(|| src.urdf(line, "joint", name, "has no <parent link=…>".into()))?;
    link_of("child")
        .ok_or_else(|| src.urdf(line, "joint", name, "has no <child link=…>".into()))?;
    let has_limit = n.children().any(|c| c.has_tag_name("limit"));
    Ok(XmlJoint { line, kind, has_limit })
}

fn drive(n: &roxmltree::Node<'_, '_>, line: u32, src: &Source<'_>) -> Result<(String, Drive)> {
    let joint = n.attribute("joint").ok_or_else(|| {
        src.urdf(line, "joint", "", "<neuromotor> needs a joint attribute".into())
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
                return Err(src.urdf(
                    line,
                    "joint",
                    joint,
                    format!("<neuromotor>: unknown attribute '{other}'"),
                ))
            }
        };
        let v: f64 = a.value().trim().parse().map_err(|_| {
            src.urdf(
                line,
                "joint",
                joint,
                format!("<neuromotor>: {} = '{}' is not a number", a.name(), a.value()),
            )
        })?;
        *slot = Some(v);
    }
    Ok((joint.to_string(), d))
}
