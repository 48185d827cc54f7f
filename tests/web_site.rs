//! The viewer without a server, end to end: `altruist web DIR` writes the static site, a plain
//! static file server on 127.0.0.1 serves it, headless Chromium opens it, and the simulator runs
//! in the page's Web Worker as WebAssembly. 1,000 steps of `extractor` there give the same frame,
//! metric for metric and byte for byte, as the native run of the same seed; every built-in
//! scenario and a TOML file load.
//!
//! This test fails — it never skips — when the module, Chromium or chromedriver is missing:
//! build the module with `scripts/build-web.sh` (or point `ALTRUIST_WEB_WASM` at one), install
//! the browser with `apt-get install -y chromium chromium-driver` (paths: `ALTRUIST_CHROMIUM`,
//! `ALTRUIST_CHROMEDRIVER`).

use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use altruist_sim::{Scenario, Simulation};
use altruist_test_support::{Browser, js};
use fantoccini::{Client, Locator};
use serde_json::{Value, json};

// Under the literal readings the first robot reaches a mine at step 711 of the default seed.
const STEPS: u64 = 1000;

/// A plain static file server: GET of a file under `root`, nothing else; it stops when dropped.
struct StaticServer {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    requests: Arc<Mutex<Vec<String>>>,
}

impl Drop for StaticServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        let _ = TcpStream::connect(self.addr);
    }
}

fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("wasm") => "application/wasm",
        _ => "application/octet-stream",
    }
}

fn answer(mut stream: TcpStream, root: &Path, requests: &Mutex<Vec<String>>) {
    let _ = stream.set_read_timeout(Some(Duration::from_secs(5)));
    let mut reader = BufReader::new(stream.try_clone().expect("clone the stream"));
    let mut line = String::new();
    if reader.read_line(&mut line).is_err() {
        return;
    }
    // The rest of the request head.
    let mut header = String::new();
    while reader.read_line(&mut header).is_ok_and(|n| n > 2) {
        header.clear();
    }
    let mut parts = line.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or("/"));
    requests.lock().expect("request log").push(format!("{method} {target}"));
    let path = target.split(['?', '#']).next().unwrap_or("/");
    let name = if path == "/" { "index.html" } else { path.trim_start_matches('/') };
    let file = root.join(name);
    let inside = !name.split('/').any(|p| p == ".." || p.is_empty());
    let (status, kind, body) = match (method, inside, std::fs::read(&file)) {
        ("GET", true, Ok(body)) => ("200 OK", content_type(&file), body),
        _ => ("404 Not Found", "text/plain", b"not found\n".to_vec()),
    };
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(head.as_bytes()).and_then(|()| stream.write_all(&body));
}

fn static_server(root: PathBuf) -> StaticServer {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind 127.0.0.1");
    let addr = listener.local_addr().expect("address");
    let stop = Arc::new(AtomicBool::new(false));
    let requests = Arc::new(Mutex::new(Vec::new()));
    let (stop2, requests2) = (stop.clone(), requests.clone());
    std::thread::spawn(move || {
        for stream in listener.incoming() {
            if stop2.load(Ordering::SeqCst) {
                return;
            }
            if let Ok(stream) = stream {
                let (root, requests) = (root.clone(), requests2.clone());
                std::thread::spawn(move || answer(stream, &root, &requests));
            }
        }
    });
    StaticServer { addr, stop, requests }
}

/// What the page's worker socket says, for a timeout's message.
const WORKER_DETAIL: &str = "const s = window.AltruistWorkerSocket && AltruistWorkerSocket.current; return s ? {ready: s.readyState, reason: s.reason || null, state: s.lastState} : 'no worker socket';";

async fn wait_for(client: &Client, what: &str, script: &str, timeout: Duration) -> Value {
    altruist_test_support::wait_for(client, what, script, timeout, Some(WORKER_DETAIL)).await
}

/// The latest frame the page received, as bytes.
async fn last_frame(client: &Client) -> Vec<u8> {
    let v = js(
        client,
        "const f = AltruistWorkerSocket.current.lastFrame; return f ? Array.from(new Uint8Array(f)) : null;",
    )
    .await;
    serde_json::from_value(v).expect("frame bytes")
}

async fn send(client: &Client, command: Value) {
    js(
        client,
        &format!(
            "AltruistWorkerSocket.current.send({}); return true;",
            serde_json::to_string(&command.to_string()).unwrap()
        ),
    )
    .await;
}

fn module() -> PathBuf {
    let path = std::env::var_os("ALTRUIST_WEB_WASM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/web/altruist_web.wasm")));
    assert!(
        path.is_file(),
        "the simulator's module is not at {}: build it with scripts/build-web.sh (this test does not skip)",
        path.display()
    );
    path
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_static_site_runs_the_simulator_in_chromium() {
    let t0 = Instant::now();
    let wasm = module();
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("web-site-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let site = out.join("site");

    // `altruist web DIR`, as a user runs it.
    let status = Command::new(env!("CARGO_BIN_EXE_altruist"))
        .arg("web")
        .arg(&site)
        .arg("--wasm")
        .arg(&wasm)
        .status()
        .expect("run altruist web");
    assert!(status.success(), "altruist web failed: {status}");
    for name in ["index.html", "viewer.js", "viewer.css", "altruist-web.js", "altruist-worker.js", "altruist_web.wasm"]
    {
        assert!(site.join(name).is_file(), "{name} missing from the site");
    }
    let toml_file = out.join("my-corridor.toml");
    let mut corridor = Scenario::builtin("corridor").unwrap();
    corridor.name = "my-corridor".into();
    corridor.robots.count = 12;
    std::fs::write(&toml_file, corridor.to_toml_string()).expect("write the TOML");

    let server = static_server(site.clone());
    let url = format!("http://{}/index.html", server.addr);
    let browser = Browser::start(&out, "site", 1440, 900).await;
    let client = browser.client.clone();

    let shot = out.join("web-site.png");
    let result = tokio::time::timeout(Duration::from_secs(240), run(&client, &url, &toml_file, &shot)).await;
    browser.close().await;
    let requests = server.requests.lock().expect("request log").clone();
    drop(server);
    result.expect("the browser test took more than 240 s");
    // Only the site's files were asked for: no WebSocket, no server behind the page.
    assert!(requests.iter().any(|r| r == "GET /altruist_web.wasm"), "{requests:?}");
    assert!(requests.iter().all(|r| r.starts_with("GET ") && !r.contains("/ws")), "{requests:?}");
    eprintln!("web site test took {:.1} s; requests: {requests:?}", t0.elapsed().as_secs_f64());
}

async fn run(client: &Client, url: &str, toml_file: &Path, shot: &Path) {
    client.goto(url).await.unwrap_or_else(|e| panic!("cannot load {url}: {e}"));
    wait_for(
        client,
        "the first frames from the worker",
        "const s = window.AltruistWorkerSocket && AltruistWorkerSocket.current; return !!(s && s.readyState === 1 && s.lastFrame && s.lastState);",
        Duration::from_secs(30),
    )
    .await;
    let conn = client.find(Locator::Id("conn")).await.expect("#conn").text().await.expect("text");
    assert_eq!(conn, "connected", "the page thinks it is connected");

    // STEPS steps of extractor from a fresh start, against the native run of the same seed.
    send(client, json!({"cmd": "pause"})).await;
    send(client, json!({"cmd": "reset"})).await;
    send(client, json!({"cmd": "step", "count": STEPS})).await;
    wait_for(
        client,
        "the frame of the last step",
        &format!(
            "const s = AltruistWorkerSocket.current; const f = s.lastFrame; if (!f) return false; const d = new DataView(f); return d.getUint32(4, true) === s.lastState.epoch && Number(d.getBigUint64(8, true)) === {STEPS};"
        ),
        Duration::from_secs(60),
    )
    .await;
    let browser = last_frame(client).await;
    let state = js(client, "return AltruistWorkerSocket.current.lastState;").await;
    let epoch = state["epoch"].as_u64().expect("epoch") as u32;
    let scenario = Scenario::builtin("extractor").unwrap();
    assert_eq!(state["seed"], scenario.seed, "the same seed");
    let mut native = Simulation::new(&scenario).unwrap();
    native.run(STEPS, &mut ());
    let m = native.metrics();
    let expected = altruist_viewer::protocol::encode_frame(&native.frame(), epoch, false);
    let f64_at = |b: &[u8], at: usize| f64::from_le_bytes(b[at..at + 8].try_into().unwrap());
    let f32_at = |b: &[u8], at: usize| f32::from_le_bytes(b[at..at + 4].try_into().unwrap());
    let u32_at = |b: &[u8], at: usize| u32::from_le_bytes(b[at..at + 4].try_into().unwrap());
    let u64_at = |b: &[u8], at: usize| u64::from_le_bytes(b[at..at + 8].try_into().unwrap());
    eprintln!(
        "step {}: delivered {} extracted {} carried {} left {} mean P {} mean I {} emitting {} exhausted {}",
        u64_at(&browser, 8),
        f64_at(&browser, 56),
        f64_at(&browser, 64),
        f64_at(&browser, 72),
        f64_at(&browser, 80),
        f32_at(&browser, 44),
        f32_at(&browser, 48),
        u32_at(&browser, 52),
        u32_at(&browser, 108)
    );
    assert_eq!(u64_at(&browser, 8), m.step, "step");
    assert_eq!(f32_at(&browser, 44).to_bits(), (m.mean_personal as f32).to_bits(), "mean P");
    assert_eq!(f32_at(&browser, 48).to_bits(), (m.mean_interactive as f32).to_bits(), "mean I");
    assert_eq!(u32_at(&browser, 52), m.emitting, "robots emitting");
    assert_eq!(f64_at(&browser, 56).to_bits(), m.delivered.to_bits(), "delivered");
    assert_eq!(f64_at(&browser, 64).to_bits(), m.extracted.to_bits(), "extracted");
    assert_eq!(f64_at(&browser, 72).to_bits(), m.carried.to_bits(), "carried");
    assert_eq!(f64_at(&browser, 80).to_bits(), m.mine_volume_left.to_bits(), "volume left");
    assert_eq!(u64_at(&browser, 88), m.overlaps, "overlaps");
    assert_eq!(i64::from_le_bytes(browser[96..104].try_into().unwrap()), m.first_arrival.map_or(-1, |s| s as i64));
    assert_eq!(u32_at(&browser, 104), m.at_mines, "robots at mines");
    assert_eq!(u32_at(&browser, 108), m.exhausted, "exhausted robots");
    for (k, &a) in m.activities.iter().enumerate() {
        assert_eq!(u32_at(&browser, 112 + 4 * k), a, "robots in activity {k}");
    }
    assert!(m.extracted > 0.0, "{STEPS} steps extract ore ({})", m.extracted);
    assert_eq!(browser.len(), expected.len(), "frame length");
    assert!(browser == expected, "the robots' positions, velocities, signals or activities differ from the native run");

    // Every built-in scenario, picked in the page's own menu.
    for name in Scenario::builtin_names() {
        let before = js(client, "return AltruistWorkerSocket.current.lastState.epoch;").await;
        js(
            client,
            &format!("const s = document.getElementById('scenario'); s.value = '{name}'; s.dispatchEvent(new Event('change')); return true;"),
        )
        .await;
        wait_for(
            client,
            &format!("scenario {name}"),
            &format!(
                "const s = AltruistWorkerSocket.current; const f = s.lastFrame; return s.lastState.epoch > {before} && s.lastState.scenario === '{name}' && !!f && new DataView(f).getUint32(4, true) === s.lastState.epoch;"
            ),
            Duration::from_secs(60),
        )
        .await;
        let robots = u32::from_le_bytes(last_frame(client).await[16..20].try_into().unwrap());
        assert_eq!(robots, Scenario::builtin(name).unwrap().robots.count, "{name}: robots in the frame");
    }

    // A scenario TOML from disk, through the page's file input.
    let input = client.find(Locator::Id("scenario-file")).await.expect("#scenario-file");
    input.send_keys(&toml_file.display().to_string()).await.expect("choose the TOML file");
    wait_for(
        client,
        "the scenario loaded from TOML",
        "const s = AltruistWorkerSocket.current; const f = s.lastFrame; return s.lastState.scenario === 'my-corridor' && !!f && new DataView(f).getUint32(4, true) === s.lastState.epoch && new DataView(f).getUint32(16, true) === 12;",
        Duration::from_secs(30),
    )
    .await;
    // A picture of the page as the reader sees it, to look at (target/tmp/web-site-test-*/).
    tokio::time::sleep(Duration::from_millis(500)).await;
    let png = client.screenshot().await.expect("screenshot");
    assert!(png.starts_with(b"\x89PNG"), "a PNG screenshot");
    std::fs::write(shot, png).expect("write the screenshot");
}

/// Bad input ends with one line and exit code 2, and writes nothing.
#[test]
fn a_missing_or_wrong_module_is_refused_in_one_line() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("web-bad-input-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).expect("test folder");
    let not_wasm = out.join("page.html");
    std::fs::write(&not_wasm, "<html></html>").expect("write");
    for (module, says) in [(out.join("missing.wasm"), "scripts/build-web.sh"), (not_wasm, "not a WebAssembly module")] {
        let site = out.join("site");
        let run = Command::new(env!("CARGO_BIN_EXE_altruist"))
            .arg("web")
            .arg(&site)
            .arg("--wasm")
            .arg(&module)
            .output()
            .expect("run altruist web");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{}: {stderr}", module.display());
        assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
        assert!(stderr.contains(says) && stderr.contains(&*module.display().to_string()), "{stderr}");
        assert!(!site.exists(), "nothing written for {}", module.display());
    }
}
