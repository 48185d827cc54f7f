//! The browser-test harness of the workspace, one copy for the viewer's page
//! (`crates/viewer/tests/browser.rs`) and the static site (`tests/web_site.rs`): Debian's headless
//! Chromium driven through chromedriver (WebDriver), found at `/usr/bin` or at the paths in
//! `ALTRUIST_CHROMIUM` and `ALTRUIST_CHROMEDRIVER`.
//!
//! The tests that use it fail — they never skip — when Chromium or chromedriver is missing or the
//! browser cannot start ([`INSTALL`] says how to install them). A test-only crate
//! (`publish = false`): its helpers panic with the reason instead of returning errors.
//!
//! ```no_run
//! use std::time::Duration;
//! use altruist_test_support::{Browser, wait_for};
//!
//! # #[tokio::main(flavor = "current_thread")]
//! # async fn main() {
//! let out = std::env::temp_dir().join("browser-test");
//! let browser = Browser::start(&out, "doc", 1280, 800).await;
//! browser.client.goto("http://127.0.0.1:8080/").await.expect("loads");
//! wait_for(&browser.client, "the page", "return document.readyState === 'complete';", Duration::from_secs(10), None)
//!     .await;
//! browser.close().await;
//! # }
//! ```

#![forbid(unsafe_code)]

use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use fantoccini::{Client, ClientBuilder};
use serde_json::{Value, json};

/// How to install the browser, for the failure messages.
pub const INSTALL: &str = "install them with `apt-get install -y chromium chromium-driver`";

/// Kills chromedriver (and so its browser) when the test ends, however it ends.
#[derive(Debug)]
pub struct Driver {
    child: Child,
    /// The port it listens on, on 127.0.0.1.
    pub port: u16,
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The path of a tool: `var` if set, else `default`; fails the test when it is not a file.
pub fn tool(var: &str, default: &str, what: &str) -> PathBuf {
    let path = std::env::var_os(var).map(PathBuf::from).unwrap_or_else(|| PathBuf::from(default));
    assert!(
        path.is_file(),
        "{what} not found at {} (set {var} to its path, or {INSTALL}); this test needs a real browser and does not skip",
        path.display()
    );
    path
}

/// Chromium's path (`ALTRUIST_CHROMIUM`, default `/usr/bin/chromium`).
pub fn chromium() -> PathBuf {
    tool("ALTRUIST_CHROMIUM", "/usr/bin/chromium", "Chromium")
}

/// chromedriver's path (`ALTRUIST_CHROMEDRIVER`, default `/usr/bin/chromedriver`).
pub fn chromedriver() -> PathBuf {
    tool("ALTRUIST_CHROMEDRIVER", "/usr/bin/chromedriver", "chromedriver")
}

/// A free port on 127.0.0.1.
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("a free port")
}

/// Starts `chromedriver` on a free loopback port, logging to `log`, and waits until it listens.
pub fn start_driver(chromedriver: &Path, log: &Path) -> Driver {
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

/// Headless Chromium at `width × height` (device scale 1), through `driver`, with its profile in
/// `profile`.
pub async fn connect(driver: &Driver, chromium: &Path, profile: &Path, width: u32, height: u32) -> Client {
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        json!({
            "binary": chromium,
            "args": [
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
                format!("--window-size={width},{height}"), "--force-device-scale-factor=1", "--hide-scrollbars",
                format!("--user-data-dir={}", profile.display()),
            ],
        }),
    );
    let connector = hyper_util::client::legacy::connect::HttpConnector::new();
    ClientBuilder::new(connector)
        .capabilities(caps)
        .connect(&format!("http://127.0.0.1:{}", driver.port))
        .await
        .unwrap_or_else(|e| panic!("the browser could not start through chromedriver: {e} (see its log)"))
}

/// A running browser: its WebDriver client, chromedriver and profile folder, removed on
/// [`Browser::close`].
#[derive(Debug)]
pub struct Browser {
    /// The WebDriver session.
    pub client: Client,
    /// chromedriver; dropping it ends the browser.
    pub driver: Driver,
    /// The browser's profile folder.
    pub profile: PathBuf,
}

impl Browser {
    /// Chromium at `width × height`, its chromedriver log (`chromedriver-TAG.log`) and profile
    /// under `out`.
    pub async fn start(out: &Path, tag: &str, width: u32, height: u32) -> Browser {
        let (chromium, chromedriver) = (chromium(), chromedriver());
        std::fs::create_dir_all(out).expect("output folder");
        let profile = out.join(format!("profile-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&profile);
        let driver = start_driver(&chromedriver, &out.join(format!("chromedriver-{tag}.log")));
        let client = connect(&driver, &chromium, &profile, width, height).await;
        Browser { client, driver, profile }
    }

    /// Closes the session, ends chromedriver and removes the profile.
    pub async fn close(self) {
        let _ = self.client.close().await;
        drop(self.driver);
        let _ = std::fs::remove_dir_all(&self.profile);
    }
}

/// Runs `script` in the page; fails the test when it throws.
pub async fn js(client: &Client, script: &str) -> Value {
    client.execute(script, vec![]).await.unwrap_or_else(|e| panic!("script failed: {e}\n{script}"))
}

/// Runs `script` every 50 ms until it returns something other than `null` or `false`, and
/// returns that; fails the test after `timeout`, with what `detail` (a script) says then.
pub async fn wait_for(client: &Client, what: &str, script: &str, timeout: Duration, detail: Option<&str>) -> Value {
    let t0 = Instant::now();
    loop {
        let v = js(client, script).await;
        if !(v.is_null() || v == json!(false)) {
            return v;
        }
        if t0.elapsed() >= timeout {
            let detail = match detail {
                Some(d) => format!("; {}", js(client, d).await),
                None => String::new(),
            };
            panic!("timed out after {timeout:?} waiting for {what}{detail}");
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}
