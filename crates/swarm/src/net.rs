//! Zenoh sessions on explicit endpoints: no multicast scouting and no gossip, so nothing is
//! looked for beyond the endpoints given. The world listens and routes (`router` mode, inside its
//! own process: no zenohd); robots are its clients, so every message passes through the world's
//! session, in the order each link carries it.

use zenoh::Wait;
use zenoh::config::Config;

use crate::SwarmError;

/// Whether the session listens and routes (the world) or connects (a robot).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The world: router mode, listens on the endpoints.
    World,
    /// A robot: client mode, connects to the endpoints.
    Robot,
}

/// The configuration of a session of `role` on `endpoints` (e.g. `tcp/127.0.0.1:7447`).
pub fn config(role: Role, endpoints: &[String]) -> Result<Config, SwarmError> {
    for e in endpoints {
        let ok = e.split_once('/').is_some_and(|(proto, addr)| matches!(proto, "tcp" | "udp") && addr.contains(':'));
        if !ok {
            return Err(SwarmError::Endpoint {
                endpoint: e.clone(),
                reason: "expected tcp/HOST:PORT or udp/HOST:PORT".into(),
            });
        }
    }
    let list = serde_json::to_string(endpoints).map_err(SwarmError::zenoh)?;
    let mut c = Config::default();
    let set = |c: &mut Config, k: &str, v: &str| c.insert_json5(k, v).map_err(SwarmError::zenoh);
    match role {
        Role::World => {
            set(&mut c, "mode", "\"router\"")?;
            set(&mut c, "listen/endpoints", &list)?;
        }
        Role::Robot => {
            set(&mut c, "mode", "\"client\"")?;
            set(&mut c, "connect/endpoints", &list)?;
        }
    }
    set(&mut c, "scouting/multicast/enabled", "false")?;
    set(&mut c, "scouting/gossip/enabled", "false")?;
    Ok(c)
}

/// Opens a session of `role` on `endpoints`.
pub fn open(role: Role, endpoints: &[String]) -> Result<zenoh::Session, SwarmError> {
    zenoh::open(config(role, endpoints)?).wait().map_err(SwarmError::zenoh)
}
