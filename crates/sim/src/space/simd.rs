//! The instruction sets the batch scan runs on, chosen at run time.
//!
//! [`SimdPath::detect`] picks the widest the CPU has, once, when a simulation is built;
//! [`crate::Simulation::set_simd_path`] forces one. Every path computes the same IEEE operations
//! (add, subtract, multiply, divide, compare, bitwise and) on eight `f32` lanes in the same
//! order, and none fuses a multiply and an add, so every path gives the same results to the bit:
//!
//! - [`Portable`] (`off`): eight-element arrays, element by element (the compiler may still
//!   vectorise them for the build's baseline);
//! - [`Sse2`] (`sse2`): `wide::f32x8`, the build's baseline vectors (two SSE2 registers on
//!   x86-64, NEON on aarch64);
//! - [`Avx2`] (`avx2`, x86-64 only): one 256-bit AVX register, through `pulp`'s `V3` token, which
//!   proves the CPU has AVX2 and runs the scan compiled for it.
//!
//! A behaviour's [`Batches::sense_batch`](crate::fast::Batches::sense_batch) is generic over the
//! [`Isa`] and computes on [`F32x8`] values, whose operators each path implements.

use std::fmt;
use std::ops::{Add, AddAssign, BitAnd, Div, Mul, Sub};
use std::str::FromStr;

use wide::{CmpLe, f32x8};

/// The batch scan's instruction set. (default: the widest the CPU has, [`SimdPath::detect`])
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SimdPath {
    /// No explicit vectors: eight-element arrays ([`Portable`]).
    Off,
    /// The build's baseline vectors: SSE2 on x86-64 ([`Sse2`]).
    Sse2,
    /// AVX2, where the CPU has it ([`Avx2`]).
    Avx2,
}

/// A path this build or this CPU cannot run.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SimdError {
    /// Not a path's name.
    #[error("unknown SIMD path `{0}`: expected off, sse2 or avx2")]
    Unknown(String),
    /// A path the simulator does not have.
    #[error("SIMD path `{0}` is not built: the batch scan has off, sse2 and avx2")]
    NotBuilt(String),
    /// The CPU (or this build's target) lacks its instructions.
    #[error("this CPU has no {0}: the paths it can run are {1}")]
    Unavailable(SimdPath, String),
}

impl SimdPath {
    /// Every path, narrowest first.
    pub const ALL: [SimdPath; 3] = [SimdPath::Off, SimdPath::Sse2, SimdPath::Avx2];

    /// The widest path the CPU running this has.
    pub fn detect() -> SimdPath {
        if SimdPath::Avx2.is_available() { SimdPath::Avx2 } else { SimdPath::Sse2 }
    }

    /// Whether this CPU can run the path.
    pub fn is_available(self) -> bool {
        match self {
            SimdPath::Off | SimdPath::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => pulp::x86::V3::is_available(),
            #[cfg(not(target_arch = "x86_64"))]
            SimdPath::Avx2 => false,
        }
    }

    /// The paths this CPU can run, narrowest first.
    pub fn available() -> impl Iterator<Item = SimdPath> {
        SimdPath::ALL.into_iter().filter(|p| p.is_available())
    }

    /// The path, if this CPU can run it.
    pub fn checked(self) -> Result<SimdPath, SimdError> {
        if self.is_available() {
            return Ok(self);
        }
        let names: Vec<String> = SimdPath::available().map(|p| p.to_string()).collect();
        Err(SimdError::Unavailable(self, names.join(", ")))
    }

    /// Runs `op` in lanes of this path's instruction set: for `avx2`, inside a function compiled
    /// for AVX2, into which `op` (marked `#[inline(always)]`) and what it inlines are compiled.
    /// A path the CPU lacks (never chosen: [`SimdPath::checked`]) runs on the baseline.
    #[inline(always)]
    pub fn dispatch<Op: OnIsa>(self, op: Op) -> Op::Output {
        match self {
            SimdPath::Off => op.run(Portable),
            SimdPath::Sse2 => op.run(Sse2),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => match pulp::x86::V3::try_new() {
                Some(v3) => v3.vectorize(
                    #[inline(always)]
                    || op.run(Avx2(v3)),
                ),
                None => op.run(Sse2),
            },
            #[cfg(not(target_arch = "x86_64"))]
            SimdPath::Avx2 => op.run(Sse2),
        }
    }

    /// Its name, as `--simd` spells it.
    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Off => "off",
            SimdPath::Sse2 => "sse2",
            SimdPath::Avx2 => "avx2",
        }
    }
}

impl fmt::Display for SimdPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SimdPath {
    type Err = SimdError;

    fn from_str(s: &str) -> Result<SimdPath, SimdError> {
        match s {
            "off" => Ok(SimdPath::Off),
            "sse2" => Ok(SimdPath::Sse2),
            "avx2" => Ok(SimdPath::Avx2),
            "avx512" | "avx-512" | "neon" => Err(SimdError::NotBuilt(s.to_owned())),
            _ => Err(SimdError::Unknown(s.to_owned())),
        }
    }
}

/// Work generic over the instruction set of its lanes, run by [`SimdPath::dispatch`].
pub trait OnIsa {
    /// What it returns.
    type Output;
    /// Runs in lanes of `isa`; mark it `#[inline(always)]`.
    fn run<K: Isa>(self, isa: K) -> Self::Output;
}

/// An instruction set for eight `f32` lanes: a zero-sized token whose existence proves the CPU
/// can run it. Masks are lanes with every bit set (true) or none (false).
pub trait Isa: Copy + Send + Sync + fmt::Debug {
    /// Eight lanes.
    type F32: Copy + fmt::Debug;
    /// Every lane `v`.
    fn splat(self, v: f32) -> Self::F32;
    /// Lane `l` from `a[l]`.
    fn load(self, a: [f32; 8]) -> Self::F32;
    /// The lanes as an array.
    fn store(self, v: Self::F32) -> [f32; 8];
    /// `a + b` by lanes.
    fn add(self, a: Self::F32, b: Self::F32) -> Self::F32;
    /// `a − b` by lanes.
    fn sub(self, a: Self::F32, b: Self::F32) -> Self::F32;
    /// `a · b` by lanes.
    fn mul(self, a: Self::F32, b: Self::F32) -> Self::F32;
    /// `a / b` by lanes.
    fn div(self, a: Self::F32, b: Self::F32) -> Self::F32;
    /// The bits of `a` and `b`.
    fn and(self, a: Self::F32, b: Self::F32) -> Self::F32;
    /// All bits set where `a ≤ b` (false where either is NaN).
    fn le(self, a: Self::F32, b: Self::F32) -> Self::F32;
    /// Bit `l` set where lane `l`'s sign bit is.
    fn move_mask(self, a: Self::F32) -> u32;
    /// The bits of `a` minus those of `b`, as 32-bit integers by lanes (wrapping): a mask `b`
    /// adds one to the counts that `a`'s lanes hold ([`Counts`]).
    fn sub_bits(self, a: Self::F32, b: Self::F32) -> Self::F32;
}

/// Eight `u32` counters, held in the bits of eight lanes: one more where a mask is set is one
/// integer subtraction, where a float count takes a mask and an addition.
#[derive(Clone, Copy, Debug)]
pub struct Counts<K: Isa>(F32x8<K>);

impl<K: Isa> Counts<K> {
    /// Every counter zero.
    #[inline(always)]
    pub fn zero(isa: K) -> Self {
        Counts(F32x8::splat(isa, f32::from_bits(0)))
    }

    /// One more in the lanes where `mask` has every bit set (a mask has all bits or none).
    #[inline(always)]
    pub fn add_mask(&mut self, mask: F32x8<K>) {
        let isa = self.0.isa;
        self.0 = F32x8 { v: isa.sub_bits(self.0.v, mask.v), isa };
    }

    /// The counters.
    #[inline(always)]
    pub fn to_array(self) -> [u32; 8] {
        self.0.to_array().map(f32::to_bits)
    }
}

/// Eight `f32` lanes computed on the instruction set `K`, with the arithmetic operators.
#[derive(Clone, Copy, Debug)]
pub struct F32x8<K: Isa> {
    v: K::F32,
    isa: K,
}

impl<K: Isa> F32x8<K> {
    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(isa: K, v: f32) -> Self {
        F32x8 { v: isa.splat(v), isa }
    }

    /// Lane `l` from `a[l]`.
    #[inline(always)]
    pub fn from_array(isa: K, a: [f32; 8]) -> Self {
        F32x8 { v: isa.load(a), isa }
    }

    /// The lanes as an array.
    #[inline(always)]
    pub fn to_array(self) -> [f32; 8] {
        self.isa.store(self.v)
    }

    /// Every lane `v`, on the same instruction set.
    #[inline(always)]
    pub fn splat_like(self, v: f32) -> Self {
        F32x8::splat(self.isa, v)
    }

    /// All bits set where `self ≤ other`.
    #[inline(always)]
    pub fn cmp_le(self, other: Self) -> Self {
        F32x8 { v: self.isa.le(self.v, other.v), isa: self.isa }
    }

    /// Bit `l` set where lane `l`'s sign bit is.
    #[inline(always)]
    pub fn move_mask(self) -> u32 {
        self.isa.move_mask(self.v)
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $op:ident) => {
        impl<K: Isa> $trait for F32x8<K> {
            type Output = F32x8<K>;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                F32x8 { v: self.isa.$op(self.v, rhs.v), isa: self.isa }
            }
        }
    };
}

binary!(Add, add, add);
binary!(Sub, sub, sub);
binary!(Mul, mul, mul);
binary!(Div, div, div);
binary!(BitAnd, bitand, and);

impl<K: Isa> AddAssign for F32x8<K> {
    #[inline(always)]
    fn add_assign(&mut self, rhs: Self) {
        *self = *self + rhs;
    }
}

/// Eight-element arrays, element by element: the `off` path.
#[derive(Clone, Copy, Debug, Default)]
pub struct Portable;

impl Isa for Portable {
    type F32 = [f32; 8];

    #[inline(always)]
    fn splat(self, v: f32) -> [f32; 8] {
        [v; 8]
    }
    #[inline(always)]
    fn load(self, a: [f32; 8]) -> [f32; 8] {
        a
    }
    #[inline(always)]
    fn store(self, v: [f32; 8]) -> [f32; 8] {
        v
    }
    #[inline(always)]
    fn add(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        std::array::from_fn(|l| a[l] + b[l])
    }
    #[inline(always)]
    fn sub(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        std::array::from_fn(|l| a[l] - b[l])
    }
    #[inline(always)]
    fn mul(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        std::array::from_fn(|l| a[l] * b[l])
    }
    #[inline(always)]
    fn div(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        std::array::from_fn(|l| a[l] / b[l])
    }
    #[inline(always)]
    fn and(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        std::array::from_fn(|l| f32::from_bits(a[l].to_bits() & b[l].to_bits()))
    }
    #[inline(always)]
    fn le(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        std::array::from_fn(|l| f32::from_bits(if a[l] <= b[l] { u32::MAX } else { 0 }))
    }
    #[inline(always)]
    fn move_mask(self, a: [f32; 8]) -> u32 {
        (0..8).fold(0, |m, l| m | ((a[l].to_bits() >> 31) << l))
    }
    #[inline(always)]
    fn sub_bits(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        std::array::from_fn(|l| f32::from_bits(a[l].to_bits().wrapping_sub(b[l].to_bits())))
    }
}

/// `wide::f32x8`, the build's baseline vectors: the `sse2` path.
#[derive(Clone, Copy, Debug, Default)]
pub struct Sse2;

impl Isa for Sse2 {
    type F32 = f32x8;

    #[inline(always)]
    fn splat(self, v: f32) -> f32x8 {
        f32x8::splat(v)
    }
    #[inline(always)]
    fn load(self, a: [f32; 8]) -> f32x8 {
        f32x8::from(a)
    }
    #[inline(always)]
    fn store(self, v: f32x8) -> [f32; 8] {
        v.to_array()
    }
    #[inline(always)]
    fn add(self, a: f32x8, b: f32x8) -> f32x8 {
        a + b
    }
    #[inline(always)]
    fn sub(self, a: f32x8, b: f32x8) -> f32x8 {
        a - b
    }
    #[inline(always)]
    fn mul(self, a: f32x8, b: f32x8) -> f32x8 {
        a * b
    }
    #[inline(always)]
    fn div(self, a: f32x8, b: f32x8) -> f32x8 {
        a / b
    }
    #[inline(always)]
    fn and(self, a: f32x8, b: f32x8) -> f32x8 {
        a & b
    }
    #[inline(always)]
    fn le(self, a: f32x8, b: f32x8) -> f32x8 {
        a.cmp_le(b)
    }
    #[inline(always)]
    fn move_mask(self, a: f32x8) -> u32 {
        a.move_mask() as u32
    }
    #[inline(always)]
    fn sub_bits(self, a: f32x8, b: f32x8) -> f32x8 {
        f32x8::from(Portable.sub_bits(a.to_array(), b.to_array()))
    }
}

/// One 256-bit AVX register: the `avx2` path. Only [`SimdPath::dispatch`] makes one, inside the
/// function it compiles for AVX2.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub struct Avx2(pulp::x86::V3);

#[cfg(target_arch = "x86_64")]
impl Isa for Avx2 {
    type F32 = std::arch::x86_64::__m256;

    #[inline(always)]
    fn splat(self, v: f32) -> Self::F32 {
        self.0.avx._mm256_set1_ps(v)
    }
    #[inline(always)]
    fn load(self, a: [f32; 8]) -> Self::F32 {
        pulp::cast(a)
    }
    #[inline(always)]
    fn store(self, v: Self::F32) -> [f32; 8] {
        pulp::cast(v)
    }
    #[inline(always)]
    fn add(self, a: Self::F32, b: Self::F32) -> Self::F32 {
        self.0.avx._mm256_add_ps(a, b)
    }
    #[inline(always)]
    fn sub(self, a: Self::F32, b: Self::F32) -> Self::F32 {
        self.0.avx._mm256_sub_ps(a, b)
    }
    #[inline(always)]
    fn mul(self, a: Self::F32, b: Self::F32) -> Self::F32 {
        self.0.avx._mm256_mul_ps(a, b)
    }
    #[inline(always)]
    fn div(self, a: Self::F32, b: Self::F32) -> Self::F32 {
        self.0.avx._mm256_div_ps(a, b)
    }
    #[inline(always)]
    fn and(self, a: Self::F32, b: Self::F32) -> Self::F32 {
        self.0.avx._mm256_and_ps(a, b)
    }
    #[inline(always)]
    fn le(self, a: Self::F32, b: Self::F32) -> Self::F32 {
        // Ordered, as SSE's `cmpleps`: false where either lane is NaN.
        self.0.avx._mm256_cmp_ps::<{ std::arch::x86_64::_CMP_LE_OQ }>(a, b)
    }
    #[inline(always)]
    fn move_mask(self, a: Self::F32) -> u32 {
        self.0.avx._mm256_movemask_ps(a) as u32
    }
    #[inline(always)]
    fn sub_bits(self, a: Self::F32, b: Self::F32) -> Self::F32 {
        let (avx, avx2) = (self.0.avx, self.0.avx2);
        avx._mm256_castsi256_ps(avx2._mm256_sub_epi32(avx._mm256_castps_si256(a), avx._mm256_castps_si256(b)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Each operation's bits on every path this CPU has.
    fn ops<K: Isa>(isa: K, a: [f32; 8], b: [f32; 8]) -> Vec<u32> {
        let (x, y) = (F32x8::from_array(isa, a), F32x8::from_array(isa, b));
        let mut bits = Vec::new();
        for v in [x + y, x - y, x * y, x / y, x & y, x.cmp_le(y), F32x8::splat(isa, a[3])] {
            bits.extend(v.to_array().map(f32::to_bits));
        }
        bits.extend(isa.store(isa.sub_bits(x.v, y.v)).map(f32::to_bits));
        bits.push(x.move_mask());
        bits.push(x.cmp_le(y).move_mask());
        let mut counts = Counts::zero(isa);
        for _ in 0..3 {
            counts.add_mask(x.cmp_le(y));
        }
        bits.extend(counts.to_array());
        bits
    }

    /// [`ops`] as work for [`SimdPath::dispatch`].
    struct Ops([f32; 8], [f32; 8]);

    impl OnIsa for Ops {
        type Output = Vec<u32>;
        #[inline(always)]
        fn run<K: Isa>(self, isa: K) -> Vec<u32> {
            ops(isa, self.0, self.1)
        }
    }

    fn each_path(a: [f32; 8], b: [f32; 8]) -> Vec<(SimdPath, Vec<u32>)> {
        SimdPath::available().map(|path| (path, path.dispatch(Ops(a, b)))).collect()
    }

    fn lane() -> impl Strategy<Value = f32> {
        prop_oneof![
            any::<f32>(),
            -100.0f32..100.0,
            Just(0.0),
            Just(-0.0),
            Just(f32::NAN),
            Just(f32::INFINITY),
            Just(f32::MIN_POSITIVE / 4.0),
        ]
    }

    proptest! {
        #[test]
        fn every_path_gives_every_operation_the_same_bits(
            a in proptest::array::uniform8(lane()),
            b in proptest::array::uniform8(lane()),
        ) {
            let paths = each_path(a, b);
            for (path, bits) in &paths[1..] {
                prop_assert_eq!(bits, &paths[0].1, "{} against off", path);
            }
        }
    }

    #[test]
    fn counts_add_one_where_a_mask_is_set_on_every_path() {
        // Lanes 0, 2, 5 and 7 are ≤ 1 (lane 6 is NaN: never).
        let a = [0.5, 2.0, 1.0, 3.0, f32::INFINITY, -4.0, f32::NAN, 0.0];
        let b = [1.0; 8];
        for (path, bits) in each_path(a, b) {
            let counts = &bits[bits.len() - 8..];
            assert_eq!(counts, [3, 0, 3, 0, 0, 3, 0, 3], "path {path}");
            // `a − b` as integers: 0.5 − 1.0 in bits is 0x3F00_0000 − 0x3F80_0000, wrapping.
            let sub = &bits[bits.len() - 8 - 2 - 8..bits.len() - 8 - 2];
            assert_eq!(sub[0], 0x3F00_0000u32.wrapping_sub(0x3F80_0000), "path {path}");
            assert_eq!(sub[1], 0x4000_0000 - 0x3F80_0000, "path {path}");
        }
    }

    #[test]
    fn the_names_parse_back_and_unbuilt_paths_say_so() {
        for p in SimdPath::ALL {
            assert_eq!(p.name().parse::<SimdPath>(), Ok(p));
        }
        assert_eq!("avx512".parse::<SimdPath>(), Err(SimdError::NotBuilt("avx512".into())));
        assert!(matches!("sse4".parse::<SimdPath>(), Err(SimdError::Unknown(_))));
        assert!(SimdPath::detect().is_available());
        assert_eq!(SimdPath::detect() == SimdPath::Avx2, SimdPath::Avx2.is_available());
    }
}
