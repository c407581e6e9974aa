//! URDF loading (with `urdf-rs`) and export.
//!
//! The loader follows the kinematic tree from its root to a tip, merging links attached by
//! fixed joints into their parent body, and reports what it cannot use with the file, line and
//! joint or link name. Drive data that URDF has no element for (gear ratio, rotor inertia,
//! joint elasticity, Stribeck friction) travels in `<neuromotor joint="…" …/>` elements under
//! `<robot>`, which other URDF tools ignore.

mod build;
mod export;
mod scan;
mod tree;

use std::path::Path;

pub use export::to_urdf;

use crate::chain::Chain;
use crate::error::{Result, RobotError};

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

/// Parses URDF text; `file` names it in errors.
///
/// Four stages: an XML pass reads what `urdf-rs` does not keep (source lines, joint types,
/// the `<neuromotor>` drive data) and refuses unsupported elements; `urdf-rs` reads the rest;
/// the tree's root and the path of joints to the tip are found; the path becomes joints and
/// links, fixed children lumped into their parent body.
pub fn parse_urdf(text: &str, file: &str, opt: &UrdfOptions) -> Result<Chain> {
    let src = Source { file };
    let scan = scan::scan(text, &src)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| src.xml(e.to_string()))?;
    let tree = tree::Tree::new(&robot, &scan, &src)?;
    let path = tree.path(opt.tip.as_deref(), &src)?;
    build::chain(&robot, &scan, &tree, &path, &src)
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
