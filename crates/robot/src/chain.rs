//! The arm model: joints, links, and the validated [`Chain`] — a kinematic tree of bodies in
//! depth-first order (each joint's parent body comes before it, Featherstone's λ(i) < i), of
//! which a serial chain (λ(i) = i − 1) is the common case; plus named fixed frames.

use nalgebra::{Isometry3, Matrix3, SymmetricEigen, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{InertiaError, Result, RobotError};
use crate::spatial::{RigidInertia, Xform};

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis without position limits.
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

impl JointKind {
    /// `true` for revolute and continuous joints.
    pub fn is_rotational(self) -> bool {
        !matches!(self, JointKind::Prismatic)
    }
}

/// Joint limits. Units: rad or m, N·m or N, rad/s or m/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// Lowest position.
    pub lower: f64,
    /// Highest position.
    pub upper: f64,
    /// Largest absolute torque (force); `f64::INFINITY` for none.
    pub effort: f64,
    /// Largest absolute velocity; `f64::INFINITY` for none.
    pub velocity: f64,
}

/// Stribeck extension of Coulomb friction: near zero velocity the friction rises to
/// `static_friction`, falling to the Coulomb level over `velocity`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stribeck {
    /// Breakaway (static) friction, N·m; at least the Coulomb level.
    pub static_friction: f64,
    /// Stribeck velocity, rad/s (> 0).
    pub velocity: f64,
}

/// Joint friction, on the joint (link) side: `τ_f = b q̇ + F(q̇) sgn(q̇)`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Friction {
    /// Viscous coefficient b, N·m·s/rad.
    pub viscous: f64,
    /// Coulomb level Fc, N·m.
    pub coulomb: f64,
    /// Optional Stribeck effect.
    pub stribeck: Option<Stribeck>,
}

impl Friction {
    /// `true` when the joint has no friction at all.
    pub fn is_zero(&self) -> bool {
        self.viscous == 0.0 && self.coulomb == 0.0 && self.stribeck.is_none()
    }
}

/// Joint elasticity between motor and link (Spong's model). All on the link side of the gear.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Flexibility {
    /// Motor inertia reflected through the gear, kg·m² (> 0).
    pub motor_inertia: f64,
    /// Joint stiffness, N·m/rad (> 0).
    pub stiffness: f64,
    /// Joint damping, N·m·s/rad (≥ 0).
    pub damping: f64,
}

/// One joint: the transform from the parent link's frame, the axis, and its drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Name (unique within the chain).
    pub name: String,
    /// Kind of motion.
    pub kind: JointKind,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Pose of the joint frame in the parent link's frame (at q = 0 the child link frame).
    pub origin: Isometry3<f64>,
    /// Limits; required for revolute and prismatic joints.
    pub limits: Option<Limits>,
    /// Friction.
    pub friction: Friction,
    /// Optional elasticity between motor and link.
    pub flexibility: Option<Flexibility>,
    /// Gear ratio motor : joint (1 for direct drive).
    pub gear_ratio: f64,
    /// Rotor inertia on the motor side, kg·m²; the plant adds `gear_ratio² · rotor_inertia`
    /// to the joint (the "armature").
    pub rotor_inertia: f64,
}

impl Joint {
    /// A revolute joint about `axis` at `origin`, with limits and no friction.
    pub fn revolute(
        name: &str,
        origin: Isometry3<f64>,
        axis: Vector3<f64>,
        limits: Limits,
    ) -> Self {
        Joint {
            name: name.to_string(),
            kind: JointKind::Revolute,
            axis,
            origin,
            limits: Some(limits),
            friction: Friction::default(),
            flexibility: None,
            gear_ratio: 1.0,
            rotor_inertia: 0.0,
        }
    }

    /// The reflected rotor inertia `gear_ratio² · rotor_inertia`.
    pub fn armature(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.rotor_inertia
    }
}

/// One link: mass, centre of mass and inertia in the link frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// Name (unique within the chain).
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in link-frame axes, kg·m².
    pub inertia: Matrix3<f64>,
}

impl Link {
    /// A slender rod of length `length` along the link's x axis from the origin, with a
    /// small radius so that its inertia is positive definite.
    pub fn rod(name: &str, mass: f64, length: f64, radius: f64) -> Self {
        let ixx = 0.5 * mass * radius * radius;
        let iyy = mass * (3.0 * radius * radius + length * length) / 12.0;
        Link {
            name: name.to_string(),
            mass,
            com: Vector3::new(length / 2.0, 0.0, 0.0),
            inertia: Matrix3::from_diagonal(&Vector3::new(ixx, iyy, iyy)),
        }
    }

    /// The 10 standard inertial parameters about the link origin:
    /// `[m, m cx, m cy, m cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]`.
    pub fn standard_parameters(&self) -> [f64; 10] {
        let ri = RigidInertia::from_com(self.mass, &self.com, &self.inertia);
        let i = ri.inertia;
        [
            ri.mass,
            ri.h.x,
            ri.h.y,
            ri.h.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 1)],
            i[(1, 2)],
            i[(2, 2)],
        ]
    }
}

/// A validated serial chain with a runtime number of joints.
///
/// Link `i` is moved by joint `i`; joint 0's parent is the fixed base. Build one with
/// [`Chain::new`], from URDF ([`crate::load_urdf`]) or from [`crate::models`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ChainSpec", into = "ChainSpec")]
pub struct Chain {
    name: String,
    base: String,
    joints: Vec<Joint>,
    links: Vec<Link>,
    /// Featherstone's λ(i): the body joint i hangs from (`None`: the base), always `< i`.
    parents: Vec<Option<usize>>,
    /// Whether λ(i) = i − 1 for every joint.
    serial: bool,
    /// The body the tool frame is attached to.
    tool_link: usize,
    tool: Isometry3<f64>,
    /// Named fixed frames: links lumped into a moving body (or the base), a TCP.
    frames: Vec<Frame>,
    origins: Vec<Xform>,
    inertias: Vec<RigidInertia>,
    axes: Vec<AxisKind>,
    /// The inverse dynamics specialised at load time (serial chains of rotational joints).
    fast: Option<crate::fast::RneaPlan>,
    /// Whether the links' inertias were taken as given, physical or not ([`Chain::tree_as_is`]).
    inertia_as_is: bool,
}

/// A named frame fixed to a body of the tree (or to the base): a link that a fixed joint
/// lumped into its parent body, or a tool centre point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Its name (the URDF link's name).
    pub name: String,
    /// The body it is fixed to (`None`: the base).
    pub link: Option<usize>,
    /// Its pose in that body's frame.
    pub pose: Isometry3<f64>,
}

/// Joint axes along a coordinate axis get a cheaper rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum AxisKind {
    X,
    Y,
    Z,
    General,
}

impl AxisKind {
    /// The kind of a joint axis (exactly a unit axis, or general).
    fn of(axis: &Vector3<f64>) -> Self {
        if *axis == Vector3::x() {
            AxisKind::X
        } else if *axis == Vector3::y() {
            AxisKind::Y
        } else if *axis == Vector3::z() {
            AxisKind::Z
        } else {
            AxisKind::General
        }
    }
}

/// The serialised form of a [`Chain`].
#[derive(Debug, Clone, Serialize, Deserialize)]
struct ChainSpec {
    name: String,
    base: String,
    joints: Vec<Joint>,
    links: Vec<Link>,
    tool: Isometry3<f64>,
    /// λ(i) per joint; absent for a serial chain (files written before trees read as chains).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    parents: Option<Vec<Option<usize>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tool_link: Option<usize>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    frames: Vec<Frame>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    inertia_as_is: bool,
}

impl TryFrom<ChainSpec> for Chain {
    type Error = RobotError;
    fn try_from(s: ChainSpec) -> Result<Chain> {
        let n = s.joints.len();
        let parents = s.parents.unwrap_or_else(|| serial_parents(n));
        let c =
            Chain::tree_checked(&s.name, &s.base, s.joints, s.links, parents, !s.inertia_as_is)?;
        let tool_link = s.tool_link.unwrap_or(n.saturating_sub(1));
        c.with_frames(s.frames)?.with_tool_at(tool_link, s.tool)
    }
}

impl From<Chain> for ChainSpec {
    fn from(c: Chain) -> ChainSpec {
        let last = c.dof().saturating_sub(1);
        ChainSpec {
            parents: (!c.serial).then(|| c.parents.clone()),
            tool_link: (c.tool_link != last).then_some(c.tool_link),
            frames: c.frames,
            inertia_as_is: c.inertia_as_is,
            name: c.name,
            base: c.base,
            joints: c.joints,
            links: c.links,
            tool: c.tool,
        }
    }
}

/// λ(i) = i − 1: a serial chain of `n` joints.
fn serial_parents(n: usize) -> Vec<Option<usize>> {
    (0..n).map(|i| i.checked_sub(1)).collect()
}

fn invalid(element: &'static str, name: &str, message: impl Into<String>) -> RobotError {
    RobotError::InvalidModel { element, name: name.to_string(), message: message.into() }
}

/// Checks an inertia tensor about the centre of mass: finite, symmetric, positive definite,
/// principal moments obeying the triangle inequality.
pub(crate) fn check_inertia(i: &Matrix3<f64>) -> std::result::Result<(), InertiaError> {
    if i.iter().any(|v| !v.is_finite()) {
        return Err(InertiaError::NonFinite);
    }
    if (i - i.transpose()).norm() > 1e-12 * (1.0 + i.norm()) {
        return Err(InertiaError::NotSymmetric);
    }
    let eig = SymmetricEigen::new(*i).eigenvalues;
    let mut e = [eig[0], eig[1], eig[2]];
    e.sort_by(|a, b| a.total_cmp(b));
    if e[0] <= 0.0 {
        return Err(InertiaError::NotPositiveDefinite(e));
    }
    if e[0] + e[1] < e[2] * (1.0 - 1e-9) {
        return Err(InertiaError::Triangle(e));
    }
    Ok(())
}

/// The counts of a tree's parts and its parents' order.
fn check_shape(
    name: &str,
    joints: &[Joint],
    links: &[Link],
    parents: &[Option<usize>],
) -> Result<()> {
    if parents.len() != joints.len() {
        return Err(invalid(
            "chain",
            name,
            format!("{} parents for {} joints", parents.len(), joints.len()),
        ));
    }
    if let Some(i) = parents.iter().enumerate().position(|(i, p)| p.is_some_and(|p| p >= i)) {
        return Err(invalid(
            "joint",
            &joints[i].name,
            "its parent body must come before it (depth-first order)",
        ));
    }
    if joints.is_empty() {
        return Err(invalid("chain", name, "has no movable joint"));
    }
    if joints.len() != links.len() {
        return Err(invalid(
            "chain",
            name,
            format!("{} joints but {} links: joint i must move link i", joints.len(), links.len()),
        ));
    }
    Ok(())
}

/// Checks a joint (and normalises its axis): a finite non-zero axis and origin, limits where
/// the kind needs them, non-negative friction, positive flexibility and gear parameters.
fn check_joint(j: &mut Joint) -> Result<()> {
    let n = j.axis.norm();
    if !n.is_finite() || n < 1e-12 {
        return Err(invalid("joint", &j.name, "axis is zero or not finite"));
    }
    j.axis /= n;
    let o = &j.origin;
    if o.translation.vector.iter().chain(o.rotation.coords.iter()).any(|v| !v.is_finite()) {
        return Err(invalid("joint", &j.name, "origin is not finite"));
    }
    match (j.kind, &j.limits) {
        (JointKind::Revolute | JointKind::Prismatic, None) => {
            return Err(invalid("joint", &j.name, "a revolute or prismatic joint needs limits"))
        }
        (_, Some(l)) => {
            if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper {
                return Err(invalid(
                    "joint",
                    &j.name,
                    format!("limits lower {} > upper {}", l.lower, l.upper),
                ));
            }
            if !(l.effort > 0.0) || !(l.velocity > 0.0) {
                return Err(invalid(
                    "joint",
                    &j.name,
                    "limit effort and velocity must be positive (use infinity for none)",
                ));
            }
        }
        _ => {}
    }
    let f = &j.friction;
    if !(f.viscous >= 0.0 && f.viscous.is_finite() && f.coulomb >= 0.0 && f.coulomb.is_finite()) {
        return Err(invalid(
            "joint",
            &j.name,
            "friction coefficients must be finite and non-negative",
        ));
    }
    if let Some(s) = f.stribeck {
        if !(s.static_friction >= f.coulomb
            && s.static_friction.is_finite()
            && s.velocity > 0.0
            && s.velocity.is_finite())
        {
            return Err(invalid(
                "joint",
                &j.name,
                "Stribeck: static friction must be ≥ Coulomb and the velocity positive",
            ));
        }
    }
    if let Some(fl) = j.flexibility {
        if !(fl.motor_inertia > 0.0
            && fl.motor_inertia.is_finite()
            && fl.stiffness > 0.0
            && fl.stiffness.is_finite()
            && fl.damping >= 0.0
            && fl.damping.is_finite())
        {
            return Err(invalid(
                "joint",
                &j.name,
                "flexibility needs motor inertia > 0, stiffness > 0, damping ≥ 0",
            ));
        }
    }
    if !(j.gear_ratio > 0.0 && j.gear_ratio.is_finite()) {
        return Err(invalid("joint", &j.name, "gear ratio must be positive"));
    }
    if !(j.rotor_inertia >= 0.0 && j.rotor_inertia.is_finite()) {
        return Err(invalid("joint", &j.name, "rotor inertia must be non-negative"));
    }
    Ok(())
}

/// Checks a link: a positive mass, a finite centre of mass, a real body's inertia (with
/// `physical` false, only a finite one).
fn check_link(l: &Link, physical: bool) -> Result<()> {
    if !(l.mass > 0.0 && l.mass.is_finite()) {
        return Err(invalid("link", &l.name, format!("mass must be positive, got {}", l.mass)));
    }
    if l.com.iter().any(|v| !v.is_finite()) {
        return Err(invalid("link", &l.name, "centre of mass is not finite"));
    }
    if physical {
        check_inertia(&l.inertia).map_err(|e| invalid("link", &l.name, e.to_string()))?;
    } else if l.inertia.iter().any(|v| !v.is_finite()) {
        return Err(invalid("link", &l.name, InertiaError::NonFinite.to_string()));
    }
    Ok(())
}

impl Chain {
    /// Builds and validates a chain: `joints[i]` moves `links[i]`.
    ///
    /// # Errors
    /// [`RobotError::InvalidModel`] naming the joint or link for: mismatched counts, a zero or
    /// non-finite axis, a revolute or prismatic joint without limits, `lower > upper`, negative
    /// friction, non-positive flexibility or gear parameters, a non-positive mass, an inertia
    /// that is not positive definite or breaks the triangle inequality, duplicate names.
    pub fn new(name: &str, base: &str, joints: Vec<Joint>, links: Vec<Link>) -> Result<Chain> {
        let n = joints.len();
        Chain::tree(name, base, joints, links, serial_parents(n))
    }

    /// Builds and validates a kinematic tree: `joints[i]` moves `links[i]` and hangs from body
    /// `parents[i]` (`None`: the base), with `parents[i] < i` (depth-first order, as URDF
    /// loaders and Pinocchio number joints).
    ///
    /// # Errors
    /// As [`Chain::new`], and a parent that does not come before its joint.
    pub fn tree(
        name: &str,
        base: &str,
        joints: Vec<Joint>,
        links: Vec<Link>,
        parents: Vec<Option<usize>>,
    ) -> Result<Chain> {
        Chain::tree_checked(name, base, joints, links, parents, true)
    }

    /// [`Chain::tree`] taking the links' inertias as they are — positive definite or not, the
    /// triangle inequality kept or not — as Pinocchio takes a description file's (`--inertia
    /// as-is`); masses, centres of mass and finiteness are still checked. The dynamics are then
    /// those of the numbers given, not of a physical body: an articulated inertia may be
    /// singular.
    ///
    /// # Errors
    /// As [`Chain::tree`], less the inertia's physical checks.
    pub fn tree_as_is(
        name: &str,
        base: &str,
        joints: Vec<Joint>,
        links: Vec<Link>,
        parents: Vec<Option<usize>>,
    ) -> Result<Chain> {
        Chain::tree_checked(name, base, joints, links, parents, false)
    }

    /// Whether the links' inertias were taken as given ([`Chain::tree_as_is`]).
    pub fn inertia_as_is(&self) -> bool {
        self.inertia_as_is
    }

    fn tree_checked(
        name: &str,
        base: &str,
        mut joints: Vec<Joint>,
        links: Vec<Link>,
        parents: Vec<Option<usize>>,
        physical: bool,
    ) -> Result<Chain> {
        check_shape(name, &joints, &links, &parents)?;
        let mut names = std::collections::HashSet::new();
        for j in &mut joints {
            if !names.insert(("j", j.name.clone())) {
                return Err(invalid("joint", &j.name, "name used twice"));
            }
            check_joint(j)?;
        }
        for l in &links {
            if !names.insert(("l", l.name.clone())) {
                return Err(invalid("link", &l.name, "name used twice"));
            }
            check_link(l, physical)?;
        }
        let origins = joints
            .iter()
            .map(|j| Xform {
                rot: *j.origin.rotation.to_rotation_matrix().matrix(),
                pos: j.origin.translation.vector,
            })
            .collect();
        let inertias =
            links.iter().map(|l| RigidInertia::from_com(l.mass, &l.com, &l.inertia)).collect();
        let axes = joints.iter().map(|j| AxisKind::of(&j.axis)).collect();
        let serial = parents == serial_parents(joints.len());
        let mut chain = Chain {
            name: name.to_string(),
            base: base.to_string(),
            tool_link: joints.len() - 1,
            joints,
            links,
            parents,
            serial,
            tool: Isometry3::identity(),
            frames: Vec::new(),
            origins,
            inertias,
            axes,
            fast: None,
            inertia_as_is: !physical,
        };
        chain.fast = chain.compile_plan();
        Ok(chain)
    }

    /// The specialised kernels' plan of this chain, if it has one.
    fn compile_plan(&self) -> Option<crate::fast::RneaPlan> {
        let data: Vec<crate::fast::JointData<'_>> = self
            .joints
            .iter()
            .zip(&self.origins)
            .zip(&self.inertias)
            .zip(&self.parents)
            .map(|(((j, origin), inertia), &parent)| crate::fast::JointData {
                rotational: j.kind.is_rotational(),
                axis: j.axis,
                origin,
                inertia,
                parent,
            })
            .collect();
        crate::fast::RneaPlan::compile(&data)
    }

    /// Sets the tool frame: a pose in body `link`'s frame.
    ///
    /// # Errors
    /// A link index out of range, or a non-finite pose.
    pub fn with_tool_at(mut self, link: usize, tool: Isometry3<f64>) -> Result<Chain> {
        if link >= self.dof() {
            return Err(RobotError::Dimension {
                what: "tool link",
                expected: self.dof(),
                got: link,
            });
        }
        self.tool_link = link;
        self.with_tool(tool)
    }

    /// Adds named fixed frames.
    ///
    /// # Errors
    /// A frame on a body that does not exist, a non-finite pose, or a name used twice.
    pub fn with_frames(mut self, frames: Vec<Frame>) -> Result<Chain> {
        for f in &frames {
            if f.link.is_some_and(|l| l >= self.dof()) {
                return Err(invalid("frame", &f.name, "is fixed to a body that does not exist"));
            }
            let p = &f.pose;
            if p.translation.vector.iter().chain(p.rotation.coords.iter()).any(|v| !v.is_finite()) {
                return Err(invalid("frame", &f.name, "pose is not finite"));
            }
            if self.frames.iter().any(|g| g.name == f.name) {
                return Err(invalid("frame", &f.name, "name used twice"));
            }
            self.frames.push(f.clone());
        }
        Ok(self)
    }

    /// The body joint `i` hangs from (`None`: the base): Featherstone's λ(i).
    #[inline]
    pub fn parent(&self, i: usize) -> Option<usize> {
        self.parents[i]
    }

    /// λ(i) for every joint.
    pub fn parents(&self) -> &[Option<usize>] {
        &self.parents
    }

    /// Whether the model is a serial chain (λ(i) = i − 1).
    pub fn is_serial(&self) -> bool {
        self.serial
    }

    /// The body the tool frame is attached to.
    pub fn tool_link(&self) -> usize {
        self.tool_link
    }

    /// The named fixed frames.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Where a named frame is: a moving link (its own frame) or a fixed frame, as (body,
    /// pose in that body; body `None` is the base).
    pub fn frame(&self, name: &str) -> Option<(Option<usize>, Isometry3<f64>)> {
        if let Some(i) = self.links.iter().position(|l| l.name == name) {
            return Some((Some(i), Isometry3::identity()));
        }
        if name == self.base {
            return Some((None, Isometry3::identity()));
        }
        self.frames.iter().find(|f| f.name == name).map(|f| (f.link, f.pose))
    }

    /// An error unless the model is a serial chain (`what` needs one).
    ///
    /// # Errors
    /// [`RobotError::NotSerialChain`] naming `what`.
    pub fn require_serial(&self, what: &str) -> Result<()> {
        if self.serial {
            Ok(())
        } else {
            Err(RobotError::NotSerialChain {
                file: self.name.clone(),
                message: format!("{what} needs a serial chain; load the URDF with a tip link"),
            })
        }
    }

    /// Sets the tool frame: a pose in the last link's frame (the end effector).
    pub fn with_tool(mut self, tool: Isometry3<f64>) -> Result<Chain> {
        if tool.translation.vector.iter().chain(tool.rotation.coords.iter()).any(|v| !v.is_finite())
        {
            return Err(invalid("chain", &self.name, "tool frame is not finite"));
        }
        self.tool = tool;
        Ok(self)
    }

    /// Number of joints (degrees of freedom).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The chain's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The fixed base link's name.
    pub fn base_name(&self) -> &str {
        &self.base
    }

    /// The joints, base to tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The links, base to tip (`links()[i]` is moved by `joints()[i]`).
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// The tool frame in the last link's frame.
    pub fn tool(&self) -> &Isometry3<f64> {
        &self.tool
    }

    /// Replaces link `i` (a payload change, say), re-validating it.
    pub fn set_link(&mut self, i: usize, link: Link) -> Result<()> {
        if i >= self.links.len() {
            return Err(RobotError::Dimension {
                what: "link index",
                expected: self.links.len(),
                got: i,
            });
        }
        let mut links = self.links.clone();
        links[i] = link;
        *self = self.rebuilt(self.joints.clone(), links)?;
        Ok(())
    }

    /// Replaces joint `i` (its drive data: friction, gear, rotor inertia, flexibility),
    /// re-validating it; its place in the tree stays.
    pub fn set_joint(&mut self, i: usize, joint: Joint) -> Result<()> {
        if i >= self.joints.len() {
            return Err(RobotError::Dimension {
                what: "joint index",
                expected: self.joints.len(),
                got: i,
            });
        }
        let mut joints = self.joints.clone();
        joints[i] = joint;
        *self = self.rebuilt(joints, self.links.clone())?;
        Ok(())
    }

    /// This chain's tree, frames and tool with other joints and links, validated anew.
    fn rebuilt(&self, joints: Vec<Joint>, links: Vec<Link>) -> Result<Chain> {
        Chain::tree(&self.name, &self.base, joints, links, self.parents.clone())?
            .with_frames(self.frames.clone())?
            .with_tool_at(self.tool_link, self.tool)
    }

    /// All joints' standard inertial parameters, 10 per link (see [`Link::standard_parameters`]).
    pub fn standard_parameters(&self) -> Vec<f64> {
        self.links.iter().flat_map(|l| l.standard_parameters()).collect()
    }

    /// Names of the standard parameters, `link.m`, `link.mx`, … `link.Izz`.
    pub fn standard_parameter_names(&self) -> Vec<String> {
        const P: [&str; 10] = ["m", "mx", "my", "mz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz"];
        self.links.iter().flat_map(|l| P.iter().map(move |p| format!("{}.{p}", l.name))).collect()
    }

    /// Lower and upper position limits of each joint (±∞ for continuous joints without limits).
    pub fn position_limits(&self) -> Vec<(f64, f64)> {
        self.joints
            .iter()
            .map(|j| {
                j.limits.map(|l| (l.lower, l.upper)).unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
            })
            .collect()
    }

    /// Torque limit of each joint (∞ when none).
    pub fn effort_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.limits.map(|l| l.effort).unwrap_or(f64::INFINITY)).collect()
    }

    /// Checks that a slice has this chain's DOF.
    pub(crate) fn check_len(&self, what: &'static str, v: &[f64]) -> Result<()> {
        if v.len() != self.dof() {
            return Err(RobotError::Dimension { what, expected: self.dof(), got: v.len() });
        }
        Ok(())
    }

    /// This chain with its RNEA, CRBA and ABA run by `code`, straight-line code generated for
    /// it by [`crate::codegen::generate`] and compiled into the program: the same numbers (but
    /// for the sign of an exact zero), sooner. Every built-in arm, and any chain with its
    /// constants, has its own already.
    ///
    /// # Errors
    /// [`RobotError::InvalidModel`] unless `code` was generated from this chain's constants
    /// (to the bit) — a chain edited or loaded differently since needs its code generated
    /// again.
    pub fn with_generated(mut self, code: &'static crate::codegen::Generated) -> Result<Chain> {
        if self.fast.as_mut().is_some_and(|plan| plan.attach(code)) {
            return Ok(self);
        }
        Err(RobotError::InvalidModel {
            element: "chain",
            name: self.name.clone(),
            message: format!(
                "the generated dynamics of '{}' were not generated from this chain \
                     (generate them again for it)",
                code.name
            ),
        })
    }

    /// This chain on the kernels specialised at load time, without generated code (what a
    /// chain of its own runs until code is generated for it; for comparisons).
    pub fn without_generated(mut self) -> Chain {
        if let Some(plan) = self.fast.as_mut() {
            plan.detach();
        }
        self
    }

    /// The generated dynamics this chain runs ([`Chain::with_generated`]), if any.
    pub fn generated(&self) -> Option<&'static crate::codegen::Generated> {
        self.fast.as_ref().and_then(|p| p.generated())
    }

    /// Whether the kernels specialised at load time (or code generated for this chain) serve
    /// its RNEA, CRBA and ABA — every chain and tree whose subtrees are runs of the joint
    /// order, as depth-first order gives; the general algorithms serve the others.
    pub fn is_specialised(&self) -> bool {
        self.fast.is_some()
    }

    /// The specialised inverse dynamics, when the chain has one.
    pub(crate) fn fast(&self) -> Option<&crate::fast::RneaPlan> {
        self.fast.as_ref()
    }

    pub(crate) fn rigid_inertia(&self, i: usize) -> &RigidInertia {
        &self.inertias[i]
    }

    /// The transform from the parent link to link `i` at position `q`.
    #[inline]
    pub(crate) fn joint_xform(&self, i: usize, q: f64) -> Xform {
        let j = &self.joints[i];
        let o = &self.origins[i];
        match j.kind {
            JointKind::Revolute | JointKind::Continuous => {
                let (s, c) = q.sin_cos();
                let (c0, c1, c2) = (o.rot.column(0), o.rot.column(1), o.rot.column(2));
                let rot = match self.axes[i] {
                    AxisKind::X => {
                        Matrix3::from_columns(&[c0.into(), c1 * c + c2 * s, c2 * c - c1 * s])
                    }
                    AxisKind::Y => {
                        Matrix3::from_columns(&[c0 * c - c2 * s, c1.into(), c0 * s + c2 * c])
                    }
                    AxisKind::Z => {
                        Matrix3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, c2.into()])
                    }
                    AxisKind::General => o.rot * axis_rotation(&j.axis, q),
                };
                Xform { rot, pos: o.pos }
            }
            JointKind::Prismatic => Xform { rot: o.rot, pos: o.pos + o.rot * (j.axis * q) },
        }
    }
}

/// Rotation matrix about a unit axis (Rodrigues).
#[inline]
pub(crate) fn axis_rotation(a: &Vector3<f64>, q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    {
        let t = 1.0 - c;
        let (x, y, z) = (a.x, a.y, a.z);
        Matrix3::new(
            t * x * x + c,
            t * x * y - s * z,
            t * x * z + s * y,
            t * x * y + s * z,
            t * y * y + c,
            t * y * z - s * x,
            t * x * z - s * y,
            t * y * z + s * x,
            t * z * z + c,
        )
    }
}

/// An isometry from a translation and roll-pitch-yaw angles (URDF's convention:
/// `R = Rz(yaw) Ry(pitch) Rx(roll)`).
pub fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}
