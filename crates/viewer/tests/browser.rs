//! The page in a real browser: Debian's headless Chromium driven through chromedriver (WebDriver).
//!
//! This test fails — it never skips — when Chromium or chromedriver is missing or the browser
//! cannot start. Install them with `apt-get install -y chromium chromium-driver`; override the
//! paths with `ALTRUIST_CHROMIUM` and `ALTRUIST_CHROMEDRIVER`. With `ALTRUIST_UPDATE_SCREENSHOT=1`
//! the screenshots are also copied to `docs/img/` (`viewer.png`, `viewer-1440.png`,
//! `viewer-390.png`, …), where `docs/VIEWER.md` shows them.

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use altruist_test_support::{Browser, js};
use altruist_viewer::{ServeConfig, bind};
use fantoccini::actions::{InputSource, KeyAction, KeyActions, MOUSE_BUTTON_LEFT, MouseActions, PointerAction};
use fantoccini::key::Key;
use fantoccini::{Client, Locator};
use futures_util::{FutureExt, StreamExt};
use serde_json::{Value, json};

async fn wait_for(client: &Client, what: &str, script: &str, timeout: Duration) -> Value {
    altruist_test_support::wait_for(client, what, script, timeout, None).await
}

async fn shown_step(client: &Client) -> u64 {
    let text = client.find(Locator::Id("step")).await.expect("#step").text().await.expect("text");
    text.trim().parse().unwrap_or_else(|_| panic!("#step shows {text:?}"))
}

/// Pixels of the world canvas within 2 levels of each task colour.
const COUNT_PIXELS: &str = r#"
const c = document.getElementById('world');
const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
const colours = window.altruist.page.colours.map(h => [1, 3, 5].map(i => parseInt(h.slice(i, i + 2), 16)));
const counts = colours.map(() => 0);
for (let p = 0; p < d.length; p += 4) {
  for (let k = 0; k < colours.length; k++) {
    const q = colours[k];
    if (Math.abs(d[p] - q[0]) <= 2 && Math.abs(d[p + 1] - q[1]) <= 2 && Math.abs(d[p + 2] - q[2]) <= 2) { counts[k]++; break; }
  }
}
return counts;
"#;

/// One browser at a time: the tests of this file share the machine's cores.
static ONE_BROWSER: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

/// Starts Chromium through chromedriver at `width × height`, runs `body` on it, and closes it
/// however `body` ends.
async fn with_browser<F, Fut>(tag: &str, width: u32, height: u32, body: F)
where
    F: FnOnce(Client, PathBuf) -> Fut,
    Fut: std::future::Future<Output = Result<(), String>>,
{
    let _one = ONE_BROWSER.lock().await;
    let t0 = Instant::now();
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("viewer-test");
    let browser = Browser::start(&out, tag, width, height).await;
    let result = AssertUnwindSafe(body(browser.client.clone(), out.clone())).catch_unwind().await;
    browser.close().await;
    match result {
        Ok(Ok(())) => {}
        Ok(Err(e)) => panic!("{e}"),
        Err(panic) => std::panic::resume_unwind(panic),
    }
    eprintln!("browser test {tag} took {:.1} s", t0.elapsed().as_secs_f64());
}

/// A viewer on a free loopback port, serving `config`; its URL.
async fn serve(mut config: ServeConfig) -> String {
    config.port = 0;
    let server = bind(config).await.expect("bind the viewer");
    let url = server.url();
    tokio::spawn(server.run());
    url
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_runs_in_headless_chromium() {
    let url = serve(ServeConfig::default()).await;
    with_browser("main", 1440, 900, |client, out| async move { run(&client, &url, &out).await }).await;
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
    // The top bar's description follows the live values, not the scenario file's words.
    let desc = js(client, "return document.getElementById('scenario-desc').textContent;").await;
    let desc = desc.as_str().unwrap_or("");
    assert!(desc.contains("150 robots") && desc.contains("α = 0.35") && !desc.contains("α = 0.7"), "{desc}");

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
    // The inspector never covers the map it describes.
    let covered =
        js(client, &format!("{BOXES} const a = box('inspector-card'), b = box('world'); return overlap(a, b);")).await;
    assert_eq!(covered, json!(0), "the inspector overlaps the map by {covered} px²");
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
    // A scenario change clears the inspector: its robot belonged to the old world.
    let cleared = js(
        client,
        "const s = window.altruist.state; return [s.selected, s.server.selected, document.getElementById('inspector-card').hidden];",
    )
    .await;
    assert_eq!(cleared, json!([null, null, true]), "the selection survived the scenario switch");
    // The corridor's robots have 10^9 energy: shown short, never running out of its cell.
    js(client, "window.altruist.select(0); return true;").await;
    let energy = wait_for(
        client,
        "the corridor robot in the inspector",
        "const t = document.getElementById('inspector').textContent; if (!t.includes('#0') || !t.includes('energy')) return null;
         const dds = [...document.querySelectorAll('#inspector dd')];
         return { overflow: dds.filter(d => d.scrollWidth > d.clientWidth + 1).map(d => d.textContent),
                  energy: dds[4].textContent, text: t };",
        Duration::from_secs(5),
    )
    .await;
    assert_eq!(energy["overflow"], json!([]), "inspector values cut off: {energy}");
    assert_eq!(energy["energy"], json!("1.00e9"), "{energy}");
    assert!(!energy["text"].as_str().unwrap_or("").contains("1000000000"), "{energy}");
    js(client, "window.altruist.select(null); return true;").await;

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

    // `-0.0` is α = 0, in the value, the note and the description.
    js(client, r#"window.altruist.send('{"cmd":"set","alpha":-0.0}'); return true;"#).await;
    let shown = wait_for(
        client,
        "α = 0",
        "const s = window.altruist.state.server; if (s.params.alpha !== 0) return null;
         return [document.getElementById('alpha-value').textContent, document.getElementById('note').textContent,
                 document.getElementById('scenario-desc').textContent];",
        Duration::from_secs(5),
    )
    .await;
    assert_eq!(shown[0], json!("0"));
    for text in [&shown[1], &shown[2]] {
        let t = text.as_str().unwrap_or("");
        assert!(t.contains("α = 0") && !t.contains("-0"), "{t}");
    }
    // A speed without a value is an error, not full speed.
    js(client, "document.getElementById('error').hidden = true; window.altruist.send({ cmd: 'speed' }); return true;")
        .await;
    let shown = wait_for(
        client,
        "the missing speed refused",
        "const e = document.getElementById('error'); return e.hidden ? null : e.textContent;",
        Duration::from_secs(5),
    )
    .await;
    assert!(shown.as_str().unwrap_or("").contains("steps_per_second"), "{shown}");
    let speed = js(client, "return window.altruist.state.server.steps_per_second;").await;
    assert_eq!(speed.as_f64(), Some(30.0), "the speed did not change");
    Ok(())
}

/// Page-geometry helpers for the scripts: `box(id)` (viewport rectangle), `overlap(a, b)` (area
/// in px²), and `overlaps()`: every pair of visible boxes of the layout that overlap, and every
/// box that runs out of the viewport.
const BOXES: &str = r#"
const box = (id) => { const r = document.getElementById(id).getBoundingClientRect(); return { l: r.left, t: r.top, r: r.right, b: r.bottom }; };
const overlap = (a, b) => Math.max(0, Math.min(a.r, b.r) - Math.max(a.l, b.l)) * Math.max(0, Math.min(a.b, b.b) - Math.max(a.t, b.t));
const overlaps = () => {
  const sel = ['#topbar > *', '#hud > *', '#view-tools > *', '#stop-banner > *', '.pane-head', '.pane canvas',
    '#inspector-card', '#legend > span', '#z-scale', '#panel'];
  const els = sel.flatMap((s) => [...document.querySelectorAll(s)]).filter((el) => {
    const r = el.getBoundingClientRect();
    const cs = getComputedStyle(el);
    return r.width > 0 && r.height > 0 && cs.visibility !== 'hidden' && r.right > 0 && r.left < innerWidth;
  });
  const name = (el) => el.id ? `#${el.id}` : `${el.tagName.toLowerCase()}.${el.className}:${el.textContent.slice(0, 16)}`;
  const bad = [];
  for (let i = 0; i < els.length; i++) {
    const a = els[i].getBoundingClientRect();
    if (a.left < -0.5 || a.right > innerWidth + 0.5 || a.bottom > innerHeight + 0.5) bad.push(`${name(els[i])} out of the viewport`);
    for (let j = i + 1; j < els.length; j++) {
      if (els[i].contains(els[j]) || els[j].contains(els[i])) continue;
      const b = els[j].getBoundingClientRect();
      const area = overlap({ l: a.left, t: a.top, r: a.right, b: a.bottom }, { l: b.left, t: b.top, r: b.right, b: b.bottom });
      if (area > 1) bad.push(`${name(els[i])} × ${name(els[j])}: ${area.toFixed(0)} px²`);
    }
  }
  if (document.documentElement.scrollWidth > innerWidth) bad.push(`page ${document.documentElement.scrollWidth} px wide`);
  return bad;
};
"#;

/// The first `n` items of a JSON array.
fn first(v: &Value, n: usize) -> Vec<Value> {
    v.as_array().map(|a| a.iter().take(n).cloned().collect()).unwrap_or_default()
}

async fn click(client: &Client, id: &str) -> Result<(), String> {
    client
        .find(Locator::Id(id))
        .await
        .map_err(|e| format!("#{id}: {e}"))?
        .click()
        .await
        .map_err(|e| format!("click #{id}: {e}"))
}

/// Presses `key` on whatever has the focus.
async fn press(client: &Client, key: char) -> Result<(), String> {
    let keys =
        KeyActions::new("keyboard".into()).then(KeyAction::Down { value: key }).then(KeyAction::Up { value: key });
    client.perform_actions(keys).await.map_err(|e| format!("press {key:?}: {e}"))
}

/// Resizes the window so that the page's viewport is `width × height`.
async fn viewport(client: &Client, width: u32, height: u32) -> Result<(), String> {
    // The window's frame, if any, is the difference between its outer and inner sizes.
    let (mut outer_w, mut outer_h) = (width, height);
    for _ in 0..3 {
        client.set_window_size(outer_w, outer_h).await.map_err(|e| e.to_string())?;
        tokio::time::sleep(Duration::from_millis(100)).await;
        let inner = js(client, "return [innerWidth, innerHeight];").await;
        let (iw, ih) = (inner[0].as_i64().unwrap_or(0), inner[1].as_i64().unwrap_or(0));
        if (iw, ih) == (width as i64, height as i64) {
            break;
        }
        outer_w = (outer_w as i64 + width as i64 - iw).max(1) as u32;
        outer_h = (outer_h as i64 + height as i64 - ih).max(1) as u32;
    }
    let inner = js(client, "return [innerWidth, innerHeight];").await;
    assert_eq!(inner, json!([width, height]), "the viewport");
    tokio::time::sleep(Duration::from_millis(300)).await;
    Ok(())
}

/// Saves a screenshot as `name` in `out`, and in `docs/img/` with `ALTRUIST_UPDATE_SCREENSHOT=1`.
async fn screenshot(client: &Client, out: &Path, name: &str) -> Result<(), String> {
    let png = client.screenshot().await.map_err(|e| format!("screenshot: {e}"))?;
    assert!(png.starts_with(b"\x89PNG"), "a PNG screenshot");
    std::fs::write(out.join(name), &png).map_err(|e| e.to_string())?;
    if std::env::var("ALTRUIST_UPDATE_SCREENSHOT").is_ok_and(|v| v == "1") {
        let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/img").join(name);
        std::fs::write(&docs, &png).map_err(|e| format!("write {}: {e}", docs.display()))?;
        eprintln!("copied to {}", docs.display());
    }
    Ok(())
}

/// Loads scenario text through the page's file input.
async fn load_toml(client: &Client, out: &Path, scenario: &altruist_sim::Scenario) -> Result<(), String> {
    let file = out.join(format!("{}.toml", scenario.name));
    std::fs::write(&file, scenario.to_toml_string()).map_err(|e| e.to_string())?;
    let input = client.find(Locator::Id("scenario-file")).await.map_err(|e| e.to_string())?;
    input.send_keys(&file.display().to_string()).await.map_err(|e| format!("choose the file: {e}"))?;
    wait_for(
        client,
        "the loaded scenario",
        &format!(
            "const s = window.altruist.state; return s.server && s.server.scenario === '{}' && s.frame && s.frame.epoch === s.server.epoch;",
            scenario.name
        ),
        Duration::from_secs(10),
    )
    .await;
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_bench_in_headless_chromium() {
    let url = serve(ServeConfig::default()).await;
    with_browser("bench", 1440, 900, |client, out| async move { bench(&client, &url, &out).await }).await;
}

async fn bench(client: &Client, url: &str, out: &Path) -> Result<(), String> {
    client.goto(url).await.map_err(|e| format!("cannot load {url}: {e}"))?;
    wait_for(
        client,
        "the first frames",
        "const s = window.altruist && window.altruist.state; return !!(s && s.raster && s.frame && s.server && s.frame.step > 0);",
        Duration::from_secs(15),
    )
    .await;

    // Shortcuts after a click on a button (which keeps the focus in a browser).
    click(client, "pause").await?;
    wait_for(client, "paused", "return window.altruist.state.server.playing === false;", Duration::from_secs(5)).await;
    let focus = js(client, "return document.activeElement.tagName;").await;
    let before = js(client, "return window.altruist.state.server.step;").await.as_u64().unwrap_or(0);
    press(client, 's').await?;
    wait_for(
        client,
        "one step from `s`",
        &format!("return window.altruist.state.server.step === {};", before + 1),
        Duration::from_secs(5),
    )
    .await;
    press(client, ' ').await?;
    wait_for(client, "space plays", "return window.altruist.state.server.playing === true;", Duration::from_secs(5))
        .await;
    tokio::time::sleep(Duration::from_millis(400)).await;
    assert_eq!(
        js(client, "return window.altruist.state.server.playing;").await,
        json!(true),
        "space acted once, not also as a click on the focused button (focus was on {focus})"
    );
    press(client, ' ').await?;
    wait_for(client, "space pauses", "return window.altruist.state.server.playing === false;", Duration::from_secs(5))
        .await;
    // `f` fits after a click on the zoom button; Esc deselects after a click elsewhere.
    click(client, "zoom-in").await?;
    assert!(js(client, "return window.altruist.state.view.zoom;").await.as_f64().unwrap_or(0.0) > 1.2);
    press(client, 'f').await?;
    wait_for(client, "`f` fits", "return window.altruist.state.view.zoom === 1;", Duration::from_secs(5)).await;
    js(client, "window.altruist.select(5); return true;").await;
    click(client, "fit").await?;
    press(client, Key::Escape.into()).await?;
    wait_for(
        client,
        "Esc deselects",
        "return window.altruist.state.selected === null && document.getElementById('inspector-card').hidden;",
        Duration::from_secs(5),
    )
    .await;

    // Export: the run's metrics as CSV, the scenario (with the live α) as TOML.
    js(client, "window.altruist.send({ cmd: 'set', alpha: 0.45 }); return true;").await;
    wait_for(
        client,
        "α = 0.45",
        "return Math.abs(window.altruist.state.server.params.alpha - 0.45) < 1e-6;",
        Duration::from_secs(5),
    )
    .await;
    click(client, "export-csv").await?;
    let csv = wait_for(
        client,
        "the CSV export",
        "const e = window.altruist.page.lastExport; return e && e.what === 'metrics_csv' ? e : null;",
        Duration::from_secs(5),
    )
    .await;
    let step = js(client, "return window.altruist.state.server.step;").await.as_u64().unwrap_or(0);
    let text = csv["text"].as_str().unwrap_or("");
    assert!(text.starts_with("step,extracted,delivered"), "{}", &text[..text.len().min(200)]);
    assert_eq!(text.lines().count() as u64, step + 2, "a header and a row for each of the steps 0..={step}");
    click(client, "export-toml").await?;
    let toml = wait_for(
        client,
        "the TOML export",
        "const e = window.altruist.page.lastExport; return e && e.what === 'scenario_toml' ? e : null;",
        Duration::from_secs(5),
    )
    .await;
    let back = altruist_sim::Scenario::from_toml_str(toml["text"].as_str().unwrap_or("")).map_err(|e| e.to_string())?;
    assert_eq!((back.name.as_str(), back.model.alpha), ("extractor", 0.45));

    // Charts: the last 2,000 steps slide; "whole run" shows all of it, on a step axis.
    js(client, "const s = document.getElementById('speed'); s.value = 'max'; s.dispatchEvent(new Event('change')); return true;")
        .await;
    click(client, "play").await?;
    wait_for(
        client,
        "step 2600",
        "return window.altruist.state.frame.step >= 2600 || window.altruist.state.server.stop !== null;",
        Duration::from_secs(60),
    )
    .await;
    // The extractor's horizon is 2,000 steps: the run stopped there, with the two choices.
    let stop = wait_for(
        client,
        "the horizon stop",
        "const s = window.altruist.state.server; return s.stop ? [s.stop.reason, s.step, s.playing,
           document.getElementById('stop-banner').hidden, document.getElementById('stop-text').textContent] : null;",
        Duration::from_secs(10),
    )
    .await;
    assert_eq!(first(&stop, 4), [json!("horizon"), json!(2000), json!(false), json!(false)], "{stop}");
    assert!(stop[4].as_str().unwrap_or("").contains("2000 steps"), "{stop}");
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(js(client, "return window.altruist.state.frame.step;").await, json!(2000), "stopped at the horizon");
    click(client, "continue").await?;
    wait_for(client, "past the horizon", "return window.altruist.state.frame.step >= 2600;", Duration::from_secs(60))
        .await;
    assert_eq!(js(client, "return document.getElementById('stop-banner').hidden;").await, json!(true));
    let range = js(client, "return window.altruist.chartRange();").await;
    let (x0, x1) = (range[0].as_f64().unwrap_or(0.0), range[1].as_f64().unwrap_or(0.0));
    assert!(x1 >= 2600.0 && (x1 - x0 - 2000.0).abs() < 1.0, "the last 2,000 steps: {range}");
    click(client, "chart-whole").await?;
    let range = js(client, "return window.altruist.chartRange();").await;
    assert!(range[0].as_f64().unwrap_or(1e9) < 20.0, "the whole run: {range}");
    // The labels sit beside the plot: no line pixel left of the plot's box.
    let stray = js(
        client,
        "const c = document.getElementById('chart-delivered'); const g = c.getContext('2d');
         const d = g.getImageData(0, 0, c.width, c.height).data; let left = c.width;
         for (let y = 0; y < c.height; y++) for (let x = 0; x < c.width; x++) {
           const p = 4 * (y * c.width + x); if (d[p] === 0x1b && d[p + 1] === 0x7a && d[p + 2] === 0x43) left = Math.min(left, x);
         }
         return left;",
    )
    .await;
    assert!(stray.as_u64().unwrap_or(0) > 12, "the line starts at x = {stray}, under the value labels");
    click(client, "pause").await?;

    // Run again: the same scenario and seed from step 0, playing.
    let epoch = js(client, "return window.altruist.state.server.epoch;").await.as_u64().unwrap_or(0);
    js(client, "window.altruist.send({ cmd: 'speed', steps_per_second: null }); window.altruist.send({ cmd: 'play' }); return true;").await;
    js(client, "window.altruist.send({ cmd: 'reset' }); return true;").await;
    wait_for(client, "the stop again", "return window.altruist.state.server.stop !== null;", Duration::from_secs(60))
        .await;
    js(client, "window.altruist.send({ cmd: 'speed', steps_per_second: 30 }); return true;").await;
    // The stop is in the state before the page has drawn its banner: click once the button shows.
    wait_for(
        client,
        "the run-again button shown",
        "const b = document.getElementById('run-again'); return b !== null && b.offsetParent !== null && !b.disabled;",
        Duration::from_secs(30),
    )
    .await;
    click(client, "run-again").await?;
    wait_for(
        client,
        "a new run",
        &format!(
            "const s = window.altruist.state.server; return s.epoch > {} && s.playing && s.stop === null;",
            epoch + 1
        ),
        Duration::from_secs(10),
    )
    .await;
    click(client, "pause").await?;

    // End of life: batteries that cannot last stop the run, and the page says so.
    let mut dry = altruist_sim::Scenario::builtin("extractor").expect("extractor");
    dry.name = "dry".into();
    dry.robots.count = 10;
    dry.robots.energy_max = 30.0;
    dry.robots.energy_per_step = 1.0;
    dry.robots.recharge_rate = 0.5;
    load_toml(client, out, &dry).await?;
    click(client, "play").await?;
    // The HUD is drawn on the next animation frame after the stop frame arrives: wait until it
    // shows the stop's step, so the end-of-life line read beside it belongs to the same frame.
    let life = wait_for(
        client,
        "out of energy",
        "const s = window.altruist.state.server; return s.stop && s.stop.reason === 'out_of_energy'
           && window.altruist.state.frame.step === s.stop.step
           && document.getElementById('step').textContent === String(s.stop.step)
           ? [document.getElementById('stop-text').textContent, document.getElementById('life').textContent] : null;",
        Duration::from_secs(30),
    )
    .await;
    assert!(life[0].as_str().unwrap_or("").contains("all 10 robots are out of energy"), "{life}");
    assert!(life[1].as_str().unwrap_or("").contains("10 of 10 out of energy"), "{life}");

    // Side by side: two robot types on the same seed.
    js(client, "const s = document.getElementById('scenario'); s.value = 'corridor'; s.dispatchEvent(new Event('change')); return true;")
        .await;
    wait_for(
        client,
        "the corridor",
        "return window.altruist.state.server.scenario === 'corridor';",
        Duration::from_secs(10),
    )
    .await;
    js(client, "window.altruist.send({ cmd: 'speed', steps_per_second: 60 }); return true;").await;
    click(client, "play").await?;
    click(client, "compare").await?;
    let both = wait_for(
        client,
        "two panes",
        "const [a, b] = window.altruist.panes; if (!(a.server && b.server && b.frame && b.frame.epoch === b.server.epoch
           && b.server.robot_type === 'random' && b.frame.step > 5)) return null;
         return [a.server.scenario, b.server.scenario, a.server.seed, b.server.seed, a.server.robot_type, b.server.robot_type,
                 document.getElementById('pane-b-head').textContent];",
        Duration::from_secs(20),
    )
    .await;
    assert_eq!(
        first(&both, 6),
        [json!("corridor"), json!("corridor"), json!(1), json!(1), json!("repulsion"), json!("random")],
        "{both}"
    );
    assert!(both[6].as_str().unwrap_or("").contains("random"), "{both}");
    let panes = js(
        client,
        &format!("{BOXES} return [overlap(box('world'), box('world-b')), box('world-b').r - box('world-b').l];"),
    )
    .await;
    assert_eq!(panes[0], json!(0), "the panes overlap");
    assert!(panes[1].as_f64().unwrap_or(0.0) > 300.0, "{panes}");
    // The same command reaches both: a pause stops both.
    click(client, "pause").await?;
    wait_for(
        client,
        "both paused",
        "const [a, b] = window.altruist.panes; return a.server.playing === false && b.server.playing === false;",
        Duration::from_secs(5),
    )
    .await;
    let bad = js(client, &format!("{BOXES} return overlaps();")).await;
    assert_eq!(bad, json!([]), "overlapping boxes side by side at 1440 px");
    screenshot(client, out, "viewer-compare-1440.png").await?;
    click(client, "compare").await?;
    wait_for(client, "one pane", "return document.getElementById('pane-b').hidden;", Duration::from_secs(5)).await;

    // Layouts: no overlapping boxes from 4K to 390 px, the controls in a drawer when narrow.
    js(client, "const s = document.getElementById('scenario'); s.value = 'extractor'; s.dispatchEvent(new Event('change')); return true;")
        .await;
    wait_for(client, "the extractor", "const s = window.altruist.state; return s.server.scenario === 'extractor' && s.frame.epoch === s.server.epoch;", Duration::from_secs(10)).await;
    js(client, "window.altruist.send({ cmd: 'speed', steps_per_second: 30 }); window.altruist.send({ cmd: 'play' }); return true;").await;
    js(client, "window.altruist.select(7); return true;").await;
    wait_for(
        client,
        "the inspector",
        "return document.getElementById('inspector').textContent.includes('energy');",
        Duration::from_secs(5),
    )
    .await;
    for (w, h) in [(3840, 2160), (1440, 900), (900, 600), (390, 844)] {
        viewport(client, w, h).await?;
        let bad = js(client, &format!("{BOXES} return overlaps();")).await;
        assert_eq!(bad, json!([]), "overlapping boxes at {w} × {h}");
        let map = js(client, &format!("{BOXES} const b = box('world'); return [b.r - b.l, b.b - b.t];")).await;
        assert!(
            map[0].as_f64().unwrap_or(0.0) > 0.8 * w as f64 - 360.0 && map[1].as_f64().unwrap_or(0.0) > 150.0,
            "map {map} at {w}"
        );
        if w == 1440 {
            screenshot(client, out, "viewer-1440.png").await?;
        }
    }
    // At 390 px the controls are in a drawer: closed, then open over the page, usable.
    let panel = js(client, "return getComputedStyle(document.getElementById('panel')).visibility;").await;
    assert_eq!(panel, json!("hidden"), "the drawer starts closed");
    screenshot(client, out, "viewer-390.png").await?;
    click(client, "drawer-toggle").await?;
    tokio::time::sleep(Duration::from_millis(400)).await;
    let open = js(client, &format!("{BOXES} const p = box('panel'); return [p.l, p.r, getComputedStyle(document.getElementById('panel')).visibility];")).await;
    assert!(
        open[0].as_f64().unwrap_or(-1.0) >= 0.0
            && open[1].as_f64().unwrap_or(1e9) <= 390.5
            && open[2] == json!("visible"),
        "{open}"
    );
    click(client, "pause").await?;
    wait_for(
        client,
        "paused from the drawer",
        "return window.altruist.state.server.playing === false;",
        Duration::from_secs(5),
    )
    .await;
    screenshot(client, out, "viewer-390-drawer.png").await?;
    let error_shown = js(client, "return !document.getElementById('error').hidden;").await;
    assert_eq!(error_shown, json!(false), "no error banner");
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_busy_server_is_named_as_the_reason() {
    let mut config = ServeConfig::default();
    config.caps.max_simulations = 1;
    let url = serve(config).await;
    // One tab holds the only simulation.
    let ws_url = url.replace("http://", "ws://") + "ws";
    let (mut holder, _) = tokio_tungstenite::connect_async(ws_url).await.expect("the first tab");
    let hello = holder.next().await.expect("a message").expect("ok");
    assert!(hello.to_text().unwrap_or("").contains("hello"));
    with_browser("busy", 1024, 700, |client, _out| async move {
        client.goto(&url).await.map_err(|e| e.to_string())?;
        let shown = wait_for(
            &client,
            "the reason on the page",
            "const e = document.getElementById('error'); return e.hidden ? null : document.getElementById('error-text').textContent;",
            Duration::from_secs(10),
        )
        .await;
        let shown = shown.as_str().unwrap_or("");
        assert!(shown.contains("too many live simulations") && shown.contains("at most 1"), "{shown}");
        tokio::time::sleep(Duration::from_millis(500)).await;
        let still = js(&client, "return document.getElementById('error-text').textContent;").await;
        assert_eq!(still.as_str(), Some(shown), "the reason stays, not replaced by “the connection closed”");
        Ok(())
    })
    .await;
    drop(holder);
}
