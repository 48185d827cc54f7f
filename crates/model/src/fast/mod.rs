//! The model's speed paths: the same arithmetic for eight robots at once, in SIMD lanes, giving
//! each robot what the scalar functions of the parent modules give it alone, to the bit. A reader
//! of the paper can skip this module; each item here names the scalar function it equals, and a
//! proptest checks the two agree.
//!
//! * [`lanes`]: the [`lanes::Lane`] trait over `f32` and `f32x8`, and two-dimensional vectors in lanes.
//! * [`selection`]: Algorithm 1's lines 1–3 over candidates in lanes.
//! * [`motion`]: line 9 in lanes (lines 7 and 8 off).
//! * [`extractor`]: the extractor's candidates (Fig. 4) and explore turn in lanes.

pub mod extractor;
pub mod lanes;
pub mod motion;
pub mod selection;
