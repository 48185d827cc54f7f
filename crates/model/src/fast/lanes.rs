//! Lanes: the model's arithmetic written once for one robot (`f32`, masks as `bool`) and for eight
//! at a time (`f32x8`, masks as all-bits-set lanes), so that a SIMD caller gets the scalar
//! functions' results to the bit.
//!
//! Every operation of [`Lane`] is one IEEE operation per lane (no fused multiply-add, no
//! approximate reciprocal), and a select takes one value or the other, so the same sequence of
//! operations gives the same bits in each lane as in the scalar code.
//!
//! ```
//! use altruist_model::fast::lanes::{Lane, f32x8};
//!
//! fn relu<L: Lane>(x: L) -> L {
//!     L::select(x.lt(L::splat(0.0)), L::splat(0.0), x)
//! }
//! assert_eq!(relu(-2.0f32), 0.0);
//! let v = relu(f32x8::from([-2.0, 3.0, 0.5, -0.1, 0.0, 9.0, -7.0, 1.0]));
//! assert_eq!(v.to_array(), [0.0, 3.0, 0.5, 0.0, 0.0, 9.0, 0.0, 1.0]);
//! ```

use core::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

pub use wide::f32x8;
use wide::{CmpEq, CmpGe, CmpGt, CmpLe, CmpLt};

/// Robots in one SIMD batch.
pub const LANES: usize = 8;

/// The lane index, `[0, 1, …, 7]`, as floats (to mask the lanes past the end of a batch).
pub const LANE_INDEX: [f32; LANES] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];

/// One robot's number (`f32`) or eight robots' (`f32x8`).
pub trait Lane:
    Copy + core::fmt::Debug + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// A condition in each lane: `bool`, or a lane with all bits set for true.
    type Mask: Copy
        + core::fmt::Debug
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;

    /// `v` in every lane.
    fn splat(v: f32) -> Self;
    /// `b` in every lane.
    fn mask(b: bool) -> Self::Mask;
    /// `self < other`.
    fn lt(self, other: Self) -> Self::Mask;
    /// `self <= other`.
    fn le(self, other: Self) -> Self::Mask;
    /// `self > other`.
    fn gt(self, other: Self) -> Self::Mask;
    /// `self >= other`.
    fn ge(self, other: Self) -> Self::Mask;
    /// `self == other`.
    fn eq(self, other: Self) -> Self::Mask;
    /// `if mask { t } else { f }`, lane by lane.
    fn select(mask: Self::Mask, t: Self, f: Self) -> Self;
    /// The correctly rounded square root.
    fn sqrt(self) -> Self;
    /// Whether `mask` holds in some lane.
    fn any(mask: Self::Mask) -> bool;

    /// `f32::clamp` (for values that are not NaN): below `low` gives `low`, above `high` gives `high`.
    #[inline(always)]
    fn clamp(self, low: Self, high: Self) -> Self {
        let raised = Self::select(self.lt(low), low, self);
        Self::select(raised.gt(high), high, raised)
    }

    /// `!mask`.
    #[inline(always)]
    fn not(mask: Self::Mask) -> Self::Mask {
        !mask
    }

    /// `if mask { t } else { f }` for masks.
    #[inline(always)]
    fn select_mask(mask: Self::Mask, t: Self::Mask, f: Self::Mask) -> Self::Mask {
        (mask & t) | (!mask & f)
    }
}

impl Lane for f32 {
    type Mask = bool;

    #[inline(always)]
    fn splat(v: f32) -> f32 {
        v
    }
    #[inline(always)]
    fn mask(b: bool) -> bool {
        b
    }
    #[inline(always)]
    fn lt(self, other: f32) -> bool {
        self < other
    }
    #[inline(always)]
    fn le(self, other: f32) -> bool {
        self <= other
    }
    #[inline(always)]
    fn gt(self, other: f32) -> bool {
        self > other
    }
    #[inline(always)]
    fn ge(self, other: f32) -> bool {
        self >= other
    }
    #[inline(always)]
    fn eq(self, other: f32) -> bool {
        self == other
    }
    #[inline(always)]
    fn select(mask: bool, t: f32, f: f32) -> f32 {
        if mask { t } else { f }
    }
    #[inline(always)]
    fn sqrt(self) -> f32 {
        // glam's own `length` (with its `libm` feature) is libm's correctly rounded `sqrtf`.
        libm::sqrtf(self)
    }
    #[inline(always)]
    fn any(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn select_mask(mask: bool, t: bool, f: bool) -> bool {
        if mask { t } else { f }
    }
}

impl Lane for f32x8 {
    type Mask = f32x8;

    #[inline(always)]
    fn splat(v: f32) -> f32x8 {
        f32x8::splat(v)
    }
    #[inline(always)]
    fn mask(b: bool) -> f32x8 {
        if b { f32x8::splat(0.0).cmp_eq(f32x8::splat(0.0)) } else { f32x8::splat(0.0) }
    }
    #[inline(always)]
    fn lt(self, other: f32x8) -> f32x8 {
        self.cmp_lt(other)
    }
    #[inline(always)]
    fn le(self, other: f32x8) -> f32x8 {
        self.cmp_le(other)
    }
    #[inline(always)]
    fn gt(self, other: f32x8) -> f32x8 {
        self.cmp_gt(other)
    }
    #[inline(always)]
    fn ge(self, other: f32x8) -> f32x8 {
        self.cmp_ge(other)
    }
    #[inline(always)]
    fn eq(self, other: f32x8) -> f32x8 {
        self.cmp_eq(other)
    }
    #[inline(always)]
    fn select(mask: f32x8, t: f32x8, f: f32x8) -> f32x8 {
        mask.blend(t, f)
    }
    #[inline(always)]
    fn sqrt(self) -> f32x8 {
        f32x8::sqrt(self)
    }
    #[inline(always)]
    fn any(mask: f32x8) -> bool {
        mask.move_mask() != 0
    }
}

/// A 2-D vector in lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec2Lanes<L> {
    /// `x` in each lane.
    pub x: L,
    /// `y` in each lane.
    pub y: L,
}

impl<L: Lane> Vec2Lanes<L> {
    /// `(x, y)`.
    #[inline(always)]
    pub fn new(x: L, y: L) -> Self {
        Vec2Lanes { x, y }
    }

    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        Vec2Lanes { x: L::splat(0.0), y: L::splat(0.0) }
    }

    /// `x·x + y·y`, as glam's `length_squared`.
    #[inline(always)]
    pub fn length_squared(self) -> L {
        self.x * self.x + self.y * self.y
    }

    /// As glam's `length`.
    #[inline(always)]
    pub fn length(self) -> L {
        self.length_squared().sqrt()
    }

    /// As glam's `normalize_or_zero`: times `1 / length` when that is finite and positive, else zero.
    #[inline(always)]
    pub fn normalize_or_zero(self) -> Self {
        let rcp = L::splat(1.0) / self.length();
        let usable = rcp.gt(L::splat(0.0)) & rcp.lt(L::splat(f32::INFINITY));
        let zero = L::splat(0.0);
        Vec2Lanes { x: L::select(usable, self.x * rcp, zero), y: L::select(usable, self.y * rcp, zero) }
    }

    /// As glam's `clamp_length_max`: `max · (v / |v|)` when `|v|² > max²`, else `v`.
    #[inline(always)]
    pub fn clamp_length_max(self, max: f32) -> Self {
        let length_squared = self.length_squared();
        let long = length_squared.gt(L::splat(max * max));
        let (length, max) = (length_squared.sqrt(), L::splat(max));
        Vec2Lanes {
            x: L::select(long, max * (self.x / length), self.x),
            y: L::select(long, max * (self.y / length), self.y),
        }
    }

    /// `v · k` in every lane.
    #[inline(always)]
    pub fn scale(self, k: L) -> Self {
        Vec2Lanes { x: self.x * k, y: self.y * k }
    }

    /// `self + other`.
    #[inline(always)]
    pub fn plus(self, other: Self) -> Self {
        Vec2Lanes { x: self.x + other.x, y: self.y + other.y }
    }

    /// `if mask { t } else { f }`, lane by lane.
    #[inline(always)]
    pub fn select(mask: L::Mask, t: Self, f: Self) -> Self {
        Vec2Lanes { x: L::select(mask, t.x, f.x), y: L::select(mask, t.y, f.y) }
    }
}

impl Vec2Lanes<f32x8> {
    /// Lane `lane`'s vector.
    #[inline(always)]
    pub fn lane(&self, lane: usize) -> glam::Vec2 {
        glam::Vec2::new(self.x.as_array_ref()[lane], self.y.as_array_ref()[lane])
    }
}

impl From<glam::Vec2> for Vec2Lanes<f32> {
    #[inline(always)]
    fn from(v: glam::Vec2) -> Self {
        Vec2Lanes { x: v.x, y: v.y }
    }
}

impl From<Vec2Lanes<f32>> for glam::Vec2 {
    #[inline(always)]
    fn from(v: Vec2Lanes<f32>) -> Self {
        glam::Vec2::new(v.x, v.y)
    }
}

/// The lanes of `mask` that are true, as bits (lane `l` is bit `l`).
#[inline(always)]
pub fn mask_bits(mask: f32x8) -> u32 {
    mask.move_mask() as u32
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn lanes(v: [f32; LANES]) -> f32x8 {
        f32x8::from(v)
    }

    proptest! {
        /// Every operation gives, lane by lane, the scalar operation's bits.
        #[test]
        fn each_lane_is_the_scalar_operation(
            a in prop::array::uniform8(-1e3f32..1e3),
            b in prop::array::uniform8(-1e3f32..1e3),
        ) {
            let (va, vb) = (lanes(a), lanes(b));
            let v = Vec2Lanes::new(va, vb);
            let clamped = va.clamp(f32x8::splat(-1.0), f32x8::splat(1.0));
            let picked = f32x8::select(va.lt(vb), va * vb, va - vb);
            let unit = v.normalize_or_zero();
            let length = v.length();
            // Under, near and over a length of one (the inputs reach 1.4e3).
            let (short, long) = (v.clamp_length_max(1.0), v.clamp_length_max(700.0));
            for l in 0..LANES {
                let s = glam::Vec2::new(a[l], b[l]);
                prop_assert_eq!(clamped.to_array()[l].to_bits(), a[l].clamp(-1.0, 1.0).to_bits());
                let want = if a[l] < b[l] { a[l] * b[l] } else { a[l] - b[l] };
                prop_assert_eq!(picked.to_array()[l].to_bits(), want.to_bits());
                prop_assert_eq!(unit.lane(l), s.normalize_or_zero());
                prop_assert_eq!(length.to_array()[l].to_bits(), s.length().to_bits());
                let scalar = Vec2Lanes::<f32>::from(s).normalize_or_zero();
                prop_assert_eq!(glam::Vec2::from(scalar), s.normalize_or_zero());
                for (got, max) in [(short, 1.0), (long, 700.0)] {
                    let want = s.clamp_length_max(max);
                    prop_assert_eq!((got.lane(l).x.to_bits(), got.lane(l).y.to_bits()), (want.x.to_bits(), want.y.to_bits()));
                }
            }
            prop_assert_eq!(mask_bits(va.lt(vb)), (0..LANES).filter(|&l| a[l] < b[l]).map(|l| 1 << l).sum::<u32>());
        }
    }

    #[test]
    fn clamping_in_lanes_shortens_only_the_long_vectors() {
        let v = Vec2Lanes::new(
            f32x8::from([3.0, 0.6, 0.0, -0.0, 1.0, 0.0, -6.0, 0.3]),
            f32x8::from([4.0, 0.8, 0.0, 0.0, 0.0, 2.0, -8.0, 0.4]),
        );
        let c = v.clamp_length_max(1.0);
        // (3, 4) has length 5: (0.6, 0.8); (0.6, 0.8) and (1, 0) are not longer than one.
        assert_eq!(c.lane(0), glam::Vec2::new(0.6, 0.8));
        assert_eq!(c.lane(1), glam::Vec2::new(0.6, 0.8));
        assert_eq!(c.lane(4), glam::Vec2::X);
        assert_eq!(c.lane(5), glam::Vec2::Y);
        assert_eq!(c.lane(6), glam::Vec2::new(-0.6, -0.8));
        assert_eq!(c.lane(7), glam::Vec2::new(0.3, 0.4));
        assert_eq!((c.lane(2), c.lane(3).x.to_bits()), (glam::Vec2::ZERO, (-0.0f32).to_bits()));
    }

    #[test]
    fn the_zero_vector_normalizes_to_zero_in_lanes() {
        let z = Vec2Lanes::<f32x8>::zero().normalize_or_zero();
        assert_eq!(z.x.to_array(), [0.0; LANES]);
        assert!(mask_bits(<f32x8 as Lane>::mask(true)) == 0xff && mask_bits(<f32x8 as Lane>::mask(false)) == 0);
    }
}
