//! The server without a browser: a WebSocket client sends commands and reads frames.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use altruist_sim::Scenario;
use altruist_viewer::protocol::{FrameHeader, RASTER_MAGIC, Z_MAGIC};
use altruist_viewer::{ServeConfig, bind};
use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream, connect_async};

type Ws = WebSocketStream<MaybeTlsStream<TcpStream>>;

const TIMEOUT: Duration = Duration::from_secs(20);

async fn start(config: ServeConfig) -> SocketAddr {
    let server = bind(config).await.expect("bind");
    let addr = server.local_addr();
    tokio::spawn(server.run());
    addr
}

fn config() -> ServeConfig {
    let mut c = ServeConfig::default();
    c.port = 0;
    c
}

/// What a client has seen.
struct Client {
    ws: Ws,
    last_frame: Option<FrameHeader>,
    last_state: Option<Value>,
    errors: Vec<Value>,
    rasters: usize,
    z_grids: usize,
    robots: Vec<Value>,
}

enum Seen {
    Frame(FrameHeader),
    State(Value),
    Error(Value),
    Other,
}

impl Client {
    async fn connect(addr: SocketAddr) -> Client {
        let (ws, _) = connect_async(format!("ws://{addr}/ws")).await.expect("connect");
        let mut c = Client {
            ws,
            last_frame: None,
            last_state: None,
            errors: Vec::new(),
            rasters: 0,
            z_grids: 0,
            robots: Vec::new(),
        };
        let hello = c.next().await;
        assert!(matches!(hello, Seen::Other), "hello first");
        c
    }

    async fn send(&mut self, v: Value) {
        self.send_text(v.to_string()).await;
    }

    async fn send_text(&mut self, t: String) {
        self.ws.send(Message::text(t)).await.expect("send");
    }

    /// The next message; frames are acknowledged as a page would after drawing them.
    async fn next(&mut self) -> Seen {
        let m =
            tokio::time::timeout(TIMEOUT, self.ws.next()).await.expect("a message in time").expect("open").expect("ok");
        match m {
            Message::Binary(b) => {
                if let Some(h) = FrameHeader::decode(&b) {
                    self.last_frame = Some(h);
                    self.ws.send(Message::text(r#"{"cmd":"ack"}"#)).await.expect("ack");
                    Seen::Frame(h)
                } else if b[..4] == RASTER_MAGIC {
                    self.rasters += 1;
                    Seen::Other
                } else if b[..4] == Z_MAGIC {
                    self.z_grids += 1;
                    Seen::Other
                } else {
                    panic!("unknown binary message")
                }
            }
            Message::Text(t) => {
                let v: Value = serde_json::from_str(t.as_str()).expect("json");
                match v["type"].as_str() {
                    Some("state") => {
                        self.last_state = Some(v.clone());
                        Seen::State(v)
                    }
                    Some("error") => {
                        self.errors.push(v.clone());
                        Seen::Error(v)
                    }
                    Some("robot") => {
                        self.robots.push(v);
                        Seen::Other
                    }
                    Some("hello") => {
                        assert_eq!(v["activity_names"].as_array().map(Vec::len), Some(9));
                        assert_eq!(v["activity_colours"][2], "#332288", "explore is indigo, as in the pictures");
                        assert_eq!(v["map_colours"]["obstacle"], "#3a3a42");
                        assert_eq!(v["surface_stops"].as_array().map(Vec::len), Some(7));
                        Seen::Other
                    }
                    other => panic!("unknown message type {other:?}"),
                }
            }
            Message::Close(_) => panic!("closed"),
            _ => Seen::Other,
        }
    }

    async fn next_state(&mut self) -> Value {
        loop {
            if let Seen::State(v) = self.next().await {
                return v;
            }
        }
    }

    async fn next_error(&mut self) -> Value {
        loop {
            if let Seen::Error(v) = self.next().await {
                return v;
            }
        }
    }

    async fn next_frame(&mut self) -> FrameHeader {
        loop {
            if let Seen::Frame(h) = self.next().await {
                return h;
            }
        }
    }

    /// Frames until one satisfies `ok`.
    async fn frame_until(&mut self, ok: impl Fn(&FrameHeader) -> bool) -> FrameHeader {
        let t0 = Instant::now();
        loop {
            let h = self.next_frame().await;
            if ok(&h) {
                return h;
            }
            assert!(t0.elapsed() < TIMEOUT, "no such frame in time; last {h:?}");
        }
    }

    /// Reads everything for `d`, returning the last frame seen.
    async fn drain(&mut self, d: Duration) -> Option<FrameHeader> {
        let until = Instant::now() + d;
        while let Ok(m) = tokio::time::timeout_at(until.into(), self.next()).await {
            let _ = m;
        }
        self.last_frame
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn play_pause_step_and_frames() {
    let addr = start(config()).await;
    let mut c = Client::connect(addr).await;
    let first = c.next_state().await;
    assert_eq!(first["scenario"], "extractor");
    assert_eq!(first["playing"], true, "the default scenario starts running");
    assert_eq!(c.rasters, 1, "the raster comes before the state");

    // Playing: the step counter advances.
    let h = c.frame_until(|h| h.step >= 5).await;
    assert_eq!(h.robots, 50);
    assert_eq!(h.activities.iter().sum::<u32>(), 50);

    // Pause: it stops.
    c.send(json!({"cmd": "pause"})).await;
    let s = c.next_state().await;
    assert_eq!(s["playing"], false);
    let paused = c.drain(Duration::from_millis(300)).await.expect("a frame").step;
    let later = c.drain(Duration::from_millis(400)).await.expect("a frame").step;
    assert_eq!(paused, later, "no steps while paused");
    assert!(!c.last_frame.unwrap().playing);

    // Single step: exactly one more.
    c.send(json!({"cmd": "step"})).await;
    let s = c.next_state().await;
    assert_eq!(s["step"], paused + 1);
    let h = c.frame_until(|h| h.step != paused).await;
    assert_eq!(h.step, paused + 1);
    c.send(json!({"cmd": "step", "count": 10})).await;
    assert_eq!(c.next_state().await["step"], paused + 11);

    // Flat out, then play again.
    c.send(json!({"cmd": "speed", "steps_per_second": null})).await;
    assert_eq!(c.next_state().await["steps_per_second"], Value::Null);
    c.send(json!({"cmd": "play"})).await;
    let h = c.frame_until(|h| h.step > paused + 60).await;
    assert!(h.playing);

    // Reset: a new epoch at step 0, with a new raster.
    let rasters = c.rasters;
    c.send(json!({"cmd": "pause"})).await;
    c.send(json!({"cmd": "reset"})).await;
    let s = loop {
        let s = c.next_state().await;
        if s["note"]["applied"] == "reset-done" {
            break s;
        }
    };
    assert_eq!(s["step"], 0);
    assert_eq!(c.rasters, rasters + 1);
    let epoch = s["epoch"].as_u64().unwrap() as u32;
    let h = c.frame_until(|h| h.epoch == epoch).await;
    assert_eq!(h.step, 0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn parameters_apply_live_or_on_reset() {
    let addr = start(config()).await;
    let mut c = Client::connect(addr).await;
    let s = c.next_state().await;
    assert!((s["params"]["alpha"].as_f64().unwrap() - 0.7).abs() < 1e-6);

    c.send(json!({"cmd": "set", "alpha": 0.25, "k_altruism": 3.0})).await;
    let s = c.next_state().await;
    assert!((s["params"]["alpha"].as_f64().unwrap() - 0.25).abs() < 1e-6, "{s}");
    assert!((s["params"]["k_altruism"].as_f64().unwrap() - 3.0).abs() < 1e-6);
    assert_eq!(s["note"]["applied"], "live");
    assert!(s["note"]["text"].as_str().unwrap().contains("α = 0.25"), "{s}");

    c.send(json!({"cmd": "set", "robot_type": "sliding"})).await;
    let s = c.next_state().await;
    assert_eq!(s["robot_type"], "sliding");
    assert_eq!(s["note"]["applied"], "live");

    c.send(json!({"cmd": "set", "robots": 80, "seed": 9})).await;
    let s = c.next_state().await;
    assert_eq!(s["note"]["applied"], "reset");
    assert_eq!(s["robots"], 50, "still the running count");
    assert_eq!(s["pending"]["robots"], 80);
    assert_eq!(s["pending"]["seed"], 9);

    c.send(json!({"cmd": "reset"})).await;
    let s = c.next_state().await;
    assert_eq!(s["note"]["applied"], "reset-done");
    assert_eq!((s["robots"].as_u64(), s["seed"].as_u64()), (Some(80), Some(9)));
    assert_eq!(s["pending"]["robots"], Value::Null);
    // Live changes survive the reset.
    assert!((s["params"]["alpha"].as_f64().unwrap() - 0.25).abs() < 1e-6);
    assert_eq!(s["robot_type"], "sliding");
    let h = c.frame_until(|h| h.robots == 80).await;
    assert_eq!(h.epoch, s["epoch"].as_u64().unwrap() as u32);

    // A built-in scenario.
    c.send(json!({"cmd": "scenario", "name": "corridor"})).await;
    let s = c.next_state().await;
    assert_eq!(s["scenario"], "corridor");
    assert_eq!(s["robots"], 30);
    assert_eq!(s["world"]["width"], altruist_sim::scenario::CORRIDOR_LENGTH + 2);
    c.frame_until(|h| h.robots == 30).await;

    // A scenario file's text.
    let mut sc = Scenario::builtin("corridor").unwrap();
    sc.name = "my-corridor".into();
    sc.robots.count = 12;
    c.send(json!({"cmd": "load_scenario", "toml": sc.to_toml_string()})).await;
    let s = c.next_state().await;
    assert_eq!(s["scenario"], "my-corridor");
    assert_eq!(s["robots"], 12);

    // Bad scenario texts: an error with a line number, or a refusal of map files.
    c.send(json!({"cmd": "load_scenario", "toml": "name = \"x\"\nbogus = 3\n"})).await;
    let e = c.next_error().await;
    assert_eq!(e["code"], "scenario");
    assert!(e["message"].as_str().unwrap().contains("2:"), "{e}");
    let file = sc.to_toml_string().replace(
        &format!("kind = \"corridor\"\nlength = {}\nwidth = 3", altruist_sim::scenario::CORRIDOR_LENGTH),
        "kind = \"file\"\nfile = \"map.yaml\"",
    );
    assert!(file.contains("map.yaml"), "the map table was rewritten: {file}");
    c.send(json!({"cmd": "load_scenario", "toml": file})).await;
    let e = c.next_error().await;
    assert!(e["message"].as_str().unwrap().contains("map files"), "{e}");
    assert_eq!(c.next_state().await["scenario"], "my-corridor", "the old simulation goes on");

    // Z overlay and the inspector.
    c.send(json!({"cmd": "overlay", "z": true})).await;
    c.send(json!({"cmd": "inspect", "robot": 3})).await;
    c.send(json!({"cmd": "play"})).await;
    let t0 = Instant::now();
    while c.z_grids == 0 || c.robots.is_empty() {
        c.next().await;
        assert!(t0.elapsed() < TIMEOUT);
    }
    let r = c.robots.last().unwrap();
    assert_eq!(r["id"], 3);
    assert!(r["task"].is_string() && r["energy"].is_number() && r["neighbours"].is_array(), "{r}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_messages_get_errors_and_the_connection_goes_on() {
    let mut cfg = config();
    cfg.caps.max_robots = 500;
    let addr = start(cfg).await;
    let mut c = Client::connect(addr).await;
    c.next_state().await;
    c.send(json!({"cmd": "pause"})).await;
    c.next_state().await;

    let cases: Vec<(String, &str)> = vec![
        ("{not json".into(), "malformed"),
        (json!({"cmd": "fly"}).to_string(), "malformed"),
        (json!({"cmd": "set", "alpha": 0.5, "beta": 2}).to_string(), "malformed"),
        (r#"{"cmd":"set","alpha":1e999}"#.into(), "malformed"),
        (json!({"cmd": "set", "alpha": 1.5}).to_string(), "out_of_range"),
        (json!({"cmd": "set", "alpha": -0.01}).to_string(), "out_of_range"),
        (json!({"cmd": "set", "robots": 501}).to_string(), "out_of_range"),
        (json!({"cmd": "speed", "steps_per_second": -3}).to_string(), "out_of_range"),
        (json!({"cmd": "inspect", "robot": 50}).to_string(), "out_of_range"),
        // Oversized: above the 64 KiB cap, below the transport limit.
        (json!({"cmd": "load_scenario", "toml": "#".repeat(100 * 1024)}).to_string(), "too_large"),
    ];
    for (text, code) in cases {
        c.send_text(text.clone()).await;
        let e = c.next_error().await;
        assert_eq!(e["code"], code, "{} → {e}", &text[..text.len().min(60)]);
        // Still serving: a valid command is answered.
        c.send(json!({"cmd": "step"})).await;
        let s = c.next_state().await;
        assert!(s["step"].as_u64().unwrap() > 0);
    }
    c.ws.send(Message::binary(vec![1u8, 2, 3])).await.unwrap();
    assert_eq!(c.next_error().await["code"], "binary");
    // The α refused above did not change the simulation.
    c.send(json!({"cmd": "set", "gamma_goal": 1.0})).await;
    let s = c.next_state().await;
    assert!((s["params"]["alpha"].as_f64().unwrap() - 0.7).abs() < 1e-6);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tabs_have_their_own_simulations_and_a_cap() {
    let mut cfg = config();
    cfg.caps.max_simulations = 2;
    cfg.scenario = Scenario::builtin("corridor").unwrap();
    let addr = start(cfg).await;
    let mut a = Client::connect(addr).await;
    let mut b = Client::connect(addr).await;
    a.next_state().await;
    b.next_state().await;

    // Independent: pausing a does not stop b, a's α is not b's.
    a.send(json!({"cmd": "pause"})).await;
    a.send(json!({"cmd": "set", "alpha": 0.1})).await;
    a.next_state().await;
    let s = a.next_state().await;
    assert!((s["params"]["alpha"].as_f64().unwrap() - 0.1).abs() < 1e-6);
    let b0 = b.next_frame().await.step;
    b.frame_until(|h| h.step > b0 + 3).await;
    b.send(json!({"cmd": "set", "gamma_goal": 2.0})).await;
    let s = b.next_state().await;
    assert!((s["params"]["alpha"].as_f64().unwrap() - 0.7).abs() < 1e-6);
    assert!(s["playing"].as_bool().unwrap());

    // A third tab is refused with a message.
    let (mut ws, _) = connect_async(format!("ws://{addr}/ws")).await.expect("connect");
    let m = tokio::time::timeout(TIMEOUT, ws.next()).await.unwrap().unwrap().unwrap();
    let v: Value = serde_json::from_str(m.to_text().unwrap()).unwrap();
    assert_eq!(v["code"], "busy", "{v}");
    assert!(v["message"].as_str().unwrap().contains("at most 2"));

    // Closing a tab frees its simulation.
    a.ws.close(None).await.unwrap();
    drop(a);
    let t0 = Instant::now();
    let mut c = loop {
        let (mut ws, _) = connect_async(format!("ws://{addr}/ws")).await.expect("connect");
        let m = tokio::time::timeout(TIMEOUT, ws.next()).await.unwrap().unwrap().unwrap();
        let v: Value = serde_json::from_str(m.to_text().unwrap()).unwrap();
        if v["type"] == "hello" {
            break ws;
        }
        assert!(t0.elapsed() < TIMEOUT, "the closed tab's simulation was never freed");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    c.close(None).await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_is_served_and_foreign_origins_are_refused() {
    let addr = start(config()).await;
    let get = |path: &str, host: &str| {
        let req = format!("GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n");
        async move {
            use tokio::io::{AsyncReadExt, AsyncWriteExt};
            let mut s = TcpStream::connect(addr).await.unwrap();
            s.write_all(req.as_bytes()).await.unwrap();
            let mut out = String::new();
            s.read_to_string(&mut out).await.unwrap();
            out
        }
    };
    let host = addr.to_string();
    let page = get("/", &host).await;
    assert!(page.starts_with("HTTP/1.1 200"), "{page}");
    assert!(page.to_ascii_lowercase().contains("content-security-policy"));
    assert!(page.contains("<canvas"));
    assert!(page.contains("viewer.js"));
    assert!(!page.contains("http://") && !page.contains("https://"), "nothing fetched from the network");
    let js = get("/viewer.js", &host).await;
    assert!(js.starts_with("HTTP/1.1 200") && js.contains("WebSocket"));
    assert!(get("/viewer.css", &host).await.starts_with("HTTP/1.1 200"));
    assert!(get("/nothing", &host).await.starts_with("HTTP/1.1 404"));
    // DNS rebinding: a foreign Host is refused.
    assert!(get("/", "evil.example:80").await.starts_with("HTTP/1.1 403"));

    // A WebSocket from another origin is refused.
    use tokio_tungstenite::tungstenite::client::IntoClientRequest;
    let mut req = format!("ws://{addr}/ws").into_client_request().unwrap();
    req.headers_mut().insert("Origin", "http://evil.example".parse().unwrap());
    assert!(connect_async(req).await.is_err());
    let mut req = format!("ws://{addr}/ws").into_client_request().unwrap();
    req.headers_mut().insert("Origin", format!("http://{addr}").parse().unwrap());
    assert!(connect_async(req).await.is_ok());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_client_gets_few_frames_not_a_queue() {
    let mut cfg = config();
    cfg.scenario = Scenario::builtin("corridor").unwrap();
    let addr = start(cfg).await;
    let (mut ws, _) = connect_async(format!("ws://{addr}/ws")).await.expect("connect");
    ws.send(Message::text(json!({"cmd": "speed", "steps_per_second": null}).to_string())).await.unwrap();
    // Never acknowledge: the server sends a window of frames, then waits, while stepping on.
    let mut frames = Vec::new();
    let until = Instant::now() + Duration::from_millis(800);
    while let Ok(Some(Ok(m))) = tokio::time::timeout_at(until.into(), ws.next()).await {
        if let Message::Binary(b) = m
            && let Some(h) = FrameHeader::decode(&b)
        {
            frames.push(h.step);
        }
    }
    assert!(frames.len() <= 2, "at most the window without acks: {frames:?}");
    // An acknowledgement releases the latest frame, far ahead: the simulation did not wait.
    ws.send(Message::text(r#"{"cmd":"ack"}"#)).await.unwrap();
    let step = loop {
        let m = tokio::time::timeout(TIMEOUT, ws.next()).await.unwrap().unwrap().unwrap();
        if let Message::Binary(b) = m
            && let Some(h) = FrameHeader::decode(&b)
        {
            break h.step;
        }
    };
    assert!(step > frames.last().copied().unwrap_or(0) + 50, "stepped on meanwhile: {frames:?} then {step}");
}
