use nalgebra::{DMatrix, DVector, Vector3};
use neuromotor_robot::models::{self, tsuji_ito_params as p};
use neuromotor_robot::*;
use rand::Rng;

use crate::common::*;

/// The closed-form model of the Tsuji–Ito arm (docs/papers.md, Tsuji & Ito Eqs. 7–11).
fn tsuji_closed_form(q: &[f64], qd: &[f64], qdd: &[f64]) -> [f64; 2] {
    let (c2, s2) = (q[1].cos(), q[1].sin());
    let m11 = p::P1 + 2.0 * p::P3 * c2;
    let m12 = p::P2 + p::P3 * c2;
    let m22 = p::P2;
    let h1 = -(p::P3 * qd[1] * qd[1] + 2.0 * p::P3 * qd[0] * qd[1]) * s2;
    let h2 = p::P3 * qd[0] * qd[0] * s2;
    [m11 * qdd[0] + m12 * qdd[1] + h1, m12 * qdd[0] + m22 * qdd[1] + h2]
}

#[test]
fn rnea_equals_tsuji_ito_closed_form() {
    let arm = models::tsuji_ito();
    let mut ws = Workspace::new(&arm.chain);
    let mut r = rng(1);
    for _ in 0..200 {
        let (q, qd, qdd) = random_state(&arm.chain, &mut r);
        let mut tau = [0.0; 2];
        rnea(&arm.chain, &mut ws, &q, &qd, &qdd, &arm.gravity, &mut tau).unwrap();
        let cf = tsuji_closed_form(&q, &qd, &qdd);
        assert!(max_abs_diff(&tau, &cf) < 1e-12, "rnea {tau:?} vs closed form {cf:?}");
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_matches_rnea() {
    let mut r = rng(2);
    for m in all_models() {
        let n = m.chain.dof();
        let mut ws = Workspace::new(&m.chain);
        let mut mm = DMatrix::zeros(n, n);
        for _ in 0..20 {
            let (q, qd, qdd) = random_state(&m.chain, &mut r);
            mass_matrix(&m.chain, &mut ws, &q, &mut mm).unwrap();
            assert!(
                (&mm - mm.transpose()).norm() < 1e-12 * mm.norm(),
                "{}: M not symmetric",
                m.name
            );
            assert!(mm.clone().cholesky().is_some(), "{}: M not positive definite", m.name);
            // rnea = M q̈ + nle.
            let (mut tau, mut nle) = (vec![0.0; n], vec![0.0; n]);
            rnea(&m.chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut tau).unwrap();
            bias_forces(&m.chain, &mut ws, &q, &qd, &m.gravity, &mut nle).unwrap();
            let mq = &mm * DVector::from_column_slice(&qdd);
            let sum: Vec<f64> = (0..n).map(|i| mq[i] + nle[i]).collect();
            assert!(max_abs_diff(&tau, &sum) < 1e-10, "{}: rnea != M qdd + h", m.name);
        }
    }
}

/// Christoffel-symbol Coriolis matrix from finite differences of M.
fn coriolis_fd(chain: &Chain, q: &[f64], qd: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = chain.dof();
    let mut ws = Workspace::new(chain);
    let h = 1e-6;
    let mut dm = Vec::new();
    for k in 0..n {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[k] += h;
        qm[k] -= h;
        let (mut mp, mut mmn) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        mass_matrix(chain, &mut ws, &qp, &mut mp).unwrap();
        mass_matrix(chain, &mut ws, &qm, &mut mmn).unwrap();
        dm.push((mp - mmn) / (2.0 * h));
    }
    let mut c = DMatrix::zeros(n, n);
    let mut mdot = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                c[(i, j)] += 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k];
                mdot[(i, j)] += dm[k][(i, j)] * qd[k];
            }
        }
    }
    (c, mdot)
}

#[test]
fn mdot_minus_two_c_is_skew_symmetric() {
    let mut r = rng(3);
    for m in all_models() {
        let n = m.chain.dof();
        let mut ws = Workspace::new(&m.chain);
        for _ in 0..5 {
            let (q, qd, _) = random_state(&m.chain, &mut r);
            let (c, mdot) = coriolis_fd(&m.chain, &q, &qd);
            let s = &mdot - 2.0 * &c;
            let scale = mdot.norm().max(1e-3);
            assert!(
                (&s + s.transpose()).norm() < 1e-6 * scale,
                "{}: Mdot - 2C not skew: {s}",
                m.name
            );
            // And C q̇ is what RNEA computes without gravity.
            let mut h = vec![0.0; n];
            bias_forces(&m.chain, &mut ws, &q, &qd, &Vector3::zeros(), &mut h).unwrap();
            let cq = &c * DVector::from_column_slice(&qd);
            assert!(
                max_abs_diff(&h, cq.as_slice()) < 1e-6 * (1.0 + cq.norm()),
                "{}: C qd != rnea bias",
                m.name
            );
        }
    }
}

#[test]
fn aba_inverts_rnea() {
    let mut r = rng(4);
    for m in all_models() {
        let n = m.chain.dof();
        let mut ws = Workspace::new(&m.chain);
        for _ in 0..50 {
            let (q, qd, tau) = random_state(&m.chain, &mut r);
            let (mut qdd, mut back) = (vec![0.0; n], vec![0.0; n]);
            aba(&m.chain, &mut ws, &q, &qd, &tau, &m.gravity, &mut qdd).unwrap();
            rnea(&m.chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut back).unwrap();
            assert!(
                max_abs_diff(&tau, &back) < 1e-9,
                "{}: rnea(aba(tau)) = {back:?}, tau = {tau:?}",
                m.name
            );
        }
    }
}

#[test]
fn gravity_torque_is_rnea_at_rest_and_matches_potential_gradient() {
    let mut r = rng(5);
    for m in all_models() {
        let n = m.chain.dof();
        let mut ws = Workspace::new(&m.chain);
        let (q, _, _) = random_state(&m.chain, &mut r);
        let mut g = vec![0.0; n];
        gravity_torque(&m.chain, &mut ws, &q, &m.gravity, &mut g).unwrap();
        for k in 0..n {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[k] += 1e-6;
            qm[k] -= 1e-6;
            let dv = (potential_energy(&m.chain, &mut ws, &qp, &m.gravity).unwrap()
                - potential_energy(&m.chain, &mut ws, &qm, &m.gravity).unwrap())
                / 2e-6;
            assert!(
                (dv - g[k]).abs() < 1e-6 * (1.0 + g[k].abs()),
                "{}: dV/dq{k} = {dv}, g = {}",
                m.name,
                g[k]
            );
        }
    }
}

#[test]
fn regressor_times_parameters_is_rnea_and_base_parameters_suffice() {
    let mut r = rng(6);
    for m in all_models() {
        let n = m.chain.dof();
        let mut ws = Workspace::new(&m.chain);
        let pi = m.chain.standard_parameters();
        let base = BaseParameters::compute(&m.chain, &m.gravity, 11);
        let pib = base.from_standard(&pi);
        let mut y = DMatrix::zeros(n, 10 * n);
        let mut yb = DMatrix::zeros(n, base.count());
        for _ in 0..20 {
            let (q, qd, qdd) = random_state(&m.chain, &mut r);
            regressor(&m.chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut y).unwrap();
            let mut tau = vec![0.0; n];
            rnea(&m.chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut tau).unwrap();
            let ypi = &y * DVector::from_vec(pi.clone());
            assert!(max_abs_diff(&tau, ypi.as_slice()) < 1e-10, "{}: Y pi != rnea", m.name);
            base.reduce(&y, &mut yb);
            let ybp = &yb * DVector::from_vec(pib.clone());
            assert!(max_abs_diff(&tau, ybp.as_slice()) < 1e-9, "{}: Y_b pi_b != rnea", m.name);
        }
    }
}

#[test]
fn planar_two_link_has_four_base_parameters() {
    // The textbook result for a horizontal 2R arm: ZZ1R, ZZ2R, MX2R, MY2R.
    let arm = models::tsuji_ito();
    let base = BaseParameters::compute(&arm.chain, &arm.gravity, 3);
    assert_eq!(base.count(), 4, "{:?}", base.names());
    // With gravity in the plane of motion, the first link's first moments appear too.
    let base_g = BaseParameters::compute(&arm.chain, &Vector3::new(0.0, -9.81, 0.0), 3);
    assert_eq!(base_g.count(), 6, "{:?}", base_g.names());
}

#[test]
fn kinetic_energy_is_half_qd_m_qd() {
    let mut r = rng(7);
    for m in all_models() {
        let n = m.chain.dof();
        let mut ws = Workspace::new(&m.chain);
        let (q, qd, _) = random_state(&m.chain, &mut r);
        let mut mm = DMatrix::zeros(n, n);
        mass_matrix(&m.chain, &mut ws, &q, &mut mm).unwrap();
        let v = DVector::from_column_slice(&qd);
        let expected = 0.5 * v.dot(&(&mm * &v));
        let got = kinetic_energy(&m.chain, &mut ws, &q, &qd).unwrap();
        assert!(
            (expected - got).abs() < 1e-12 * (1.0 + expected),
            "{}: {got} vs {expected}",
            m.name
        );
    }
}

#[test]
fn wrong_lengths_are_errors_not_panics() {
    let arm = models::tsuji_ito();
    let mut ws = Workspace::new(&arm.chain);
    let mut tau = [0.0; 2];
    let err = rnea(&arm.chain, &mut ws, &[0.0; 3], &[0.0; 2], &[0.0; 2], &arm.gravity, &mut tau)
        .unwrap_err();
    assert!(matches!(err, RobotError::Dimension { what: "q", expected: 2, got: 3 }), "{err}");
    let mut m3 = DMatrix::zeros(3, 3);
    assert!(mass_matrix(&arm.chain, &mut ws, &[0.0; 2], &mut m3).is_err());
}

/// Every built-in arm, every shipped URDF that loads, and twenty random serial chains with
/// general axes and origins.
fn test_chains(r: &mut rand_chacha::ChaCha8Rng) -> Vec<Chain> {
    let mut chains: Vec<Chain> = all_models().into_iter().map(|m| m.chain).collect();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/urdf");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    for p in files.iter().filter(|p| p.extension().is_some_and(|e| e == "urdf")) {
        if let Ok(c) = load_urdf(p) {
            chains.push(c);
        }
    }
    for k in 0..20 {
        let n = 1 + k % 7;
        let joints = (0..n)
            .map(|i| {
                let mut j = random_joint(r, i, 3.0);
                if i % 3 == 2 {
                    j.kind = JointKind::Continuous;
                    j.limits = None;
                }
                j
            })
            .collect();
        let links =
            (0..n).map(|i| Link::rod(&format!("l{i}"), 0.5 + i as f64, 0.3, 0.02)).collect();
        chains.push(Chain::new("random", "base", joints, links).unwrap());
    }
    chains.extend((0..20).map(|k| random_tree(r, k)));
    chains
}

/// A revolute joint `j{i}` with a random unit axis and origin, limited to ±`limit`.
fn random_joint(r: &mut rand_chacha::ChaCha8Rng, i: usize, limit: f64) -> Joint {
    let axis = nalgebra::Vector3::new(
        r.random_range(-1.0..1.0),
        r.random_range(-1.0..1.0),
        r.random_range(-1.0..1.0),
    )
    .normalize();
    let origin = pose(
        [r.random_range(-0.3..0.3), r.random_range(-0.3..0.3), r.random_range(0.0..0.3)],
        [r.random_range(-3.0..3.0), r.random_range(-1.5..1.5), r.random_range(-3.0..3.0)],
    );
    let lim = Limits { lower: -limit, upper: limit, effort: 50.0, velocity: 2.0 };
    Joint::revolute(&format!("j{i}"), origin, axis, lim)
}

/// Whether every joint's subtree is the run of joints from it to its last descendant.
fn subtrees_are_runs(parents: &[Option<usize>]) -> bool {
    let n = parents.len();
    (0..n).all(|k| {
        let below = |mut j: usize| loop {
            if j == k {
                return true;
            }
            match parents[j] {
                Some(p) => j = p,
                None => return false,
            }
        };
        let members: Vec<usize> = (0..n).filter(|&j| below(j)).collect();
        members.iter().enumerate().all(|(m, &j)| j == k + m)
    })
}

/// A random tree of 2–13 joints, revolute, continuous and prismatic, with general axes and
/// origins: the even ones in depth-first order (each joint hanging from the previous one or
/// one of its ancestors: the specialised kernels serve them), the odd ones from any earlier
/// joint (subtrees interleaved: the general algorithms serve them).
fn random_tree(r: &mut rand_chacha::ChaCha8Rng, k: usize) -> Chain {
    let n = 2 + k % 12;
    let mut parents: Vec<Option<usize>> = vec![None];
    for i in 1..n {
        let p = if k % 2 == 0 {
            // Walk up from the previous joint a random number of steps (possibly to the base).
            let mut p = Some(i - 1);
            while let Some(j) = p {
                if r.random_range(0.0..1.0) < 0.6 {
                    break;
                }
                p = parents[j];
            }
            p
        } else {
            (r.random_range(0.0..1.0) < 0.9).then(|| r.random_range(0..i))
        };
        parents.push(p);
    }
    let joints = (0..n)
        .map(|i| {
            let mut j = random_joint(r, i, 1.0);
            match r.random_range(0..3) {
                0 => j.kind = JointKind::Prismatic,
                1 => {
                    j.kind = JointKind::Continuous;
                    j.limits = None;
                }
                _ => {}
            }
            j
        })
        .collect();
    let links = (0..n).map(|i| Link::rod(&format!("l{i}"), 0.5 + i as f64, 0.3, 0.02)).collect();
    Chain::tree(&format!("tree{k}"), "base", joints, links, parents).unwrap()
}

/// The chains specialised at load time (serial, rotational joints) against the general RNEA,
/// CRBA and ABA.
#[test]
fn the_specialised_rnea_crba_and_aba_equal_the_general_ones() {
    let mut r = rng(11);
    let chains = test_chains(&mut r);
    let g = nalgebra::Vector3::new(0.3, -0.2, -9.81);
    let (mut specialised, mut trees) = (0, 0);
    let (mut worst_rnea, mut worst_aba, mut worst_crba): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for chain in &chains {
        let mut ws = Workspace::new(chain);
        let n = chain.dof();
        for _ in 0..20 {
            let (q, qd, qdd) = random_state(chain, &mut r);
            let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
            rnea(chain, &mut ws, &q, &qd, &qdd, &g, &mut a).unwrap();
            rnea_general(chain, &mut ws, &q, &qd, &qdd, &g, &mut b).unwrap();
            for (x, y) in a.iter().zip(&b) {
                worst_rnea = worst_rnea.max((x - y).abs() / (1.0 + y.abs()));
                assert!((x - y).abs() <= 1e-12 * (1.0 + y.abs()), "{}: {x} vs {y}", chain.name());
            }
            // The mass matrix, relative to its largest entry (both triangles).
            let (mut ma, mut mb) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
            mass_matrix(chain, &mut ws, &q, &mut ma).unwrap();
            mass_matrix_general(chain, &mut ws, &q, &mut mb).unwrap();
            let scale = mb.amax().max(1e-300);
            let d = (&ma - &mb).amax() / scale;
            worst_crba = worst_crba.max(d);
            assert!(d <= 1e-12, "{}: CRBA differs by {d:e} of its largest entry", chain.name());
            // Symmetric by construction (one triangle is copied); what can fail is that it
            // is the mass matrix of a real body: positive definite.
            assert!(
                ma.clone().cholesky().is_some(),
                "{}: M(q) not positive definite",
                chain.name()
            );
            // Forward dynamics from those torques: the specialised ABA, the general one, and
            // both back to q̈.
            let (mut fa, mut fb) = (vec![0.0; n], vec![0.0; n]);
            aba(chain, &mut ws, &q, &qd, &b, &g, &mut fa).unwrap();
            aba_general(chain, &mut ws, &q, &qd, &b, &g, &mut fb).unwrap();
            for ((x, y), z) in fa.iter().zip(&fb).zip(&qdd) {
                worst_aba = worst_aba.max((x - y).abs() / (1.0 + y.abs()));
                assert!(
                    (x - y).abs() <= 1e-9 * (1.0 + y.abs()),
                    "{}: ABA {x} vs {y}",
                    chain.name()
                );
                assert!(
                    (x - z).abs() <= 1e-6 * (1.0 + z.abs()),
                    "{}: ABA {x} vs q̈ {z}",
                    chain.name()
                );
            }
        }
        specialised += chain.is_specialised() as usize;
        trees += (chain.is_specialised() && !chain.is_serial()) as usize;
        assert_eq!(
            chain.is_specialised(),
            subtrees_are_runs(chain.parents()),
            "{}: specialised exactly when each subtree is a run of the joint order",
            chain.name()
        );
    }
    eprintln!(
        "specialised vs general: RNEA {worst_rnea:.1e}, CRBA {worst_crba:.1e}, ABA {worst_aba:.1e} (relative)"
    );
    assert!(specialised >= 35, "{specialised} specialised chains compared");
    // The shipped trees (Panda with its hand, UR5e with the Robotiq gripper, …) and the
    // depth-first random ones.
    assert!(trees >= 12, "{trees} specialised trees compared");
}

/// The batched RNEA: every row equal, bit for bit, to the single call on it — on every test
/// chain (trees included, which run row by row), for row counts around the four-lane groups,
/// with angles beyond the fast sine's range in some lanes.
#[test]
fn batched_rnea_rows_equal_single_calls_bit_for_bit() {
    let mut r = rng(12);
    let chains = test_chains(&mut r);
    let g = nalgebra::Vector3::new(0.3, -0.2, -9.81);
    let mut rows_checked = 0;
    for chain in &chains {
        let n = chain.dof();
        let mut ws = Workspace::new(chain);
        for rows in [0, 1, 3, 4, 5, 9] {
            let (mut q, mut qd, mut qdd) = (vec![], vec![], vec![]);
            for k in 0..rows {
                let (a, b, c) = random_state(chain, &mut r);
                q.extend(a);
                qd.extend(b);
                qdd.extend(c);
                if k == 2 {
                    q[k * n] = 3.0e5; // libm's, in one lane only
                }
            }
            let mut tau = vec![f64::NAN; rows * n];
            rnea_batch(chain, &mut ws, &q, &qd, &qdd, &g, &mut tau).unwrap();
            let mut one = vec![0.0; n];
            for k in 0..rows {
                let s = k * n..(k + 1) * n;
                rnea(chain, &mut ws, &q[s.clone()], &qd[s.clone()], &qdd[s.clone()], &g, &mut one)
                    .unwrap();
                for (a, b) in tau[s].iter().zip(&one) {
                    assert_eq!(
                        a.to_bits(),
                        b.to_bits(),
                        "{} row {k}/{rows}: {a} vs {b}",
                        chain.name()
                    );
                }
                rows_checked += 1;
            }
        }
    }
    assert!(rows_checked >= 600, "{rows_checked}");
    // Lengths: not a multiple of the DOF, or unequal, are errors naming the argument.
    let arm = models::by_name("seven-dof").unwrap();
    let mut ws = Workspace::new(&arm.chain);
    let mut tau = vec![0.0; 14];
    let e =
        rnea_batch(&arm.chain, &mut ws, &[0.0; 13], &[0.0; 13], &[0.0; 13], &arm.gravity, &mut tau)
            .unwrap_err();
    assert!(
        matches!(e, RobotError::Dimension { what: "q (rows × dof)", expected: 14, got: 13 }),
        "{e}"
    );
    let e =
        rnea_batch(&arm.chain, &mut ws, &[0.0; 14], &[0.0; 7], &[0.0; 14], &arm.gravity, &mut tau)
            .unwrap_err();
    assert!(
        matches!(e, RobotError::Dimension { what: "qd (rows × dof)", expected: 14, got: 7 }),
        "{e}"
    );
    let other = Workspace::new(&models::tsuji_ito().chain);
    let mut other = other;
    assert!(rnea_batch(
        &arm.chain,
        &mut other,
        &[0.0; 14],
        &[0.0; 14],
        &[0.0; 14],
        &arm.gravity,
        &mut tau
    )
    .is_err());
}
