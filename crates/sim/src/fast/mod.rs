//! The step's speed paths: sensing eight robots of one row of grid cells at once, a SIMD lane
//! each, equal to the robot-by-robot reference to the bit.

pub mod batch;
