//! The generic layer of an arm without a model: terms that behave outside the data —
//! bounded functions of the joint angles for gravity and inertia, velocity products, and
//! friction — per output.

use super::{Coulomb, GenericBasis, Terms};

/// One generic term.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Term {
    Acc(usize),
    TrigAcc { sin: bool, angle: usize, acc: usize },
    VelVel(usize, usize),
    TrigVelVel { sin: bool, angle: usize, i: usize, m: usize },
    Trig { sin: bool, angle: Angle },
    One,
    Viscous(usize),
    Coulomb(usize),
}

/// The angle of a gravity-like term.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Angle {
    Joint(usize),
    /// `q1 + … + qk`.
    Cumulative(usize),
    Sum(usize, usize),
    Difference(usize, usize),
}

fn terms_of(n: usize, basis: GenericBasis, terms: &Terms) -> Vec<Term> {
    let mut v: Vec<Term> = (0..n).map(Term::Acc).collect();
    for angle in 0..n {
        for acc in 0..n {
            v.push(Term::TrigAcc { sin: true, angle, acc });
            v.push(Term::TrigAcc { sin: false, angle, acc });
        }
    }
    for i in 0..n {
        for m in i..n {
            v.push(Term::VelVel(i, m));
        }
    }
    if basis == GenericBasis::Full {
        for angle in 0..n {
            for i in 0..n {
                for m in i..n {
                    v.push(Term::TrigVelVel { sin: true, angle, i, m });
                    v.push(Term::TrigVelVel { sin: false, angle, i, m });
                }
            }
        }
    }
    let mut angles: Vec<Angle> = Vec::new();
    for k in 0..n {
        angles.push(Angle::Joint(k));
        if k > 0 {
            angles.push(Angle::Cumulative(k));
        }
    }
    for i in 0..n {
        for k in i + 1..n {
            if k > i + 1 || i > 0 {
                // q1 + q2 is the cumulative sum already.
                angles.push(Angle::Sum(i, k));
            }
            angles.push(Angle::Difference(i, k));
        }
    }
    for angle in angles {
        v.push(Term::Trig { sin: true, angle });
        v.push(Term::Trig { sin: false, angle });
    }
    v.push(Term::One);
    for i in 0..n {
        if terms.viscous {
            v.push(Term::Viscous(i));
        }
        if terms.coulomb != Coulomb::Off {
            v.push(Term::Coulomb(i));
        }
    }
    v
}

/// The generic terms, in order.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Generic {
    terms: Vec<Term>,
}

fn trig(sin: bool) -> &'static str {
    if sin {
        "sin"
    } else {
        "cos"
    }
}

impl Generic {
    pub(super) fn new(n: usize, basis: GenericBasis, terms: &Terms) -> Generic {
        Generic { terms: terms_of(n, basis, terms) }
    }

    pub(super) fn names(&self) -> Vec<String> {
        let angle = |a: Angle| match a {
            Angle::Joint(k) => format!("q{}", k + 1),
            Angle::Cumulative(k) => format!("q1+…+q{}", k + 1),
            Angle::Sum(i, k) => format!("q{}+q{}", i + 1, k + 1),
            Angle::Difference(i, k) => format!("q{}-q{}", i + 1, k + 1),
        };
        self.terms
            .iter()
            .map(|t| match *t {
                Term::Acc(i) => format!("qdd{}", i + 1),
                Term::TrigAcc { sin, angle, acc } => {
                    format!("{}(q{})·qdd{}", trig(sin), angle + 1, acc + 1)
                }
                Term::VelVel(i, m) => format!("qd{}·qd{}", i + 1, m + 1),
                Term::TrigVelVel { sin, angle, i, m } => {
                    format!("{}(q{})·qd{}·qd{}", trig(sin), angle + 1, i + 1, m + 1)
                }
                Term::Trig { sin, angle: a } => format!("{}({})", trig(sin), angle(a)),
                Term::One => "1".into(),
                Term::Viscous(i) => format!("qd{}", i + 1),
                Term::Coulomb(i) => format!("coulomb(qd{})", i + 1),
            })
            .collect()
    }

    /// The terms of one sample into `f`.
    pub(super) fn eval(&self, q: &[f64], qd: &[f64], qdd: &[f64], coulomb: Coulomb, f: &mut [f64]) {
        let angle = |a: Angle| match a {
            Angle::Joint(k) => q[k],
            Angle::Cumulative(k) => q[..=k].iter().sum(),
            Angle::Sum(i, k) => q[i] + q[k],
            Angle::Difference(i, k) => q[i] - q[k],
        };
        let sc = |sin: bool, x: f64| if sin { x.sin() } else { x.cos() };
        for (out, t) in f.iter_mut().zip(&self.terms) {
            *out = match *t {
                Term::Acc(i) => qdd[i],
                Term::TrigAcc { sin, angle, acc } => sc(sin, q[angle]) * qdd[acc],
                Term::VelVel(i, m) => qd[i] * qd[m],
                Term::TrigVelVel { sin, angle, i, m } => sc(sin, q[angle]) * qd[i] * qd[m],
                Term::Trig { sin, angle: a } => sc(sin, angle(a)),
                Term::One => 1.0,
                Term::Viscous(i) => qd[i],
                Term::Coulomb(i) => coulomb.eval(qd[i]),
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Generic, GenericBasis, Terms};

    #[test]
    fn basis_sizes_for_seven_joints_are_the_documented_ones() {
        // With viscous and Coulomb columns (the default terms).
        let t = Terms::default();
        assert_eq!(Generic::new(7, GenericBasis::Compact, &t).names().len(), 256);
        assert_eq!(Generic::new(7, GenericBasis::Full, &t).names().len(), 648);
    }
}
