//! A small abstraction over glam's `Vec3` and `DVec3`, so that the accumulation
//! methods run in either precision from one source.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

use glam::{DVec3, Vec2, Vec3};

/// The scalar of a [`Vector`].
pub(crate) trait Real:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    const ZERO: Self;
    const ONE: Self;
    fn from_f32(x: f32) -> Self;
    fn is_finite(self) -> bool;
    fn acos_clamped(self) -> Self;
}

/// A 3-vector in the precision of its [`Real`].
pub(crate) trait Vector:
    Copy + Add<Output = Self> + Sub<Output = Self> + AddAssign + Mul<<Self as Vector>::S, Output = Self>
{
    type S: Real;
    const ZERO: Self;
    fn from_vec3(v: Vec3) -> Self;
    fn to_vec3(self) -> Vec3;
    fn dot(self, o: Self) -> Self::S;
    fn cross(self, o: Self) -> Self;
    fn length(self) -> Self::S;
    fn normalize_or_zero(self) -> Self;
    fn is_finite(self) -> bool;
}

macro_rules! impl_real {
    ($t:ty) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            #[inline]
            fn from_f32(x: f32) -> Self {
                x as $t
            }
            #[inline]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline]
            fn acos_clamped(self) -> Self {
                self.clamp(-1.0, 1.0).acos()
            }
        }
    };
}
impl_real!(f32);
impl_real!(f64);

macro_rules! impl_vector {
    ($v:ty, $s:ty, $from:expr, $to:expr) => {
        impl Vector for $v {
            type S = $s;
            const ZERO: Self = <$v>::ZERO;
            #[inline]
            fn from_vec3(v: Vec3) -> Self {
                $from(v)
            }
            #[inline]
            fn to_vec3(self) -> Vec3 {
                $to(self)
            }
            #[inline]
            fn dot(self, o: Self) -> $s {
                <$v>::dot(self, o)
            }
            #[inline]
            fn cross(self, o: Self) -> Self {
                <$v>::cross(self, o)
            }
            #[inline]
            fn length(self) -> $s {
                <$v>::length(self)
            }
            #[inline]
            fn normalize_or_zero(self) -> Self {
                <$v>::normalize_or_zero(self)
            }
            #[inline]
            fn is_finite(self) -> bool {
                <$v>::is_finite(self)
            }
        }
    };
}
impl_vector!(Vec3, f32, |v| v, |v| v);
impl_vector!(DVec3, f64, |v: Vec3| v.as_dvec3(), |v: DVec3| v.as_vec3());

/// A UV pair in the precision of `V`.
#[inline]
pub(crate) fn uv<V: Vector>(uv: Vec2) -> [V::S; 2] {
    [V::S::from_f32(uv.x), V::S::from_f32(uv.y)]
}
