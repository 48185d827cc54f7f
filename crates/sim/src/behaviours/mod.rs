//! The kinds of robot the simulator brings: the extractor robots of §4.1, and the frames a run of
//! them records.

pub mod extractor;
pub mod frame;
