//! URDF loading (with `urdf-rs`) and export.
//!
//! The loader keeps the whole kinematic tree (an arm with its gripper's fingers), in
//! depth-first order, merging links attached by fixed or locked joints into the moving body
//! above them (each stays addressable as a named frame); with a tip link it keeps only the
//! joints on the way to it and locks the others at zero, saying which bodies it lumped and
//! where. What it cannot use is reported with the file, line and joint or link name. Drive data that URDF has no element for (gear ratio, rotor inertia,
//! joint elasticity, Stribeck friction) travels in `<neuromotor joint="…" …/>` elements under
//! `<robot>`, which other URDF tools ignore.

mod build;
mod export;
mod scan;
mod tree;
mod write;

use std::path::Path;

pub use export::to_urdf;
pub use write::{parameter_changes_csv, write_parameters, ParameterChange};

use crate::chain::Chain;
use crate::error::{Result, RobotError};

pub use build::UrdfNote;

/// What the loader does with a link whose inertia no real body has (not positive definite, or
/// principal moments breaking the triangle inequality) — common in published description
/// files (a gripper's finger pads, placeholder links).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InertiaPolicy {
    /// Refuse the file, naming the link and these options (urdfdom's and MuJoCo's default).
    #[default]
    Refuse,
    /// Keep the numbers as given, as Pinocchio does ([`Chain::tree_as_is`]): the dynamics are
    /// those of the numbers, not of a physical body.
    AsIs,
    /// Set the three principal moments to their mean, as MuJoCo's `balanceinertia` does,
    /// and say by how much each moved (refused still when the mean is not positive).
    Balance,
}

/// Options of [`load_urdf_with`].
#[derive(Debug, Clone, Default)]
pub struct UrdfOptions {
    /// A tip link: keep only the movable joints on the way from the root to it (a serial
    /// chain), lock the others at zero and lump what hangs from them; the tool frame is the
    /// tip's.
    pub tip: Option<String>,
    /// Joints held at a value (rad or m), the bodies beyond them lumped into their parent
    /// body (Pinocchio's reduced model), e.g. a gripper's fingers.
    pub lock: Vec<(String, f64)>,
    /// With a tip: leave out the bodies off the path to it instead of lumping them (each
    /// reported with its mass).
    pub drop_branches: bool,
    /// A link's inertia that no real body has: refused, kept, or balanced.
    pub inertia: InertiaPolicy,
}

/// Loads an arm (a kinematic tree, or the chain to a tip) from a URDF file.
///
/// # Errors
/// [`RobotError::Io`], [`RobotError::Xml`] for unparsable XML, [`RobotError::Urdf`] naming the
/// joint or link (unknown or unsupported joint type, missing limits on a revolute or prismatic
/// joint, non-positive mass of a moving link, an inertia that is not positive definite or breaks
/// the triangle inequality, bad drive data, a lock on a joint that does not move or outside its
/// limits, a link, joint or material name used twice, a mimic of a joint that does not exist),
/// and [`RobotError::NotSerialChain`] for a file whose links do not form one tree.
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

/// [`load_urdf_with`], and what the loader did that the file does not say.
///
/// # Errors
/// As [`load_urdf`].
pub fn load_urdf_with_notes(
    path: impl AsRef<Path>,
    opt: &UrdfOptions,
) -> Result<(Chain, Vec<UrdfNote>)> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .map_err(|cause| RobotError::Io { path: path.to_path_buf(), cause })?;
    parse_urdf_with_notes(&text, &path.display().to_string(), opt)
}

/// Parses URDF text; `file` names it in errors.
///
/// # Errors
/// As [`load_urdf`].
pub fn parse_urdf(text: &str, file: &str, opt: &UrdfOptions) -> Result<Chain> {
    parse_urdf_with_notes(text, file, opt).map(|(c, _)| c)
}

/// [`parse_urdf`], and what the loader did that the file does not say.
///
/// Four stages: an XML pass reads what `urdf-rs` does not keep (source lines, joint types,
/// the `<neuromotor>` drive data) and refuses unsupported elements; `urdf-rs` reads the rest;
/// the tree's root is found and the joints to keep chosen (all, or those to the tip, less the
/// locked ones); a depth-first walk turns them into joints and bodies, lumping the rest.
///
/// # Errors
/// As [`load_urdf`].
pub fn parse_urdf_with_notes(
    text: &str,
    file: &str,
    opt: &UrdfOptions,
) -> Result<(Chain, Vec<UrdfNote>)> {
    let src = Source { file };
    if text.contains("<xacro:") {
        return Err(src.xml(
            "this is a xacro file, not URDF; expand it first (`xacro FILE.urdf.xacro > \
             FILE.urdf`, from ROS's xacro package)"
                .into(),
        ));
    }
    let scan = scan::scan(text, &src)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| src.xml(e.to_string()))?;
    let tree = tree::Tree::new(&robot, &scan, &src)?;
    let sel = selection(&tree, &scan, opt, &src)?;
    build::chain(&robot, &scan, &tree, &sel, &src)
}

/// The locked joints: those asked for, and with a tip every movable joint off its path.
fn selection(
    tree: &tree::Tree<'_>,
    scan: &scan::Scan,
    opt: &UrdfOptions,
    src: &Source<'_>,
) -> Result<build::Selection> {
    let mut locked = std::collections::HashMap::new();
    for (name, value) in &opt.lock {
        let Some(xj) = scan.joints.get(name) else {
            return Err(src.urdf(0, "joint", name, "cannot be locked: no such joint".into()));
        };
        if tree.is_fixed(name) {
            return Err(src.urdf(xj.line, "joint", name, "cannot be locked: it is fixed".into()));
        }
        if !value.is_finite() {
            return Err(src.urdf(
                xj.line,
                "joint",
                name,
                format!("lock value {value} is not finite"),
            ));
        }
        if xj.kind != "continuous" && xj.has_limit {
            if let Some(j) = tree.joints.get(name.as_str()) {
                let (lo, hi) = (j.limit.lower, j.limit.upper);
                if *value < lo || *value > hi {
                    return Err(src.urdf(
                        xj.line,
                        "joint",
                        name,
                        format!("lock value {value} is outside the joint's limits [{lo}, {hi}]"),
                    ));
                }
            }
        }
        locked.insert(name.clone(), *value);
    }
    let mut dropped = std::collections::HashSet::new();
    if let Some(tip) = &opt.tip {
        let path: std::collections::HashSet<&str> = tree.path_to(tip, src)?.into_iter().collect();
        for name in tree.joints.keys() {
            if !tree.is_fixed(name) && !path.contains(name) {
                locked.entry(name.to_string()).or_insert(0.0);
                if opt.drop_branches {
                    dropped.insert(name.to_string());
                }
            }
        }
    }
    Ok(build::Selection { locked, dropped, tip: opt.tip.clone(), inertia: opt.inertia })
}

/// The file being read, for errors.
struct Source<'a> {
    file: &'a str,
}

impl Source<'_> {
    fn xml(&self, message: String) -> RobotError {
        RobotError::Xml { file: self.file.to_string(), message }
    }

    fn urdf(&self, line: u32, element: &'static str, name: &str, message: String) -> RobotError {
        RobotError::Urdf {
            file: self.file.to_string(),
            line,
            element,
            name: name.to_string(),
            message,
        }
    }

    fn not_serial(&self, message: String) -> RobotError {
        RobotError::NotSerialChain { file: self.file.to_string(), message }
    }
}
