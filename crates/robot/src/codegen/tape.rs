//! A tape of scalar operations recorded by running a dynamics kernel on [`Sym`]bols: each
//! operation is folded where its result is known exactly from the arm's constants (products
//! of constants, by 0, 1 or −1; sums with 0) and shared where it repeats, so that what stays
//! is the arithmetic the state needs, in the kernel's order.
//!
//! Folding keeps the numbers: a product or sum of two constants is the same `f64`
//! operation done once here; `x · 1 = x`, `x · (−1) = −x`, `x ± 0 = x` and `0 − x = −x` hold
//! to the bit; `x · 0 = 0` and the sums that drop it hold for every finite `x` but for the
//! sign of an exact zero (which a later sum with a non-zero number loses, and which no
//! kernel here divides by). A repeated operation on the same operands is the same number.

use std::cell::RefCell;
use std::collections::HashMap;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

use crate::lanes::{Field, Lane};

/// One recorded operation; operands are earlier entries of the tape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Node {
    /// The kernel's `k`-th input.
    Input(u32),
    /// A constant, by its bits.
    Const(u64),
    Add(u32, u32),
    Sub(u32, u32),
    Mul(u32, u32),
    Div(u32, u32),
    Neg(u32),
}

#[derive(Debug, Default)]
struct Tape {
    nodes: Vec<Node>,
    seen: HashMap<Node, u32>,
}

thread_local! {
    static TAPE: RefCell<Tape> = RefCell::new(Tape::default());
}

/// A value on the current thread's tape (entry 0 is the constant `+0`, the `Default`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Sym(pub(crate) u32);

impl Sym {
    /// The kernel's `k`-th input.
    pub(crate) fn input(k: usize) -> Sym {
        push(Node::Input(k as u32))
    }
}

/// Runs `f` on a fresh tape and returns what it recorded beside its result.
pub(crate) fn record<R>(f: impl FnOnce() -> R) -> (Vec<Node>, R) {
    TAPE.with(|t| {
        *t.borrow_mut() = Tape::default();
    });
    push(Node::Const(0.0f64.to_bits()));
    let r = f();
    let nodes = TAPE.with(|t| std::mem::take(&mut *t.borrow_mut()).nodes);
    (nodes, r)
}

fn node(s: u32) -> Node {
    TAPE.with(|t| t.borrow().nodes[s as usize])
}

fn value(s: u32) -> Option<f64> {
    match node(s) {
        Node::Const(b) => Some(f64::from_bits(b)),
        _ => None,
    }
}

fn constant(x: f64) -> Sym {
    push(Node::Const(x.to_bits()))
}

/// Appends `n`, or what it folds to, or the entry that already holds it.
fn push(n: Node) -> Sym {
    if let Some(s) = fold(n) {
        return s;
    }
    TAPE.with(|t| {
        let mut t = t.borrow_mut();
        if let Some(&s) = t.seen.get(&n) {
            return Sym(s);
        }
        let s = t.nodes.len() as u32;
        t.nodes.push(n);
        t.seen.insert(n, s);
        Sym(s)
    })
}

fn fold(n: Node) -> Option<Sym> {
    let zero = |x: Option<f64>| x == Some(0.0);
    match n {
        Node::Add(a, b) => match (value(a), value(b)) {
            (Some(x), Some(y)) => Some(constant(x + y)),
            (x, _) if zero(x) => Some(Sym(b)),
            (_, y) if zero(y) => Some(Sym(a)),
            _ => None,
        },
        Node::Sub(a, b) => match (value(a), value(b)) {
            (Some(x), Some(y)) => Some(constant(x - y)),
            (_, y) if zero(y) => Some(Sym(a)),
            (x, _) if zero(x) => Some(push(Node::Neg(b))),
            _ => None,
        },
        Node::Mul(a, b) => match (value(a), value(b)) {
            (Some(x), Some(y)) => Some(constant(x * y)),
            (x, y) if zero(x) || zero(y) => Some(constant(0.0)),
            (Some(1.0), _) => Some(Sym(b)),
            (_, Some(1.0)) => Some(Sym(a)),
            (Some(-1.0), _) => Some(push(Node::Neg(b))),
            (_, Some(-1.0)) => Some(push(Node::Neg(a))),
            _ => None,
        },
        Node::Div(a, b) => match (value(a), value(b)) {
            (Some(x), Some(y)) => Some(constant(x / y)),
            (_, Some(1.0)) => Some(Sym(a)),
            _ => None,
        },
        Node::Neg(a) => match (value(a), node(a)) {
            (Some(x), _) => Some(constant(-x)),
            (_, Node::Neg(b)) => Some(Sym(b)),
            _ => None,
        },
        Node::Input(_) | Node::Const(_) => None,
    }
}

macro_rules! binary {
    ($tr:ident, $f:ident, $node:ident) => {
        impl $tr for Sym {
            type Output = Sym;
            fn $f(self, o: Sym) -> Sym {
                push(Node::$node(self.0, o.0))
            }
        }
    };
}
binary!(Add, add, Add);
binary!(Sub, sub, Sub);
binary!(Mul, mul, Mul);
binary!(Div, div, Div);

impl Neg for Sym {
    type Output = Sym;
    fn neg(self) -> Sym {
        push(Node::Neg(self.0))
    }
}

impl AddAssign for Sym {
    fn add_assign(&mut self, o: Sym) {
        *self = *self + o;
    }
}

impl SubAssign for Sym {
    fn sub_assign(&mut self, o: Sym) {
        *self = *self - o;
    }
}

impl Lane for Sym {
    fn splat(x: f64) -> Sym {
        constant(x)
    }

    fn flip(self, sign: f64) -> Sym {
        self * constant(sign)
    }
}

impl Field for Sym {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_what_the_constants_decide_and_shares_repeats() {
        let (nodes, out) = record(|| {
            let (x, y) = (Sym::input(0), Sym::input(1));
            let one = Sym::splat(1.0);
            let a = x * one + Sym::splat(0.0) * y; // x
            let b = Sym::splat(2.0) * Sym::splat(3.0) * y; // 6 y
            let c = x * y + x * y; // one product, shared
            let d = -(-x); // x
            let e = Sym::splat(0.0) - y; // −y
            [a, b, c, d, e]
        });
        assert_eq!(out[0], Sym(1));
        assert_eq!(out[3], Sym(1));
        let Node::Mul(six, y) = nodes[out[1].0 as usize] else { panic!("a product") };
        assert_eq!(
            (nodes[six as usize], y),
            (Node::Const(6.0f64.to_bits()), 2),
            "6 folded, times y"
        );
        let Node::Add(p, q) = nodes[out[2].0 as usize] else { panic!("a sum") };
        assert_eq!(p, q, "the repeated product is one entry");
        assert_eq!(nodes[out[4].0 as usize], Node::Neg(2));
    }
}
