//! The two transports of the viewer's protocol give the same bytes: the axum server over a real
//! WebSocket (`altruist-viewer`) and the WebAssembly module's [`Bench`] (here natively) are driven
//! with the same command script, and every message after the first reset — JSON text and binary
//! frames, maps and `Z` grids — is compared byte for byte. Before it, while the server plays on
//! its own clock, the greeting (hello, map, first state) is compared too.

use std::net::SocketAddr;
use std::time::Duration;

use altruist_sim::Scenario;
use altruist_viewer::protocol::FrameHeader;
use altruist_viewer::{ServeConfig, bind};
use altruist_web::{Bench, Caps, Outgoing};
use futures_util::{SinkExt, StreamExt};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream, connect_async};

type Ws = WebSocketStream<MaybeTlsStream<TcpStream>>;

const TIMEOUT: Duration = Duration::from_secs(20);
const ACK: &str = r#"{"cmd":"ack"}"#;

/// A message as the page receives it: text or binary, and its bytes.
#[derive(Debug, PartialEq, Eq)]
enum Seen {
    Text(String),
    Binary(Vec<u8>),
}

impl Seen {
    fn is_frame(&self) -> bool {
        matches!(self, Seen::Binary(b) if b.starts_with(b"ALTF"))
    }
}

async fn server(scenario: Scenario, caps: Caps) -> SocketAddr {
    let mut config = ServeConfig::new(scenario);
    config.port = 0;
    config.caps = caps;
    let server = bind(config).await.expect("bind");
    let addr = server.local_addr();
    tokio::spawn(server.run());
    addr
}

/// The server's next message; a frame is acknowledged, as the page does once it has drawn it.
async fn next(ws: &mut Ws) -> Seen {
    loop {
        let m = tokio::time::timeout(TIMEOUT, ws.next()).await.expect("a message in time").expect("open").expect("ok");
        let seen = match m {
            Message::Text(t) => Seen::Text(t.to_string()),
            Message::Binary(b) => Seen::Binary(b.to_vec()),
            _ => continue,
        };
        if seen.is_frame() {
            ws.send(Message::text(ACK)).await.expect("send");
        }
        return seen;
    }
}

/// Everything the bench has for the page now, frames acknowledged as they come.
fn drain(bench: &mut Bench, now: f64) -> Vec<Seen> {
    let mut seen = Vec::new();
    while let Some(m) = bench.next_message() {
        let m = match m {
            Outgoing::Text(t) => Seen::Text(t),
            Outgoing::Binary(b) => Seen::Binary(b),
        };
        if m.is_frame() {
            bench.command(ACK, now);
        }
        seen.push(m);
    }
    seen
}

fn state_of(seen: &Seen) -> Option<serde_json::Value> {
    match seen {
        Seen::Text(t) => serde_json::from_str::<serde_json::Value>(t).ok().filter(|v| v["type"] == "state"),
        Seen::Binary(_) => None,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_server_and_the_bench_send_the_same_bytes_for_the_same_commands() {
    let scenario = Scenario::builtin("corridor").unwrap();
    let caps = Caps::default();
    let addr = server(scenario.clone(), caps).await;
    let (mut ws, _) = connect_async(format!("ws://{addr}/ws")).await.expect("connect");
    let mut bench = Bench::new(scenario, caps, 0.0).unwrap();

    // The greeting: hello, the map, the first state (both playing at step 0).
    let greeting = drain(&mut bench, 0.0);
    assert!(greeting.len() >= 3, "{greeting:?}");
    for (k, expected) in greeting.iter().take(3).enumerate() {
        let got = next(&mut ws).await;
        assert_eq!(&got, expected, "greeting message {k}");
    }

    // Pause: the server has stepped on its own clock meanwhile, so read up to its paused frame.
    ws.send(Message::text(r#"{"cmd":"pause"}"#)).await.expect("send");
    loop {
        let seen = next(&mut ws).await;
        if let Seen::Binary(b) = &seen
            && let Some(f) = FrameHeader::decode(b)
            && !f.playing
        {
            break;
        }
    }
    bench.command(r#"{"cmd":"pause"}"#, 1.0);
    drain(&mut bench, 1.0);

    let mut corridor = Scenario::builtin("corridor").unwrap();
    corridor.name = "my-corridor".into();
    corridor.robots.count = 12;
    let load = serde_json::json!({ "cmd": "load_scenario", "toml": corridor.to_toml_string() }).to_string();
    // From the reset on, both run the same world from step 0: every byte must agree.
    let script = [
        r#"{"cmd":"reset"}"#,
        r#"{"cmd":"step","count":10}"#,
        // The server's behaviour, now the bench's too: -0 is stored and sent as 0.
        r#"{"cmd":"set","alpha":-0.0,"gamma_goal":-0.0}"#,
        r#"{"cmd":"set","k_altruism":3,"robots":7,"seed":5}"#,
        r#"{"cmd":"overlay","z":true}"#,
        r#"{"cmd":"inspect","robot":2}"#,
        r#"{"cmd":"step","count":3}"#,
        r#"{"cmd":"export","what":"metrics_csv"}"#,
        r#"{"cmd":"export","what":"scenario_toml"}"#,
        r#"{"cmd":"reset"}"#,
        r#"{"cmd":"inspect","robot":100}"#,
        "not json",
        r#"{"cmd":"fly"}"#,
        r#"{"cmd":"set","alpha":2}"#,
        r#"{"cmd":"scenario","name":"nowhere"}"#,
        r#"{"cmd":"scenario","name":"extractor"}"#,
        r#"{"cmd":"step","count":2}"#,
        &load,
        r#"{"cmd":"load_scenario","toml":"robots = 3"}"#,
        r#"{"cmd":"speed","steps_per_second":null}"#,
        r#"{"cmd":"overlay","z":false}"#,
        r#"{"cmd":"step","count":1}"#,
    ];
    let mut compared = (0, 0);
    for (k, command) in script.iter().enumerate() {
        let now = 2.0 + k as f64;
        bench.command(command, now);
        let expected = drain(&mut bench, now);
        assert!(!expected.is_empty(), "{command}: the bench says nothing");
        ws.send(Message::text(*command)).await.expect("send");
        for (i, e) in expected.iter().enumerate() {
            let got = next(&mut ws).await;
            assert_eq!(&got, e, "{command}: message {i} differs");
            match e {
                Seen::Text(_) => compared.0 += 1,
                Seen::Binary(_) => compared.1 += 1,
            }
        }
    }
    // The script went where it meant to: the last state is of the loaded scenario, 1 step on.
    let last = state_of(&expected_last_state(&mut bench)).expect("a state");
    assert_eq!((last["scenario"].as_str(), last["step"].as_u64()), (Some("my-corridor"), Some(1)));
    assert!(compared.0 >= 25 && compared.1 >= 20, "compared {compared:?} text and binary messages");
    // And the server has nothing more to say.
    let extra = tokio::time::timeout(Duration::from_millis(300), ws.next()).await;
    assert!(extra.is_err(), "the server sent more than the bench: {extra:?}");
}

/// A fresh state from the bench, by an empty `set` (it changes nothing and answers with the state).
fn expected_last_state(bench: &mut Bench) -> Seen {
    bench.command(r#"{"cmd":"set"}"#, 100.0);
    drain(bench, 100.0).into_iter().find(|s| state_of(s).is_some()).expect("a state")
}
