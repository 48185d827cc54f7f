//! The two index spaces of the simulator, kept apart by type: a robot's [`RobotId`] is its name for
//! the whole run (frames, signals, generators, priorities); its [`Slot`] is where its data sits in
//! memory now, which changes whenever the robots are re-sorted into grid-cell order.

use serde::{Deserialize, Serialize};

/// A robot's stable id, `0..robots` in start order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct RobotId(pub u32);

/// The memory slot of a robot's data in the simulator's columns (private to the step's layout).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Slot(pub u32);

impl RobotId {
    /// As an index into by-id arrays.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl Slot {
    /// As an index into the columns.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl From<u32> for RobotId {
    fn from(id: u32) -> RobotId {
        RobotId(id)
    }
}

impl From<RobotId> for u32 {
    fn from(id: RobotId) -> u32 {
        id.0
    }
}

impl std::fmt::Display for RobotId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "robot {}", self.0)
    }
}
