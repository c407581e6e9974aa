//! A hierarchy of local linear maps (Martinez & Schulten, Sayers §4.1): an outer map over one
//! input, every neuron of which carries its own inner map over a second input. The lookup is
//! two-step — the outer winner `s` for the first input, then the winner `t` of `s`'s inner map
//! for the second — and each level gives its own output (in the reaching task: the arm's
//! positioning posture from the outer level, the wrist posture from the inner one).
//!
//! Generic: any outer and inner lattices and sizes. Learning is each level's own rule
//! ([`LocalLinearMap::adapt`], [`LocalLinearMap::learn`]); [`Hierarchy::spread`] gives the
//! outer neighbourhood so that the inner maps of the outer winner's neighbours can learn too
//! (weighted by the outer neighbourhood), which lets sparse inner maps share what they see.

use serde::{Deserialize, Serialize};

use crate::error::InvalidMap;
use crate::llm::{Blend, LocalLinearMap};
use crate::schedule::Neighbourhood;

/// An outer local linear map with one inner local linear map per outer neuron.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hierarchy {
    outer: LocalLinearMap,
    inner: Vec<LocalLinearMap>,
}

impl Hierarchy {
    /// A hierarchy whose every outer neuron starts with a copy of `inner`.
    pub fn new(outer: LocalLinearMap, inner: LocalLinearMap) -> Self {
        let inner = vec![inner; outer.len()];
        Hierarchy { outer, inner }
    }

    /// A hierarchy from an outer map and one inner map per outer neuron.
    ///
    /// # Errors
    /// The counts differ, or the inner maps differ in input or output size.
    pub fn from_parts(
        outer: LocalLinearMap,
        inner: Vec<LocalLinearMap>,
    ) -> Result<Self, InvalidMap> {
        let h = Hierarchy { outer, inner };
        h.validate()?;
        Ok(h)
    }

    /// The outer map.
    pub fn outer(&self) -> &LocalLinearMap {
        &self.outer
    }

    /// The outer map, mutable.
    pub fn outer_mut(&mut self) -> &mut LocalLinearMap {
        &mut self.outer
    }

    /// Outer neuron `s`'s inner map.
    pub fn inner(&self, s: usize) -> &LocalLinearMap {
        &self.inner[s]
    }

    /// Outer neuron `s`'s inner map, mutable.
    pub fn inner_mut(&mut self, s: usize) -> &mut LocalLinearMap {
        &mut self.inner[s]
    }

    /// Every inner map, in outer-neuron order.
    pub fn inners(&self) -> &[LocalLinearMap] {
        &self.inner
    }

    /// Total neurons on both levels.
    pub fn neurons(&self) -> usize {
        self.outer.len() + self.inner.iter().map(LocalLinearMap::len).sum::<usize>()
    }

    /// The two-step lookup: the outer winner for `u_outer`, then its inner map's winner for
    /// `u_inner`.
    pub fn lookup(&self, u_outer: &[f64], u_inner: &[f64]) -> (usize, usize) {
        let s = self.outer.winner(u_outer);
        (s, self.inner[s].winner(u_inner))
    }

    /// Both levels' outputs (each by `blend`); returns `(s, t)`.
    pub fn output(
        &self,
        u_outer: &[f64],
        u_inner: &[f64],
        blend: Blend,
        out_outer: &mut [f64],
        out_inner: &mut [f64],
    ) -> (usize, usize) {
        let s = self.outer.output(u_outer, blend, out_outer);
        let t = self.inner[s].output(u_inner, blend, out_inner);
        (s, t)
    }

    /// Calls `f(r, h)` for every outer neuron `r` with neighbourhood weight `h > 0` around `s`.
    pub fn spread(&self, s: usize, nb: &Neighbourhood, size: f64, mut f: impl FnMut(usize, f64)) {
        nb.each_weight(self.outer.lattice(), s, size, |r, _, h| {
            if h > 0.0 {
                f(r, h);
            }
        });
    }

    /// Re-checks what deserialisation cannot (both levels, counts and sizes).
    ///
    /// # Errors
    /// The message names the part.
    pub fn validate(&self) -> Result<(), InvalidMap> {
        self.outer.validate().map_err(|e| e.within("outer"))?;
        if self.inner.len() != self.outer.len() {
            return Err(InvalidMap::new(
                "inner",
                format!("{} maps for {} outer neurons", self.inner.len(), self.outer.len()),
            ));
        }
        let (d, m) = (self.inner[0].inputs(), self.inner[0].outputs());
        for (s, map) in self.inner.iter().enumerate() {
            let part = format!("inner[{s}]");
            map.validate().map_err(|e| e.within(&part))?;
            if map.inputs() != d || map.outputs() != m {
                return Err(InvalidMap::new(part, "sizes differ from inner[0]"));
            }
        }
        Ok(())
    }
}
