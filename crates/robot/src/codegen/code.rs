//! What generated code is to the chain that runs it: the functions' types and their bounds
//! (no dependency on the rest of the crate, so that the chain, its plan and the generated
//! modules can all name it).

/// The most joints [`crate::codegen::generate`] writes code for (the calls keep the sines and
/// cosines on the stack).
pub const MAX_DOF: usize = 32;

/// A generated RNEA: `(sc, q̇, q̈, gravity, τ)`.
pub type RneaFn = fn(&[f64], &[f64], &[f64], &[f64], &mut [f64]);

/// A generated RNEA of four states side by side, one per lane: `(sc, q̇, q̈, gravity, τ)`,
/// each lane the numbers [`RneaFn`] gives for its state.
pub type Rnea4Fn = fn(&[[f64; 4]], &[[f64; 4]], &[[f64; 4]], &[f64], &mut [[f64; 4]]);

/// A generated ABA: `(sc, q̇, τ, gravity, armature, q̈)`.
pub type AbaFn = fn(&[f64], &[f64], &[f64], &[f64], &[f64], &mut [f64]);

/// Dynamics generated for one chain by [`crate::codegen::generate`]. Each function takes the joints' sines
/// and cosines interleaved (`sin q₀, cos q₀, sin q₁, …`, computed by the caller) and slices of
/// the chain's lengths; the chain calls them, not the user.
#[derive(Debug)]
pub struct Generated {
    /// The chain's name.
    pub name: &'static str,
    /// The constants of the specialised chain the code was generated from (checked when it is
    /// attached to a chain).
    pub plan: &'static [f64],
    /// RNEA: `(sc, q̇, q̈, gravity, τ)`.
    pub rnea: RneaFn,
    /// The RNEA of four states at once (the batched call), AVX2 when the processor has it.
    pub rnea4: Rnea4Fn,
    /// CRBA: `(sc, M)`, `M` column-major `n × n`, both triangles written.
    pub crba: fn(&[f64], &mut [f64]),
    /// ABA: `(sc, q̇, τ, gravity, armature, q̈)`.
    pub aba: AbaFn,
}
