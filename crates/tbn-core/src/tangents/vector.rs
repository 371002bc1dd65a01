//! A small abstraction over glam's `Vec3` and `DVec3`, so that the accumulation
//! methods run in either precision from one source.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

use glam::{DVec3, Vec2, Vec3, Vec3A, Vec4};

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
    /// [`Real::acos_clamped`] of every value, in place.
    fn acos_clamped_all(x: &mut [Self]);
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
    /// Where per-vertex sums of this vector are kept: see [`Sums`].
    type Sums: Sums<Self>;
}

/// Per-vertex sums of a [`Vector`]. f32 sums are kept in a `Vec4` per vertex (xyz the sum,
/// w zero), the layout of `TangentFrames::tangents`, so that a method turns its sums into
/// its frames in place; adding in a `Vec4`'s lanes rounds as adding a `Vec3`'s components
/// does, so the sums' bits are the same.
pub(crate) trait Sums<V>: Sized {
    /// `n` zero sums.
    fn zeroed(n: usize) -> Self;
    /// Adds `x` to vertex `v`'s sum.
    fn add(&mut self, v: usize, x: V);
    /// Vertex `v`'s sum.
    fn get(&self, v: usize) -> V;
    /// Brings vertex `v`'s sum into the caches ahead of an [`Sums::add`]
    /// ([`super::cpu::prefetch_at`]).
    fn prefetch(&self, v: usize);
}

/// [`Sums`] of an f32 vector type in a `Vec<Vec4>` (xyz the sum, w zero), read back as
/// that type by `$get`.
macro_rules! impl_vec4_sums {
    ($v:ty, $get:expr) => {
        impl Sums<$v> for Vec<Vec4> {
            #[inline]
            fn zeroed(n: usize) -> Self {
                vec![Vec4::ZERO; n]
            }
            #[inline(always)]
            fn add(&mut self, v: usize, x: $v) {
                self[v] += x.extend(0.0);
            }
            #[inline(always)]
            fn get(&self, v: usize) -> $v {
                $get(self[v])
            }
            #[inline(always)]
            fn prefetch(&self, v: usize) {
                super::cpu::prefetch_at(self, v);
            }
        }
    };
}
impl_vec4_sums!(Vec3, Vec4::truncate);
impl_vec4_sums!(Vec3A, Vec3A::from_vec4);

impl Sums<DVec3> for Vec<DVec3> {
    #[inline]
    fn zeroed(n: usize) -> Self {
        vec![DVec3::ZERO; n]
    }
    #[inline(always)]
    fn add(&mut self, v: usize, x: DVec3) {
        self[v] += x;
    }
    #[inline(always)]
    fn get(&self, v: usize) -> DVec3 {
        self[v]
    }
    #[inline(always)]
    fn prefetch(&self, v: usize) {
        super::cpu::prefetch_at(self, v);
    }
}

macro_rules! impl_real {
    ($t:ty, $all:expr) => {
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
            #[inline]
            fn acos_clamped_all(x: &mut [Self]) {
                $all(x)
            }
        }
    };
}
// f32: the vectorised arccosine (within 1.4e-7 relative, see `lanes::acos_clamped`);
// f64, the precision users pick for accuracy: the C library's.
impl_real!(f32, super::lanes::acos_clamped);
impl_real!(f64, |x: &mut [f64]| x
    .iter_mut()
    .for_each(|x| *x = x.acos_clamped()));

macro_rules! impl_vector {
    ($v:ty, $s:ty, $sums:ty, $from:expr, $to:expr) => {
        impl Vector for $v {
            type S = $s;
            type Sums = $sums;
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
impl_vector!(Vec3, f32, Vec<Vec4>, |v| v, |v| v);
impl_vector!(Vec3A, f32, Vec<Vec4>, Vec3A::from, Vec3::from);
impl_vector!(
    DVec3,
    f64,
    Vec<DVec3>,
    |v: Vec3| v.as_dvec3(),
    |v: DVec3| v.as_vec3()
);

/// A UV pair in the precision of `V`.
#[inline]
pub(crate) fn uv<V: Vector>(uv: Vec2) -> [V::S; 2] {
    [V::S::from_f32(uv.x), V::S::from_f32(uv.y)]
}
