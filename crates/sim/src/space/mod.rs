//! Where the robots are: the raster map, robot ids and memory slots, the robots' columns in
//! grid-cell order, the uniform neighbour grid, exact sums over them, and the instruction sets
//! their SIMD scans run on.

pub mod exact;
pub mod grid;
pub(crate) mod ids;
pub mod neighbours;
pub mod raster;
pub(crate) mod robots;
pub mod simd;
