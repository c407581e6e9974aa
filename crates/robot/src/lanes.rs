//! The number type of the specialised dynamics: one state ([`f64`]) or four states side by side
//! ([`F4`], one state per lane), so that one generic kernel serves both the single call and
//! the batched one.
//!
//! `F4`'s operations are the lane-wise IEEE operations in the same order as the scalar ones
//! (no fused multiply–add is formed), so every lane of a batched evaluation equals, bit for
//! bit, the single evaluation of its state. Built inside a function compiled for AVX2 (chosen
//! at run time), the lane-wise arithmetic becomes 256-bit vector instructions.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// What the generic kernels need of a number: the four operations and constants.
pub(crate) trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
{
    /// A constant in every lane.
    fn splat(x: f64) -> Self;

    /// `self · sign` for a `sign` of ±1, to the bit (NaN aside): a product for one number, the
    /// sign bits flipped for four (a flip is quicker than a product on a vector; moving a
    /// single number to the integer unit and back is not).
    fn flip(self, sign: f64) -> Self;
}

impl Lane for f64 {
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }

    #[inline(always)]
    fn flip(self, sign: f64) -> f64 {
        self * sign
    }
}

/// A [`Lane`] that also divides: what the ABA needs (one `f64`, or a traced symbol).
pub(crate) trait Field: Lane + Div<Output = Self> {}

impl Field for f64 {}

/// Four `f64`, one state's value per lane.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct F4(pub(crate) [f64; 4]);

impl Lane for F4 {
    #[inline(always)]
    fn splat(x: f64) -> F4 {
        F4([x; 4])
    }

    #[inline(always)]
    fn flip(self, sign: f64) -> F4 {
        let bits = sign.to_bits() & (1 << 63);
        F4(self.0.map(|x| f64::from_bits(x.to_bits() ^ bits)))
    }
}

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                let (a, b) = (self.0, o.0);
                F4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        let a = self.0;
        F4([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl AddAssign for F4 {
    #[inline(always)]
    fn add_assign(&mut self, o: F4) {
        *self = *self + o;
    }
}

impl SubAssign for F4 {
    #[inline(always)]
    fn sub_assign(&mut self, o: F4) {
        *self = *self - o;
    }
}

/// Whether this processor runs the AVX2 + FMA builds (detected once).
#[cfg(target_arch = "x86_64")]
pub(crate) fn avx2() -> bool {
    use std::sync::OnceLock;
    static HAS: OnceLock<bool> = OnceLock::new();
    *HAS.get_or_init(|| {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_are_the_scalar_operations() {
        let a = F4([1.5, -2.0, 1e-300, f64::MAX]);
        let b = F4([0.1, 3.0, 1e-300, 2.0]);
        for (l, (x, y)) in a.0.iter().zip(b.0).enumerate() {
            assert_eq!((a + b).0[l].to_bits(), (x + y).to_bits());
            assert_eq!((a - b).0[l].to_bits(), (x - y).to_bits());
            assert_eq!((a * b).0[l].to_bits(), (x * y).to_bits());
            assert_eq!((-a).0[l].to_bits(), (-x).to_bits());
        }
        let mut c = a;
        c += b;
        c -= b;
        assert_eq!(c.0[0], (1.5 + 0.1) - 0.1);
        assert_eq!(F4::splat(2.0), F4([2.0; 4]));
    }
}
