//! Property tests over random chains and states.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use neuromotor_robot::*;
use proptest::prelude::*;

fn arb_joint(i: usize) -> impl Strategy<Value = Joint> {
    (
        prop::array::uniform3(-1.0f64..1.0),
        prop::array::uniform3(-0.5f64..0.5),
        prop::array::uniform3(-1.5f64..1.5),
        0u8..4,
    )
        .prop_filter("axis not tiny", |(a, _, _, _)| a.iter().map(|x| x * x).sum::<f64>() > 0.05)
        .prop_map(move |(axis, xyz, rpy, kind)| {
            let mut j = Joint::revolute(
                &format!("j{i}"),
                pose(xyz, rpy),
                Vector3::from(axis),
                Limits { lower: -3.0, upper: 3.0, effort: 100.0, velocity: 5.0 },
            );
            if kind == 0 {
                j.kind = JointKind::Prismatic;
            }
            j
        })
}

fn arb_link(i: usize) -> impl Strategy<Value = Link> {
    (
        0.1f64..5.0,
        prop::array::uniform3(-0.3f64..0.3),
        prop::array::uniform3(0.01f64..0.2),
        prop::array::uniform3(-0.3f64..0.3),
    )
        .prop_map(move |(mass, com, d, rpy)| {
            // Principal moments from a box keep the triangle inequality; rotate them.
            let (a, b, c) = (d[0] * d[0], d[1] * d[1], d[2] * d[2]);
            let diag = Vector3::new(b + c, a + c, a + b) * (mass / 12.0);
            let r = *pose([0.0; 3], rpy).rotation.to_rotation_matrix().matrix();
            let inertia: Matrix3<f64> = r * Matrix3::from_diagonal(&diag) * r.transpose();
            let inertia = (inertia + inertia.transpose()) * 0.5;
            Link { name: format!("l{i}"), mass, com: Vector3::from(com), inertia }
        })
}

fn arb_chain() -> impl Strategy<Value = Chain> {
    (1usize..7).prop_flat_map(|n| {
        let joints: Vec<_> = (0..n).map(arb_joint).collect();
        let links: Vec<_> = (0..n).map(arb_link).collect();
        (joints, links)
            .prop_map(|(j, l)| Chain::new("random", "base", j, l).expect("valid by construction"))
    })
}

/// A random kinematic tree: each joint hangs from the base or from any earlier body.
fn arb_tree() -> impl Strategy<Value = Chain> {
    (2usize..8).prop_flat_map(|n| {
        let joints: Vec<_> = (0..n).map(arb_joint).collect();
        let links: Vec<_> = (0..n).map(arb_link).collect();
        (joints, links, prop::collection::vec(any::<u32>(), n)).prop_map(move |(j, l, r)| {
            let parents = (0..n)
                .map(|i| match r[i] as usize % (i + 1) {
                    k if k == i => None,
                    k => Some(k),
                })
                .collect();
            Chain::tree("random-tree", "base", j, l, parents).expect("valid by construction")
        })
    })
}

/// Either a serial chain or a tree.
fn arb_model() -> impl Strategy<Value = Chain> {
    prop_oneof![arb_chain(), arb_tree()]
}

fn arb_state(n: usize) -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(-3.0f64..3.0, n),
        prop::collection::vec(-2.0f64..2.0, n),
        prop::collection::vec(-3.0f64..3.0, n),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn random_chains_and_trees_obey_the_dynamics_identities(
        (chain, (q, qd, qdd)) in arb_model().prop_flat_map(|c| { let n = c.dof(); (Just(c), arb_state(n)) })
    ) {
        let n = chain.dof();
        let g = Vector3::new(0.3, -1.0, -9.81);
        let mut ws = Workspace::new(&chain);
        let mut tau = vec![0.0; n];
        rnea(&chain, &mut ws, &q, &qd, &qdd, &g, &mut tau).unwrap();
        // M symmetric positive definite.
        let mut m = DMatrix::zeros(n, n);
        mass_matrix(&chain, &mut ws, &q, &mut m).unwrap();
        prop_assert!((&m - m.transpose()).norm() <= 1e-12 * (1.0 + m.norm()));
        prop_assert!(m.clone().cholesky().is_some());
        // rnea = M q̈ + nle.
        let mut h = vec![0.0; n];
        bias_forces(&chain, &mut ws, &q, &qd, &g, &mut h).unwrap();
        let mq = &m * DVector::from_column_slice(&qdd);
        for i in 0..n {
            prop_assert!((tau[i] - mq[i] - h[i]).abs() <= 1e-9 * (1.0 + tau[i].abs()));
        }
        // aba inverts rnea.
        let mut back = vec![0.0; n];
        aba(&chain, &mut ws, &q, &qd, &tau, &g, &mut back).unwrap();
        for i in 0..n {
            prop_assert!((back[i] - qdd[i]).abs() <= 1e-7 * (1.0 + qdd[i].abs()), "qdd {:?} vs {:?}", back, qdd);
        }
        // ½ q̇ᵀ M q̇ = the kinetic energy of the bodies' velocities.
        let qdv = DVector::from_column_slice(&qd);
        let t = kinetic_energy(&chain, &mut ws, &q, &qd).unwrap();
        prop_assert!((0.5 * qdv.dot(&(&m * &qdv)) - t).abs() <= 1e-9 * (1.0 + t.abs()));
        // On a tree, joints on different branches do not couple.
        for i in 0..n {
            for j in 0..i {
                let mut k = Some(i);
                while k.is_some_and(|k| k != j) {
                    k = chain.parent(k.unwrap());
                }
                if k.is_none() {
                    prop_assert!(m[(i, j)] == 0.0, "M[{i},{j}] = {} off the branch", m[(i, j)]);
                }
            }
        }
        // Y π = rnea.
        let mut y = DMatrix::zeros(n, 10 * n);
        regressor(&chain, &mut ws, &q, &qd, &qdd, &g, &mut y).unwrap();
        let ypi = &y * DVector::from_vec(chain.standard_parameters());
        for i in 0..n {
            prop_assert!((ypi[i] - tau[i]).abs() <= 1e-9 * (1.0 + tau[i].abs()));
        }
    }

    #[test]
    fn urdf_round_trip_keeps_dynamics(
        (chain, (q, qd, qdd)) in arb_model().prop_flat_map(|c| { let n = c.dof(); (Just(c), arb_state(n)) })
    ) {
        let text = to_urdf(&chain);
        let back = parse_urdf(&text, "<roundtrip>", &UrdfOptions::default()).unwrap();
        prop_assert_eq!(back.dof(), chain.dof());
        let n = chain.dof();
        // The loader numbers a tree depth-first; map its joints back by name.
        let of: Vec<usize> = back
            .joints()
            .iter()
            .map(|j| chain.joints().iter().position(|c| c.name == j.name).unwrap())
            .collect();
        let name_of = |c: &Chain, p: Option<usize>| p.map(|p| c.links()[p].name.clone());
        for (i, &k) in of.iter().enumerate() {
            prop_assert_eq!(name_of(&back, back.parent(i)), name_of(&chain, chain.parent(k)));
        }
        let perm = |v: &[f64]| of.iter().map(|&k| v[k]).collect::<Vec<f64>>();
        let g = Vector3::new(0.0, 0.0, -9.81);
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        rnea(&chain, &mut Workspace::new(&chain), &q, &qd, &qdd, &g, &mut a).unwrap();
        rnea(&back, &mut Workspace::new(&back), &perm(&q), &perm(&qd), &perm(&qdd), &g, &mut b)
            .unwrap();
        let a = perm(&a);
        for i in 0..n {
            prop_assert!((a[i] - b[i]).abs() <= 1e-9 * (1.0 + a[i].abs()), "{:?} vs {:?}", a, b);
        }
    }
}
