//! The generic layer of an arm without a model: sin/cos of the joint angles and their sums,
//! times the motion terms, per output.

use super::{Coulomb, Terms};

pub(super) fn generic_names(n: usize, terms: &Terms) -> Vec<String> {
    let mut v: Vec<String> = (1..=n).map(|i| format!("qdd{i}")).collect();
    for k in 1..=n {
        for i in 1..=n {
            v.push(format!("sin(q{k})·qdd{i}"));
            v.push(format!("cos(q{k})·qdd{i}"));
        }
    }
    for k in 1..=n {
        for i in 1..=n {
            for m in i..=n {
                v.push(format!("sin(q{k})·qd{i}·qd{m}"));
                v.push(format!("cos(q{k})·qd{i}·qd{m}"));
            }
        }
    }
    for k in 1..=n {
        v.push(format!("sin(q{k})"));
        v.push(format!("cos(q{k})"));
        if k > 1 {
            v.push(format!("sin(q1+…+q{k})"));
            v.push(format!("cos(q1+…+q{k})"));
        }
    }
    v.push("1".into());
    for i in 1..=n {
        if terms.viscous {
            v.push(format!("qd{i}"));
        }
        if terms.coulomb != Coulomb::Off {
            v.push(format!("coulomb(qd{i})"));
        }
    }
    v
}

pub(super) fn generic_terms(q: &[f64], qd: &[f64], qdd: &[f64], terms: &Terms, f: &mut [f64]) {
    let n = q.len();
    let mut k = 0;
    let mut push = |v: f64| {
        f[k] = v;
        k += 1;
    };
    qdd.iter().for_each(|&a| push(a));
    for &qk in q {
        let (s, c) = qk.sin_cos();
        for &a in qdd {
            push(s * a);
            push(c * a);
        }
    }
    for &qk in q {
        let (s, c) = qk.sin_cos();
        for i in 0..n {
            for m in i..n {
                push(s * qd[i] * qd[m]);
                push(c * qd[i] * qd[m]);
            }
        }
    }
    let mut cum = 0.0;
    for (k, &qk) in q.iter().enumerate() {
        cum += qk;
        let (s, c) = qk.sin_cos();
        push(s);
        push(c);
        if k > 0 {
            let (s, c) = cum.sin_cos();
            push(s);
            push(c);
        }
    }
    push(1.0);
    for &v in qd {
        if terms.viscous {
            push(v);
        }
        if terms.coulomb != Coulomb::Off {
            push(terms.coulomb.eval(v));
        }
    }
}
