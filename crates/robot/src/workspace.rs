//! The scratch memory of the dynamics and kinematics algorithms of one chain, sized once, and
//! the two passes they share: the joints' motion subspaces and the links' world poses.

use nalgebra::Vector3;

use crate::chain::Chain;
use crate::spatial::{ArtInertia, Force, Motion, RigidInertia, Xform};

/// Scratch memory for the dynamics algorithms of one chain, sized once.
///
/// Every function here takes a `&mut Workspace` and writes into caller-owned outputs: after
/// [`Workspace::new`] nothing allocates.
#[derive(Debug, Clone)]
pub struct Workspace {
    pub(crate) dof: usize,
    pub(crate) xf: Vec<Xform>,
    pub(crate) vel: Vec<Motion>,
    pub(crate) acc: Vec<Motion>,
    pub(crate) force: Vec<Force>,
    pub(crate) composite: Vec<RigidInertia>,
    pub(crate) world: Vec<Xform>,
    pub(crate) art: Vec<ArtInertia>,
    pub(crate) bias: Vec<Force>,
    pub(crate) u_vec: Vec<Force>,
    pub(crate) d: Vec<f64>,
    pub(crate) u: Vec<f64>,
    pub(crate) c: Vec<Motion>,
    /// Scratch of the specialised RNEA ([`crate::fast`]).
    pub(crate) fast: Vec<f64>,
    /// Scratch of the specialised ABA.
    pub(crate) fast_aba: Vec<crate::fast::AbaState>,
    /// Scratch of the batched specialised RNEA (four states per lane group).
    pub(crate) fast4: Vec<crate::lanes::F4>,
    /// Scratch of the specialised CRBA.
    pub(crate) fast_crba: crate::fast::CrbaScratch,
}

impl Workspace {
    /// Scratch memory for `chain`.
    pub fn new(chain: &Chain) -> Self {
        let n = chain.dof();
        Workspace {
            dof: n,
            xf: vec![Xform::default(); n],
            vel: vec![Motion::ZERO; n],
            acc: vec![Motion::ZERO; n],
            force: vec![Force::ZERO; n],
            composite: vec![RigidInertia::ZERO; n],
            world: vec![Xform::default(); n],
            art: vec![ArtInertia::from_rigid(&RigidInertia::ZERO); n],
            bias: vec![Force::ZERO; n],
            u_vec: vec![Force::ZERO; n],
            d: vec![0.0; n],
            u: vec![0.0; n],
            c: vec![Motion::ZERO; n],
            fast: vec![0.0; chain.fast().map_or(0, |p| p.scratch_len())],
            fast_aba: vec![Default::default(); if chain.fast().is_some() { n } else { 0 }],
            fast4: vec![Default::default(); chain.fast().map_or(0, |p| p.batch_scratch_len())],
            fast_crba: crate::fast::CrbaScratch::new(if chain.fast().is_some() { n } else { 0 }),
        }
    }

    /// The DOF this workspace was sized for.
    pub fn dof(&self) -> usize {
        self.dof
    }
}

/// The joint's motion subspace `S` (unit axis, angular for rotational joints).
#[inline]
pub(crate) fn joint_motion(chain: &Chain, i: usize) -> Motion {
    let j = &chain.joints()[i];
    if j.kind.is_rotational() {
        Motion { ang: j.axis, lin: Vector3::zeros() }
    } else {
        Motion { ang: Vector3::zeros(), lin: j.axis }
    }
}

/// Fills `ws.world[i]` with the world pose of link `i`.
pub(crate) fn update_world(chain: &Chain, ws: &mut Workspace, q: &[f64]) {
    for i in 0..chain.dof() {
        let x = chain.joint_xform(i, q[i]);
        ws.world[i] = match chain.parent(i) {
            Some(p) => ws.world[p].then(&x),
            None => x,
        };
    }
}
