//! The motion monomials that multiply a function of q in every product unit: `q̈ᵢ`,
//! `q̇ᵢq̇ₘ`, 1 (gravity), `q̇ᵢ` and the Coulomb term.

use super::{Coulomb, Monomial};

impl Monomial {
    pub(super) fn all(n: usize) -> Vec<Monomial> {
        let mut v: Vec<Monomial> = (0..n).map(Monomial::Acc).collect();
        for i in 0..n {
            for m in i..n {
                v.push(Monomial::VelVel(i, m));
            }
        }
        v.push(Monomial::Gravity);
        v.extend((0..n).map(Monomial::Vel));
        v.extend((0..n).map(Monomial::Coul));
        v
    }

    pub(super) fn value(self, qd: &[f64], qdd: &[f64], coulomb: Coulomb) -> f64 {
        match self {
            Monomial::Acc(i) => qdd[i],
            Monomial::VelVel(i, m) => qd[i] * qd[m],
            Monomial::Gravity => 1.0,
            Monomial::Vel(i) => qd[i],
            Monomial::Coul(i) => coulomb.eval(qd[i]),
        }
    }

    pub(super) fn name(self) -> String {
        match self {
            Monomial::Acc(i) => format!("qdd{}", i + 1),
            Monomial::VelVel(i, m) if i == m => format!("qd{}²", i + 1),
            Monomial::VelVel(i, m) => format!("qd{}·qd{}", i + 1, m + 1),
            Monomial::Gravity => "g".into(),
            Monomial::Vel(i) => format!("qd{}", i + 1),
            Monomial::Coul(i) => format!("coulomb(qd{})", i + 1),
        }
    }
}
