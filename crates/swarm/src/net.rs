//! Zenoh sessions on explicit endpoints: no multicast scouting and no gossip, so nothing is
//! looked for beyond the endpoints given. The world listens and routes (`router` mode, inside its
//! own process: no zenohd); robots are its clients, so every message passes through the world's
//! session, in the order each link carries it. A client started before the world keeps trying to
//! reach it for the wait it is given, so the order in which processes start does not matter.

use std::time::Duration;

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

/// The first pause between a client's tries to reach the world; it doubles up to
/// [`RETRY_MAX`].
pub const RETRY_FIRST: Duration = Duration::from_millis(50);
/// The longest pause between a client's tries.
pub const RETRY_MAX: Duration = Duration::from_secs(1);

/// The configuration of a session of `role` on `endpoints` (e.g. `tcp/127.0.0.1:7447`). A robot
/// (any connecting session) keeps trying to reach the world for `wait` (zero: one try), pausing
/// [`RETRY_FIRST`] and then twice as long each time up to [`RETRY_MAX`]; the world listens and
/// does not wait.
pub fn config(role: Role, endpoints: &[String], wait: Duration) -> Result<Config, SwarmError> {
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
            // Whole milliseconds, rounded up: a wait above zero is never a single try.
            let wait_ms = wait.as_nanos().div_ceil(1_000_000).min(i64::MAX as u128);
            set(&mut c, "connect/timeout_ms", &wait_ms.to_string())?;
            let retry = format!(
                "{{period_init_ms: {}, period_max_ms: {}, period_increase_factor: 2.0}}",
                RETRY_FIRST.as_millis(),
                RETRY_MAX.as_millis()
            );
            set(&mut c, "connect/retry", &retry)?;
        }
    }
    set(&mut c, "scouting/multicast/enabled", "false")?;
    set(&mut c, "scouting/gossip/enabled", "false")?;
    Ok(c)
}

/// Opens a session of `role` on `endpoints`: a robot's returns once it has reached the world, or
/// fails after `wait` (see [`config`]).
pub fn open(role: Role, endpoints: &[String], wait: Duration) -> Result<zenoh::Session, SwarmError> {
    zenoh::open(config(role, endpoints, wait)?).wait().map_err(SwarmError::zenoh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn endpoints() -> Vec<String> {
        vec!["tcp/127.0.0.1:7447".to_string()]
    }

    #[test]
    fn a_robot_keeps_trying_for_its_wait_from_fifty_milliseconds_doubling_to_one_second() {
        let c = config(Role::Robot, &endpoints(), Duration::from_millis(2500)).expect("config");
        assert_eq!(c.get_json("mode").expect("mode"), "\"client\"");
        assert_eq!(c.get_json("connect/timeout_ms").expect("timeout"), "2500");
        let retry: serde_json::Value =
            serde_json::from_str(&c.get_json("connect/retry").expect("retry")).expect("json");
        assert_eq!(
            retry,
            serde_json::json!({"period_init_ms": 50, "period_max_ms": 1000, "period_increase_factor": 2.0}),
        );
    }

    #[test]
    fn no_wait_is_one_try_and_a_wait_under_a_millisecond_is_one_millisecond() {
        let once = config(Role::Robot, &endpoints(), Duration::ZERO).expect("config");
        assert_eq!(once.get_json("connect/timeout_ms").expect("timeout"), "0");
        let short = config(Role::Robot, &endpoints(), Duration::from_micros(10)).expect("config");
        assert_eq!(short.get_json("connect/timeout_ms").expect("timeout"), "1");
    }

    #[test]
    fn the_world_listens_on_the_endpoints_and_connects_to_none() {
        let c = config(Role::World, &endpoints(), Duration::from_secs(5)).expect("config");
        assert_eq!(c.get_json("mode").expect("mode"), "\"router\"");
        assert_eq!(c.get_json("listen/endpoints").expect("listen"), "[\"tcp/127.0.0.1:7447\"]");
        assert_eq!(c.get_json("connect/endpoints").expect("connect"), "[]");
    }

    #[test]
    fn an_endpoint_without_a_protocol_or_a_port_is_refused() {
        for bad in ["127.0.0.1:7447", "quic/127.0.0.1:7447", "tcp/localhost"] {
            let e = config(Role::Robot, &[bad.to_string()], Duration::ZERO).expect_err(bad);
            assert!(e.to_string().contains(bad), "{e}");
        }
    }
}
