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
    exports: Vec<Value>,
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
            exports: Vec::new(),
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
                    Some("export") => {
                        self.exports.push(v);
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
    assert_eq!(s["world"]["width"], altruist_sim::scenario::CORRIDOR_LENGTH_PIXEL + 2);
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
        &format!("kind = \"corridor\"\nlength = {}\nwidth = 3", altruist_sim::scenario::CORRIDOR_LENGTH_PIXEL),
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

/// A state whose `ok` holds, skipping the others.
async fn state_until(c: &mut Client, ok: impl Fn(&Value) -> bool) -> Value {
    let t0 = Instant::now();
    loop {
        let s = c.next_state().await;
        if ok(&s) {
            return s;
        }
        assert!(t0.elapsed() < TIMEOUT, "no such state in time; last {s}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_speed_the_code_cannot_do_is_refused_and_the_session_lives() {
    let addr = start(config()).await;
    let mut c = Client::connect(addr).await;
    c.next_state().await;
    // Inside the old documented (0, 10000]: one step every 10^19 s is no duration at all.
    for rate in ["1e-19", "1e-300", "0.05"] {
        c.send_text(format!(r#"{{"cmd":"speed","steps_per_second":{rate}}}"#)).await;
        let e = c.next_error().await;
        assert_eq!(e["code"], "out_of_range", "{rate}: {e}");
        assert!(e["message"].as_str().unwrap().contains("0.1 ≤ steps_per_second"), "{e}");
    }
    // Missing is not "as fast as possible".
    c.send_text(r#"{"cmd":"speed"}"#.into()).await;
    let e = c.next_error().await;
    assert_eq!(e["code"], "malformed");
    assert!(e["message"].as_str().unwrap().contains("steps_per_second"), "{e}");
    // The slowest allowed rate works, and the session goes on.
    c.send(json!({"cmd": "speed", "steps_per_second": 0.1})).await;
    assert_eq!(c.next_state().await["steps_per_second"], 0.1);
    c.send(json!({"cmd": "play"})).await;
    c.next_state().await;
    c.send(json!({"cmd": "step", "count": 3})).await;
    let s = c.next_state().await;
    assert!(s["step"].as_u64().unwrap() >= 3 && s["playing"] == false, "{s}");
    assert!(c.errors.iter().all(|e| e["code"] != "internal"), "{:?}", c.errors);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn errors_quote_at_most_80_characters_of_the_input() {
    let addr = start(config()).await;
    let mut c = Client::connect(addr).await;
    c.next_state().await;
    let long = "x".repeat(60 * 1024);
    for text in [
        json!({"cmd": "scenario", "name": long}).to_string(),
        json!({"cmd": long}).to_string(),
        json!({"cmd": "set", "robot_type": long}).to_string(),
        json!({"cmd": "load_scenario", "toml": format!("name = \"{long}\"\nbogus = 1\n")}).to_string(),
        json!({"cmd": "load_scenario", "toml": format!("{long} = 1\n")}).to_string(),
    ] {
        c.send_text(text.clone()).await;
        let e = c.next_error().await;
        let m = e["message"].as_str().unwrap();
        let run = m.split(|ch: char| ch != 'x').map(str::len).max().unwrap_or(0);
        assert!(
            run <= 80 && m.len() < 600,
            "{} characters quoted, message of {} bytes: {}",
            run,
            m.len(),
            &m[..m.len().min(300)]
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_public_address_needs_a_token_and_refuses_rebinding() {
    let mut cfg = config();
    cfg.host = "0.0.0.0".into();
    let e = bind(cfg.clone()).await.unwrap_err();
    assert!(e.to_string().contains("--token"), "{e}");

    cfg.token = Some("t0ken-for-tests".into());
    let server = bind(cfg.clone()).await.expect("bind with a token");
    assert!(server.url().ends_with("/?token=t0ken-for-tests"), "{}", server.url());
    let port = server.local_addr().port();
    tokio::spawn(server.run());
    let addr = SocketAddr::from(([127, 0, 0, 1], port));
    let get = |path: String, host: &'static str| async move {
        use tokio::io::{AsyncReadExt, AsyncWriteExt};
        let req = format!("GET {path} HTTP/1.1\r\nHost: {host}\r\nOrigin: http://{host}\r\nConnection: close\r\n\r\n");
        let mut s = TcpStream::connect(addr).await.unwrap();
        s.write_all(req.as_bytes()).await.unwrap();
        let mut out = String::new();
        s.read_to_string(&mut out).await.unwrap();
        out
    };
    // DNS rebinding: Host and Origin both evil.example, as a rebound page sends them.
    assert!(get("/".into(), "evil.example").await.starts_with("HTTP/1.1 403"));
    assert!(get("/?token=wrong-token-xx".into(), "evil.example").await.starts_with("HTTP/1.1 403"));
    assert!(get("/?token=t0ken-for-tests".into(), "evil.example").await.starts_with("HTTP/1.1 200"));
    use tokio_tungstenite::tungstenite::client::IntoClientRequest;
    for (path, ok) in [("/ws", false), ("/ws?token=nope-nope-nope", false), ("/ws?token=t0ken-for-tests", true)] {
        let mut req = format!("ws://{addr}{path}").into_client_request().unwrap();
        req.headers_mut().insert("Host", "evil.example".parse().unwrap());
        req.headers_mut().insert("Origin", "http://evil.example".parse().unwrap());
        assert_eq!(connect_async(req).await.is_ok(), ok, "{path}");
    }

    // An allow-list instead: only the names listed.
    let mut cfg = config();
    cfg.host = "0.0.0.0".into();
    cfg.allowed_hosts = vec!["lab.example".into()];
    let server = bind(cfg).await.expect("bind with an allow-list");
    let port = server.local_addr().port();
    tokio::spawn(server.run());
    let addr = SocketAddr::from(([127, 0, 0, 1], port));
    let get = |host: &'static str| async move {
        use tokio::io::{AsyncReadExt, AsyncWriteExt};
        let req = format!("GET / HTTP/1.1\r\nHost: {host}:{port}\r\nConnection: close\r\n\r\n");
        let mut s = TcpStream::connect(addr).await.unwrap();
        s.write_all(req.as_bytes()).await.unwrap();
        let mut out = String::new();
        s.read_to_string(&mut out).await.unwrap();
        out
    };
    assert!(get("evil.example").await.starts_with("HTTP/1.1 403"));
    assert!(get("lab.example").await.starts_with("HTTP/1.1 200"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_horizon_stops_the_run_and_continue_passes_it() {
    let mut cfg = config();
    let mut sc = Scenario::builtin("corridor").unwrap();
    sc.steps = 40;
    cfg.scenario = sc;
    let addr = start(cfg).await;
    let mut c = Client::connect(addr).await;
    let s = c.next_state().await;
    assert_eq!(s["horizon"], 40);
    assert_eq!(s["stop"], Value::Null);
    c.send(json!({"cmd": "speed", "steps_per_second": null})).await;
    let s = state_until(&mut c, |s| !s["stop"].is_null()).await;
    assert_eq!(
        (s["stop"]["reason"].as_str(), s["step"].as_u64(), s["playing"].as_bool()),
        (Some("horizon"), Some(40), Some(false))
    );
    assert!(s["stop"]["text"].as_str().unwrap().contains("40 steps"), "{s}");
    let h = c.drain(Duration::from_millis(300)).await.unwrap();
    assert_eq!(h.step, 40, "no step past the horizon");
    // Continue: on past it, for good.
    c.send(json!({"cmd": "continue"})).await;
    let s = c.next_state().await;
    assert_eq!((s["stop"].clone(), s["playing"].as_bool()), (Value::Null, Some(true)));
    c.frame_until(|h| h.step > 100).await;
    // Run again: a reset clears it, and the horizon stops the new run too.
    c.send(json!({"cmd": "reset"})).await;
    let s = state_until(&mut c, |s| s["note"]["applied"] == "reset-done").await;
    assert_eq!(s["stop"], Value::Null);
    let s = state_until(&mut c, |s| !s["stop"].is_null()).await;
    assert_eq!(s["step"], 40);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_end_of_the_robots_work_stops_the_run() {
    // Batteries that cannot last: every robot runs dry.
    let mut dry = Scenario::builtin("extractor").unwrap();
    dry.robots.count = 10;
    dry.robots.energy_max = 30.0;
    dry.robots.energy_per_step = 1.0;
    dry.robots.recharge_rate = 0.5;
    // Mines that hold almost nothing: emptied and delivered.
    let mut empty = Scenario::builtin("extractor").unwrap();
    for m in &mut empty.world.mines {
        m.volume = 0.2;
    }
    for (sc, reason) in [(dry, "out_of_energy"), (empty, "mines_empty")] {
        let mut cfg = config();
        sc.validate().unwrap();
        cfg.scenario = sc;
        let addr = start(cfg).await;
        let mut c = Client::connect(addr).await;
        c.next_state().await;
        c.send(json!({"cmd": "speed", "steps_per_second": null})).await;
        let s = state_until(&mut c, |s| !s["stop"].is_null()).await;
        assert_eq!(s["stop"]["reason"], reason, "{s}");
        assert_eq!(s["playing"], false);
        assert!(s["step"].as_u64().unwrap() < 2000, "before the horizon: {s}");
        let step = s["step"].as_u64().unwrap();
        let h = c.frame_until(|h| h.step == step).await;
        let text = s["stop"]["text"].as_str().unwrap();
        if reason == "out_of_energy" {
            assert!(text.contains("all 10 robots are out of energy"), "{text}");
        } else {
            // Three mines of 0.2, all delivered.
            assert!(text.contains("the mines are empty"), "{text}");
            assert!((h.delivered - 0.6).abs() < 1e-4, "{h:?}");
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_gets_the_metrics_as_csv_and_the_scenario_as_toml() {
    let addr = start(config()).await;
    let mut c = Client::connect(addr).await;
    c.next_state().await;
    c.send(json!({"cmd": "pause"})).await;
    c.send(json!({"cmd": "set", "alpha": 0.3})).await;
    c.send(json!({"cmd": "reset"})).await;
    state_until(&mut c, |s| s["note"]["applied"] == "reset-done").await;
    c.send(json!({"cmd": "step", "count": 25})).await;
    c.next_state().await;
    c.send(json!({"cmd": "export", "what": "metrics_csv"})).await;
    c.send(json!({"cmd": "export", "what": "scenario_toml"})).await;
    let t0 = Instant::now();
    while c.exports.len() < 2 {
        c.next().await;
        assert!(t0.elapsed() < TIMEOUT);
    }
    let csv = &c.exports[0];
    assert_eq!((csv["what"].as_str(), csv["mime"].as_str()), (Some("metrics_csv"), Some("text/csv")));
    assert_eq!(csv["file_name"], "extractor-seed1-step25.csv");
    let text = csv["text"].as_str().unwrap();
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0][0], "step");
    assert_eq!(rows.len(), 1 + 26, "a row per step from 0 to 25");
    assert_eq!((rows[1][0], rows[26][0]), ("0", "25"));
    assert!(rows.iter().all(|r| r.len() == rows[0].len()));
    // Replayed in the library, the same run gives the same numbers.
    let mut sc = Scenario::builtin("extractor").unwrap();
    sc.model.alpha = 0.3;
    let mut sim = altruist_sim::Simulation::new(&sc).unwrap();
    sim.run(25, &mut ());
    let m = sim.metrics();
    assert_eq!(rows[26][2].parse::<f64>().unwrap(), m.delivered);
    assert_eq!(rows[26][5].parse::<f64>().unwrap(), m.mean_personal);

    let toml = &c.exports[1];
    assert_eq!(toml["file_name"], "extractor.toml");
    let back = Scenario::from_toml_str(toml["text"].as_str().unwrap()).expect("the TOML loads back");
    assert_eq!(back, sc, "the live α is in the file");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_description_follows_the_live_parameters() {
    let addr = start(config()).await;
    let mut c = Client::connect(addr).await;
    let s = c.next_state().await;
    assert!(s["description"].as_str().unwrap().contains("50 robots · α = 0.7"), "{s}");
    c.send(json!({"cmd": "set", "robots": 150})).await;
    c.send(json!({"cmd": "reset"})).await;
    c.send(json!({"cmd": "set", "alpha": 0.3})).await;
    let s = state_until(&mut c, |s| s["note"]["applied"] == "live").await;
    let d = s["description"].as_str().unwrap();
    assert!(d.contains("150 robots") && d.contains("α = 0.3") && !d.contains("α = 0.7"), "{d}");
    assert!(!s["about"].as_str().unwrap().is_empty());
    // -0.0 is 0, in the values and in the words.
    c.send_text(r#"{"cmd":"set","alpha":-0.0}"#.into()).await;
    let s = c.next_state().await;
    let alpha = s["params"]["alpha"].as_f64().unwrap();
    assert!(alpha == 0.0 && alpha.is_sign_positive(), "{s}");
    let (d, note) = (s["description"].as_str().unwrap(), s["note"]["text"].as_str().unwrap());
    assert!(d.contains("α = 0 ") && note.contains("α = 0 applied") && !note.contains("-0"), "{d} / {note}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_scenario_switch_clears_the_selection() {
    let addr = start(config()).await;
    let mut c = Client::connect(addr).await;
    c.next_state().await;
    c.send(json!({"cmd": "inspect", "robot": 3})).await;
    assert_eq!(c.next_state().await["selected"], 3);
    c.send(json!({"cmd": "reset"})).await;
    assert_eq!(state_until(&mut c, |s| s["note"]["applied"] == "reset-done").await["selected"], 3, "a reset keeps it");
    c.send(json!({"cmd": "scenario", "name": "corridor"})).await;
    let s = state_until(&mut c, |s| s["scenario"] == "corridor").await;
    assert_eq!(s["selected"], Value::Null);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_scenario_above_the_memory_limit_is_refused_with_the_command_line_s_message() {
    use altruist_viewer::MemoryLimit;
    let small = Scenario::builtin("extractor").unwrap();
    let (_, fits) = altruist_sim::scenario::capacity::simulation_estimate(&small, None, 0).unwrap();
    let mut big = small.clone();
    big.world.map = altruist_sim::MapSpec::Extractor { tiles_x: 4, tiles_y: 4 };
    big.name = "big".into();
    let (what, needs) = altruist_sim::scenario::capacity::simulation_estimate(&big, None, 0).unwrap();
    assert!(needs > fits, "{needs} {fits}");
    let limit = MemoryLimit::flag(fits);
    let expected = limit.check(&what, needs).unwrap_err().to_string();
    assert!(expected.starts_with("the simulation (640 × 400 cells, "), "{expected}");
    assert!(expected.ends_with(&format!("above --max-memory {}; raise --max-memory to try", altruist_io_bytes(fits))));

    // The server's own scenario: refused when it is bound.
    let mut c = config();
    c.scenario = big.clone();
    c.caps.max_memory = limit;
    let e = bind(c).await.expect_err("an over-budget scenario is refused");
    assert_eq!(e.to_string(), expected);

    // A tab's scenario: an error, and the old simulation goes on.
    let mut c = config();
    c.caps.max_memory = limit;
    let addr = start(c).await;
    let mut c = Client::connect(addr).await;
    c.next_state().await;
    c.send(json!({"cmd": "load_scenario", "toml": big.to_toml_string()})).await;
    let e = c.next_error().await;
    assert_eq!(e["code"], "scenario");
    assert_eq!(e["message"], expected.as_str());
    assert_eq!(c.next_state().await["scenario"], small.name.as_str(), "the old simulation goes on");
}

/// Bytes as the limits print them (`altruist_io::budget::human_bytes`, through the message).
fn altruist_io_bytes(bytes: u64) -> String {
    let e = altruist_viewer::MemoryLimit::flag(bytes).check("x", bytes + 1).unwrap_err();
    e.limit.trim_start_matches("--max-memory ").to_string()
}
