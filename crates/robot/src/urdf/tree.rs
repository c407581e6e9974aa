//! The kinematic tree of a URDF: parent and children of every link, the root, and the path
//! of joints from the root to the tip.

use std::collections::HashMap;

use super::scan::Scan;
use super::Source;
use crate::error::Result;

/// Links and joints by name, with the tree's structure.
pub(super) struct Tree<'a> {
    pub(super) links: HashMap<&'a str, &'a urdf_rs::Link>,
    pub(super) joints: HashMap<&'a str, &'a urdf_rs::Joint>,
    /// Per link, the joints it is the parent of.
    pub(super) children: HashMap<&'a str, Vec<&'a str>>,
    /// Per link, the joint it is the child of.
    parent_joint: HashMap<&'a str, &'a str>,
    /// The root link.
    pub(super) base: &'a str,
}

impl<'a> Tree<'a> {
    /// The tree of `robot`: every joint's links exist, every link has at most one parent,
    /// and there is exactly one root.
    pub(super) fn new(robot: &'a urdf_rs::Robot, scan: &Scan, src: &Source<'_>) -> Result<Self> {
        let links: HashMap<&str, &urdf_rs::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let joints: HashMap<&str, &urdf_rs::Joint> =
            robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
        let mut children: HashMap<&str, Vec<&str>> = HashMap::new();
        let mut parent_joint: HashMap<&str, &str> = HashMap::new();
        for j in &robot.joints {
            // Our line-numbering pass and urdf-rs must see the same joints; where they do not
            // (markup one of them reads differently), the file is refused rather than guessed.
            let Some(xj) = scan.joints.get(&j.name) else {
                return Err(src.urdf(
                    0,
                    "joint",
                    &j.name,
                    "is not found where the XML was scanned (an escaped or malformed name?)".into(),
                ));
            };
            if let Some(m) = &j.mimic {
                if !robot.joints.iter().any(|o| o.name == m.joint) {
                    return Err(src.urdf(
                        xj.line,
                        "joint",
                        &j.name,
                        format!("mimics joint '{}', which does not exist", m.joint),
                    ));
                }
            }
            for l in [&j.parent.link, &j.child.link] {
                if !links.contains_key(l.as_str()) {
                    return Err(src.urdf(
                        xj.line,
                        "joint",
                        &j.name,
                        format!("refers to link '{l}', which does not exist"),
                    ));
                }
            }
            if let Some(other) = parent_joint.insert(&j.child.link, &j.name) {
                return Err(src.not_serial(format!(
                    "link '{}' is the child of both '{other}' and '{}'",
                    j.child.link, j.name
                )));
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
            [] => return Err(src.not_serial("the joints form a loop (no root link)".into())),
            many => return Err(src.not_serial(format!("several root links: {}", many.join(", ")))),
        };
        Ok(Tree { links, joints, children, parent_joint, base })
    }

    /// Whether joint `joint` is fixed in the file.
    pub(super) fn is_fixed(&self, joint: &str) -> bool {
        self.joints[joint].joint_type == urdf_rs::JointType::Fixed
    }

    /// The joints from the root to `tip` (every joint on the way, fixed or not).
    pub(super) fn path_to(&self, tip: &str, src: &Source<'_>) -> Result<Vec<&'a str>> {
        if !self.links.contains_key(tip) {
            return Err(src.not_serial(format!("tip link '{tip}' does not exist")));
        }
        let mut p = Vec::new();
        let mut l = tip;
        while let Some(j) = self.parent_joint.get(l) {
            if p.len() > self.joints.len() {
                return Err(src.not_serial(format!("the joints above '{tip}' form a loop")));
            }
            p.push(*j);
            l = &self.joints[j].parent.link;
        }
        p.reverse();
        Ok(p)
    }
}
