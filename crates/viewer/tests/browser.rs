//! The page in a real browser: Debian's headless Chromium driven through chromedriver (WebDriver).
//!
//! This test fails — it never skips — when Chromium or chromedriver is missing or the browser
//! cannot start. Install them with `apt-get install -y chromium chromium-driver`; override the
//! paths with `ALTRUIST_CHROMIUM` and `ALTRUIST_CHROMEDRIVER`. With `ALTRUIST_UPDATE_SCREENSHOT=1`
//! the screenshot is also copied to `docs/img/viewer.png`.

use std::net::{SocketAddr, TcpListener, TcpStream};
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use altruist_viewer::{ServeConfig, bind};
use fantoccini::actions::{InputSource, MOUSE_BUTTON_LEFT, MouseActions, PointerAction};
use fantoccini::{Client, ClientBuilder, Locator};
use futures_util::FutureExt;
use serde_json::{Value, json};

const INSTALL: &str = "install them with `apt-get install -y chromium chromium-driver`";

/// Kills chromedriver (and so its browser) when the test ends, however it ends.
struct Driver {
    child: Child,
    port: u16,
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn tool(var: &str, default: &str, what: &str) -> PathBuf {
    let path = std::env::var_os(var).map(PathBuf::from).unwrap_or_else(|| PathBuf::from(default));
    assert!(
        path.is_file(),
        "{what} not found at {} (set {var} to its path, or {INSTALL}); this test needs a real browser and does not skip",
        path.display()
    );
    path
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("a free port")
}

fn start_driver(chromedriver: &Path, log: &Path) -> Driver {
    let port = free_port();
    let child = Command::new(chromedriver)
        .arg(format!("--port={port}"))
        .arg("--allowed-ips=127.0.0.1")
        .arg(format!("--log-path={}", log.display()))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {}: {e} ({INSTALL})", chromedriver.display()));
    let driver = Driver { child, port };
    let addr = SocketAddr::from(([127, 0, 0, 1], port));
    let t0 = Instant::now();
    while TcpStream::connect_timeout(&addr, Duration::from_millis(200)).is_err() {
        assert!(t0.elapsed() < Duration::from_secs(15), "chromedriver did not listen on {addr} within 15 s");
        std::thread::sleep(Duration::from_millis(50));
    }
    driver
}

async fn js(client: &Client, script: &str) -> Value {
    client.execute(script, vec![]).await.unwrap_or_else(|e| panic!("script failed: {e}\n{script}"))
}

async fn wait_for(client: &Client, what: &str, script: &str, timeout: Duration) -> Value {
    let t0 = Instant::now();
    loop {
        let v = js(client, script).await;
        if !(v.is_null() || v == json!(false)) {
            return v;
        }
        assert!(t0.elapsed() < timeout, "timed out after {timeout:?} waiting for {what}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

async fn shown_step(client: &Client) -> u64 {
    let text = client.find(Locator::Id("step")).await.expect("#step").text().await.expect("text");
    text.trim().parse().unwrap_or_else(|_| panic!("#step shows {text:?}"))
}

/// Pixels of the world canvas within 2 levels of each task colour.
const COUNT_PIXELS: &str = r#"
const c = document.getElementById('world');
const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
const colours = window.altruist.state.colours.map(h => [1, 3, 5].map(i => parseInt(h.slice(i, i + 2), 16)));
const counts = colours.map(() => 0);
for (let p = 0; p < d.length; p += 4) {
  for (let k = 0; k < colours.length; k++) {
    const q = colours[k];
    if (Math.abs(d[p] - q[0]) <= 2 && Math.abs(d[p + 1] - q[1]) <= 2 && Math.abs(d[p + 2] - q[2]) <= 2) { counts[k]++; break; }
  }
}
return counts;
"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_runs_in_headless_chromium() {
    let t0 = Instant::now();
    let chromium = tool("ALTRUIST_CHROMIUM", "/usr/bin/chromium", "Chromium");
    let chromedriver = tool("ALTRUIST_CHROMEDRIVER", "/usr/bin/chromedriver", "chromedriver");
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("viewer-test");
    std::fs::create_dir_all(&out).expect("output folder");
    let profile = out.join(format!("profile-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&profile);

    let mut config = ServeConfig::default();
    config.port = 0;
    let server = bind(config).await.expect("bind the viewer");
    let url = server.url();
    tokio::spawn(server.run());

    let driver = start_driver(&chromedriver, &out.join("chromedriver.log"));
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        json!({
            "binary": chromium,
            "args": [
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--window-size=1440,900", "--force-device-scale-factor=1", "--hide-scrollbars",
                format!("--user-data-dir={}", profile.display()),
            ],
        }),
    );
    let connector = hyper_util::client::legacy::connect::HttpConnector::new();
    let client = ClientBuilder::new(connector)
        .capabilities(caps)
        .connect(&format!("http://127.0.0.1:{}", driver.port))
        .await
        .unwrap_or_else(|e| {
            panic!(
                "the browser could not start through chromedriver: {e} (see {})",
                out.join("chromedriver.log").display()
            )
        });

    let result = AssertUnwindSafe(run(&client, &url, &out)).catch_unwind().await;
    let _ = client.close().await;
    drop(driver);
    let _ = std::fs::remove_dir_all(&profile);
    match result {
        Ok(Ok(())) => {}
        Ok(Err(e)) => panic!("{e}"),
        Err(panic) => std::panic::resume_unwind(panic),
    }
    eprintln!("browser test took {:.1} s", t0.elapsed().as_secs_f64());
}

async fn run(client: &Client, url: &str, out: &Path) -> Result<(), String> {
    client.goto(url).await.map_err(|e| format!("cannot load {url}: {e}"))?;
    let title = client.title().await.map_err(|e| e.to_string())?;
    assert!(title.contains("altruist"), "title {title:?}");

    // The page connects, receives the raster and frames, and draws robots.
    wait_for(
        client,
        "the first frames",
        "const s = window.altruist && window.altruist.state; return !!(s && s.raster && s.frame && s.server && s.frame.step > 0);",
        Duration::from_secs(15),
    )
    .await;
    let conn =
        client.find(Locator::Id("conn")).await.map_err(|e| e.to_string())?.text().await.map_err(|e| e.to_string())?;
    assert_eq!(conn, "connected");
    let counts = wait_for(
        client,
        "robots drawn on the canvas",
        &format!("const c = (() => {{ {COUNT_PIXELS} }})(); return c.reduce((a, b) => a + b, 0) > 0 ? c : null;"),
        Duration::from_secs(10),
    )
    .await;
    let counts: Vec<u64> = serde_json::from_value(counts).map_err(|e| e.to_string())?;
    eprintln!("task-coloured pixels: {counts:?}");
    let robots = js(client, "return window.altruist.state.frame.n;").await.as_u64().unwrap_or(0);
    let total: u64 = counts.iter().sum();
    assert!(robots == 50 && total >= 5 * robots, "{robots} robots drawn as {total} task-coloured pixels: {counts:?}");

    // Pause stops the counter shown on the page; play advances it.
    client.find(Locator::Id("pause")).await.map_err(|e| e.to_string())?.click().await.map_err(|e| e.to_string())?;
    wait_for(
        client,
        "paused",
        "return document.getElementById('run-state').textContent === 'paused';",
        Duration::from_secs(5),
    )
    .await;
    tokio::time::sleep(Duration::from_millis(200)).await;
    let paused = shown_step(client).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(shown_step(client).await, paused, "the step counter stands still while paused");
    client.find(Locator::Id("play")).await.map_err(|e| e.to_string())?.click().await.map_err(|e| e.to_string())?;
    wait_for(
        client,
        "the step counter to advance",
        &format!("return Number(document.getElementById('step').textContent) >= {};", paused + 10),
        Duration::from_secs(10),
    )
    .await;

    // Moving the α slider changes the simulation's α: the page shows the server-confirmed value.
    let before = js(client, "return document.getElementById('alpha-value').textContent;").await;
    assert_eq!(before, json!("0.7"));
    js(
        client,
        "const el = document.getElementById('alpha'); el.value = '0.35';
         el.dispatchEvent(new Event('input', { bubbles: true }));
         el.dispatchEvent(new Event('change', { bubbles: true })); return true;",
    )
    .await;
    wait_for(
        client,
        "the server to confirm α = 0.35",
        "return document.getElementById('alpha-value').textContent === '0.35';",
        Duration::from_secs(5),
    )
    .await;
    let alpha = js(client, "return window.altruist.state.server.params.alpha;").await;
    assert!((alpha.as_f64().unwrap_or(0.0) - 0.35).abs() < 1e-6, "server α {alpha}");
    let note = js(client, "return document.getElementById('note').textContent;").await;
    assert!(note.as_str().unwrap_or("").contains("applied live"), "note {note}");

    // The robot count applies on reset: the page says so, and Reset applies it.
    js(
        client,
        "const el = document.getElementById('robots'); el.value = '150';
         el.dispatchEvent(new Event('change', { bubbles: true })); return true;",
    )
    .await;
    wait_for(
        client,
        "the pending robot count",
        "const p = document.getElementById('pending'); return !p.hidden && p.textContent.includes('150 robots');",
        Duration::from_secs(5),
    )
    .await;
    assert_eq!(js(client, "return window.altruist.state.frame.n;").await, json!(50), "not before the reset");
    client.find(Locator::Id("reset")).await.map_err(|e| e.to_string())?.click().await.map_err(|e| e.to_string())?;
    wait_for(
        client,
        "150 robots after the reset",
        "const s = window.altruist.state; return s.frame.n === 150 && s.frame.epoch === s.server.epoch
           && document.getElementById('pending').hidden && document.getElementById('robots-value').textContent === '150';",
        Duration::from_secs(10),
    )
    .await;
    let alpha = js(client, "return document.getElementById('alpha-value').textContent;").await;
    assert_eq!(alpha, json!("0.35"), "a live change survives the reset");

    // Run on to a busy state, with the Z surface and the signal ranges on.
    client.find(Locator::Id("show-z")).await.map_err(|e| e.to_string())?.click().await.map_err(|e| e.to_string())?;
    client
        .find(Locator::Id("show-rings"))
        .await
        .map_err(|e| e.to_string())?
        .click()
        .await
        .map_err(|e| e.to_string())?;
    js(client, "const s = document.getElementById('speed'); s.value = '300'; s.dispatchEvent(new Event('change')); return true;")
        .await;
    wait_for(
        client,
        "the run to reach step 500",
        "return Number(document.getElementById('step').textContent) >= 500 && window.altruist.state.z !== null;",
        Duration::from_secs(30),
    )
    .await;
    // A moment with signals in the air makes a better picture: slow down, and pause from inside the
    // page as soon as a few robots emit. The dynamics decide, so this never fails.
    js(client, "const s = document.getElementById('speed'); s.value = '30'; s.dispatchEvent(new Event('change')); return true;")
        .await;
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(8) {
        let paused = js(
            client,
            "if (window.altruist.state.frame.emitting >= 4) { document.getElementById('pause').click(); return true; }
             return false;",
        )
        .await;
        if paused == json!(true) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(15)).await;
    }
    client.find(Locator::Id("pause")).await.map_err(|e| e.to_string())?.click().await.map_err(|e| e.to_string())?;
    wait_for(
        client,
        "paused",
        "return document.getElementById('run-state').textContent === 'paused';",
        Duration::from_secs(5),
    )
    .await;
    tokio::time::sleep(Duration::from_millis(200)).await;

    // Clicking a robot shows it in the inspector: the one with the most neighbours in the left half,
    // away from the edges (the inspector then sits on the right).
    let target = js(
        client,
        "const f = window.altruist.state.frame; let best = 0, most = -1;
         for (let i = 0; i < f.n; i++) {
           const bx = f.pos[2*i] - f.base[0], by = f.pos[2*i+1] - f.base[1];
           if (bx*bx + by*by < 100 || f.pos[2*i] < 30 || f.pos[2*i] > 80 || f.pos[2*i+1] < 12 || f.pos[2*i+1] > 88) continue;
           let k = 0;
           for (let j = 0; j < f.n; j++) {
             const dx = f.pos[2*j] - f.pos[2*i], dy = f.pos[2*j+1] - f.pos[2*i+1];
             if (dx*dx + dy*dy <= f.signalRange * f.signalRange) k++;
           }
           if (k > most) { most = k; best = i; }
         }
         const p = window.altruist.screenOf(best); return { id: best, x: p.x, y: p.y };",
    )
    .await;
    let id = target["id"].as_u64().unwrap_or(0);
    let (x, y) = (target["x"].as_f64().unwrap_or(0.0), target["y"].as_f64().unwrap_or(0.0));
    let mouse = MouseActions::new("mouse".into())
        .then(PointerAction::MoveTo { duration: None, x: x.round(), y: y.round() })
        .then(PointerAction::Down { button: MOUSE_BUTTON_LEFT })
        .then(PointerAction::Up { button: MOUSE_BUTTON_LEFT });
    client.perform_actions(mouse).await.map_err(|e| format!("click on the robot: {e}"))?;
    wait_for(
        client,
        "the inspector to show the clicked robot",
        &format!("const t = document.getElementById('inspector').textContent; return t.includes('#{id}') && t.includes('energy');"),
        Duration::from_secs(5),
    )
    .await;
    let inspector = js(client, "return document.getElementById('inspector').textContent;").await;
    for field in ["P", "I", "ΔI", "S(ΔI)", "energy", "load", "emitting", "neighbours"] {
        assert!(inspector.as_str().unwrap_or("").contains(field), "inspector lacks {field}: {inspector}");
    }
    let task = js(client, "return window.altruist.state.robot.task;").await;
    let task = task.as_str().unwrap_or("?");
    assert!(inspector.as_str().unwrap_or("").contains(task), "inspector names the task {task}: {inspector}");
    tokio::time::sleep(Duration::from_millis(300)).await;

    let error_shown = js(client, "return !document.getElementById('error').hidden;").await;
    assert_eq!(error_shown, json!(false), "no error banner");

    let png = client.screenshot().await.map_err(|e| format!("screenshot: {e}"))?;
    assert!(png.starts_with(b"\x89PNG"), "a PNG screenshot");
    let shot = out.join("viewer.png");
    std::fs::write(&shot, &png).map_err(|e| format!("write {}: {e}", shot.display()))?;
    eprintln!("screenshot: {}", shot.display());
    if std::env::var("ALTRUIST_UPDATE_SCREENSHOT").is_ok_and(|v| v == "1") {
        let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/img/viewer.png");
        std::fs::create_dir_all(docs.parent().unwrap_or(Path::new("."))).map_err(|e| e.to_string())?;
        std::fs::write(&docs, &png).map_err(|e| format!("write {}: {e}", docs.display()))?;
        eprintln!("copied to {}", docs.display());
    }

    // The view encodes as PNG (what Save PNG downloads).
    let size = client
        .execute_async(
            "const done = arguments[arguments.length - 1];
             document.getElementById('world').toBlob(b => done(b ? b.size : 0), 'image/png');",
            vec![],
        )
        .await
        .map_err(|e| format!("toBlob: {e}"))?;
    assert!(size.as_u64().unwrap_or(0) > 1000, "the canvas encodes as a PNG: {size}");

    // A scenario file from the disk, through the file input.
    let mut scenario = altruist_sim::Scenario::builtin("corridor").expect("corridor");
    scenario.name = "browser-corridor".into();
    scenario.robots.count = 12;
    let file = out.join("browser-corridor.toml");
    std::fs::write(&file, scenario.to_toml_string()).map_err(|e| e.to_string())?;
    let input = client.find(Locator::Id("scenario-file")).await.map_err(|e| e.to_string())?;
    input.send_keys(&file.display().to_string()).await.map_err(|e| format!("choose the file: {e}"))?;
    wait_for(
        client,
        "the loaded scenario",
        "const s = window.altruist.state; return s.server.scenario === 'browser-corridor' && s.frame.n === 12
           && s.frame.epoch === s.server.epoch && document.getElementById('scenario').value === 'browser-corridor';",
        Duration::from_secs(10),
    )
    .await;

    // A built-in scenario through the picker.
    js(
        client,
        "const s = document.getElementById('scenario'); s.value = 'extractor'; s.dispatchEvent(new Event('change')); return true;",
    )
    .await;
    wait_for(
        client,
        "the extractor again",
        "const s = window.altruist.state; return s.server.scenario === 'extractor' && s.frame.n === 50 && s.frame.epoch === s.server.epoch;",
        Duration::from_secs(10),
    )
    .await;
    let error_shown = js(client, "return !document.getElementById('error').hidden;").await;
    assert_eq!(error_shown, json!(false), "no error banner");

    // A value the server refuses is shown on the page, and the page goes on.
    js(client, "window.altruist.send({ cmd: 'set', alpha: 1.5 }); return true;").await;
    let shown = wait_for(
        client,
        "the server's error on the page",
        "const e = document.getElementById('error'); return e.hidden ? null : e.textContent;",
        Duration::from_secs(5),
    )
    .await;
    assert!(shown.as_str().unwrap_or("").contains("alpha = 1.5 is out of range"), "{shown}");
    client.find(Locator::Id("step-once")).await.map_err(|e| e.to_string())?.click().await.map_err(|e| e.to_string())?;
    wait_for(
        client,
        "a step after the error",
        "return window.altruist.state.server.playing === false && window.altruist.state.server.step > 0;",
        Duration::from_secs(5),
    )
    .await;
    Ok(())
}
