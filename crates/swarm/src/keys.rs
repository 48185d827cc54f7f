//! The key expressions of a swarm `<swarm>`, all under `altruist/<swarm>/`:
//!
//! | key | from → to | message |
//! |---|---|---|
//! | `perception/<id>` | world → robot `id` | `Perception` |
//! | `ready/<id>` | robot → world | `Ready` |
//! | `go` | world → robots | `Go` |
//! | `signal/<cx>/<cy>/<id>` | robot → robots hearing cell `(cx, cy)` | `Signal` |
//! | `command/<id>` | robot → world | `Command` |
//! | `stop` | world → robots | `Stop` |
//!
//! The signal cells are the simulator's signal grid (cells of the signal range): a robot
//! subscribes to `signal/<cx>/<cy>/*` for the cells within its range, never to the whole swarm.

/// The keys of one swarm.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Keys {
    root: String,
}

impl Keys {
    /// The keys of swarm `swarm` (one key chunk: no `/`, `*`, `$`, `?` or `#`).
    pub fn new(swarm: &str) -> Keys {
        Keys { root: format!("altruist/{swarm}") }
    }

    /// Whether `swarm` is one key chunk Zenoh accepts.
    pub fn valid_swarm(swarm: &str) -> bool {
        !swarm.is_empty() && !swarm.contains(['/', '*', '$', '?', '#'])
    }

    /// Robot `id`'s perception.
    pub fn perception(&self, id: u32) -> String {
        format!("{}/perception/{id}", self.root)
    }
    /// Robot `id`'s ready.
    pub fn ready(&self, id: u32) -> String {
        format!("{}/ready/{id}", self.root)
    }
    /// Every robot's ready.
    pub fn all_ready(&self) -> String {
        format!("{}/ready/*", self.root)
    }
    /// The go of each step.
    pub fn go(&self) -> String {
        format!("{}/go", self.root)
    }
    /// The end of the run.
    pub fn stop(&self) -> String {
        format!("{}/stop", self.root)
    }
    /// Robot `id`'s signal, in cell `(cx, cy)`.
    pub fn signal(&self, (cx, cy): (u32, u32), id: u32) -> String {
        format!("{}/signal/{cx}/{cy}/{id}", self.root)
    }
    /// Every signal of cell `(cx, cy)`.
    pub fn signal_cell(&self, (cx, cy): (u32, u32)) -> String {
        format!("{}/signal/{cx}/{cy}/*", self.root)
    }
    /// Every signal (for a viewer; robots never subscribe to it).
    pub fn all_signals(&self) -> String {
        format!("{}/signal/**", self.root)
    }
    /// Robot `id`'s command.
    pub fn command(&self, id: u32) -> String {
        format!("{}/command/{id}", self.root)
    }
    /// Every robot's command.
    pub fn all_commands(&self) -> String {
        format!("{}/command/*", self.root)
    }
}
