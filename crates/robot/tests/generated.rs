//! Code generated for a user's arm — the shipped xArm 7 at its real angles, through
//! `neuromotor models codegen --urdf` (the CLI's tests check the file is what the command
//! writes today) — compiled here and checked against the kernels it stands in for.

use neuromotor_robot::*;

use crate::common::*;

/// `neuromotor models codegen --urdf tests/data/urdf/xarm7.urdf`, as written (not formatted).
#[rustfmt::skip]
#[allow(unreachable_pub, reason = "a user's generated module, as written")]
#[path = "data/generated/xarm7.rs"]
mod xarm7;

#[test]
fn generated_code_for_a_real_urdf_compiles_and_equals_the_kernels() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/urdf/xarm7.urdf");
    let chain = load_urdf(path).unwrap();
    assert!(chain.generated().is_none(), "a URDF loaded at run time runs no generated code");
    let fast = chain.clone().with_generated(&xarm7::DYNAMICS).unwrap();
    assert_eq!(fast.generated().map(|g| g.name), Some("UF_ROBOT"));
    let g = nalgebra::Vector3::new(0.0, 0.0, -9.81);
    let n = chain.dof();
    let (mut wa, mut wb) = (Workspace::new(&chain), Workspace::new(&fast));
    let mut r = rng(7);
    for _ in 0..50 {
        let (q, qd, qdd) = random_state(&chain, &mut r);
        let (mut ta, mut tb) = (vec![0.0; n], vec![0.0; n]);
        rnea(&chain, &mut wa, &q, &qd, &qdd, &g, &mut ta).unwrap();
        rnea(&fast, &mut wb, &q, &qd, &qdd, &g, &mut tb).unwrap();
        assert!(max_abs_diff(&ta, &tb) < 1e-10, "rnea {ta:?} vs {tb:?}");
        let (mut ma, mut mb) = (nalgebra::DMatrix::zeros(n, n), nalgebra::DMatrix::zeros(n, n));
        mass_matrix(&chain, &mut wa, &q, &mut ma).unwrap();
        mass_matrix(&fast, &mut wb, &q, &mut mb).unwrap();
        assert!((ma - mb).abs().max() < 1e-10, "crba");
        let (mut aa, mut ab) = (vec![0.0; n], vec![0.0; n]);
        aba(&chain, &mut wa, &q, &qd, &ta, &g, &mut aa).unwrap();
        aba(&fast, &mut wb, &q, &qd, &ta, &g, &mut ab).unwrap();
        assert!(max_abs_diff(&aa, &ab) < 1e-8, "aba {aa:?} vs {ab:?}");
    }
    // Code generated for one arm refuses another.
    let other = models::seven_dof().chain;
    assert!(other.with_generated(&xarm7::DYNAMICS).is_err());
}
