//! The live viewer of a run played elsewhere (robots as processes): a page that plots each
//! robot's last signal as a dot coloured by `I`, with its age, and `/live.json`, the same table as
//! JSON. The table comes from a [`LiveSource`] the caller gives (the command line feeds it from
//! `altruist-swarm`'s Zenoh watcher), so this crate knows nothing of the network it comes over.
//!
//! ```
//! use std::sync::Arc;
//! use altruist_viewer::live::{LiveConfig, LiveRobot, LiveTable, bind_live};
//!
//! # #[tokio::main(flavor = "current_thread")]
//! # async fn main() -> Result<(), altruist_viewer::ViewerError> {
//! let source = Arc::new(|| LiveTable { source: "demo".into(), ..LiveTable::default() });
//! let mut config = LiveConfig::default();
//! config.port = 0;
//! let server = bind_live(config, source).await?;
//! assert!(server.url().starts_with("http://127.0.0.1:"));
//! # let _ = LiveRobot::default();
//! # Ok(())
//! # }
//! ```

use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;

use axum::Router;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, Uri, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use serde::Serialize;
use tokio::net::TcpListener;

use crate::server::{Guard, asset, check_request};
use crate::{ViewerError, authority, is_loopback};

/// One robot's last signal, as the page shows it.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LiveRobot {
    /// The robot.
    pub robot_id: u32,
    /// The step its last signal is for.
    pub step: u64,
    /// The cell `(cx, cy)` it was published under.
    pub cell: [u32; 2],
    /// Its centre, x.
    pub x: f32,
    /// Its centre, y.
    pub y: f32,
    /// `I`.
    pub intensity: f32,
    /// `ΔI`.
    pub variation: f32,
    /// `S(ΔI)`.
    pub sign: f32,
    /// Whether it emits.
    pub emitting: bool,
    /// Steps behind the newest signal.
    pub age_steps: u64,
    /// Seconds since it came.
    pub age_seconds: f64,
}

/// The table `/live.json` returns.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LiveTable {
    /// What is watched (e.g. `swarm @ tcp/127.0.0.1:7447`).
    pub source: String,
    /// The world's size, for the plot (`None`: fit the robots).
    pub world: Option<[f32; 2]>,
    /// The newest step of any robot.
    pub newest_step: Option<u64>,
    /// Messages taken into the table.
    pub signals: u64,
    /// Messages dropped as malformed.
    pub malformed: u64,
    /// Each robot, by id.
    pub robots: Vec<LiveRobot>,
}

/// Where the table comes from: asked once per request, so it should be quick (a lock and a copy).
pub trait LiveSource: Send + Sync + 'static {
    /// The table now.
    fn table(&self) -> LiveTable;
}

impl<F: Fn() -> LiveTable + Send + Sync + 'static> LiveSource for F {
    fn table(&self) -> LiveTable {
        self()
    }
}

/// How to serve the live viewer.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct LiveConfig {
    /// Address or name to bind. (default: `127.0.0.1`)
    pub host: String,
    /// Port; 0 picks a free one. (default: 8080)
    pub port: u16,
    /// A secret every request must carry (`?token=…`); see [`crate::ServeConfig::token`].
    pub token: Option<String>,
    /// The `Host` names accepted when `host` is not loopback.
    pub allowed_hosts: Vec<String>,
}

impl Default for LiveConfig {
    fn default() -> Self {
        LiveConfig { host: "127.0.0.1".into(), port: 8080, token: None, allowed_hosts: Vec::new() }
    }
}

struct Shared {
    guard: Guard,
    source: Arc<dyn LiveSource>,
}

/// A bound live viewer: [`LiveServer::url`] is known, [`LiveServer::run_until`] serves.
pub struct LiveServer {
    listener: TcpListener,
    addr: SocketAddr,
    shared: Arc<Shared>,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer").field("addr", &self.addr).finish_non_exhaustive()
    }
}

/// Binds the address of `config` for the table of `source`, without serving yet.
pub async fn bind_live(config: LiveConfig, source: Arc<dyn LiveSource>) -> Result<LiveServer, ViewerError> {
    let serve = crate::ServeConfig {
        host: config.host.clone(),
        token: config.token.clone(),
        allowed_hosts: config.allowed_hosts.clone(),
        ..crate::ServeConfig::default()
    };
    crate::check_protection(&serve)?;
    let wanted = format!("{}:{}", config.host, config.port);
    let host = config.host.trim_start_matches('[').trim_end_matches(']').to_string();
    let listener = TcpListener::bind((host.as_str(), config.port))
        .await
        .map_err(|source| ViewerError::Bind { addr: wanted.clone(), source })?;
    let addr = listener.local_addr().map_err(|source| ViewerError::Bind { addr: wanted, source })?;
    let guard =
        Guard { loopback_only: is_loopback(&config.host), allowed_hosts: config.allowed_hosts, token: config.token };
    Ok(LiveServer { listener, addr, shared: Arc::new(Shared { guard, source }) })
}

impl LiveServer {
    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's URL, with `?token=…` when there is a token.
    pub fn url(&self) -> String {
        match &self.shared.guard.token {
            Some(t) => format!("http://{}/?token={t}", authority(self.addr)),
            None => format!("http://{}/", authority(self.addr)),
        }
    }

    /// Serves until the process ends.
    pub async fn run(self) -> Result<(), ViewerError> {
        self.run_until(crate::never()).await
    }

    /// Serves until `shutdown` completes.
    pub async fn run_until(self, shutdown: impl Future<Output = ()> + Send + 'static) -> Result<(), ViewerError> {
        let app = Router::new()
            .route("/", get(index))
            .route("/index.html", get(index))
            .route("/live.js", get(script))
            .route("/live.json", get(table))
            .with_state(self.shared);
        axum::serve(self.listener, app).with_graceful_shutdown(shutdown).await?;
        Ok(())
    }
}

async fn index(State(shared): State<Arc<Shared>>, headers: HeaderMap, uri: Uri) -> Response {
    match check_request(&shared.guard, &headers, Some(&uri), false) {
        Ok(()) => asset("text/html; charset=utf-8", LIVE_HTML),
        Err(r) => r,
    }
}

async fn script(State(shared): State<Arc<Shared>>, headers: HeaderMap) -> Response {
    match check_request(&shared.guard, &headers, None, false) {
        Ok(()) => asset("text/javascript; charset=utf-8", LIVE_JS),
        Err(r) => r,
    }
}

async fn table(State(shared): State<Arc<Shared>>, headers: HeaderMap, uri: Uri) -> Response {
    if let Err(r) = check_request(&shared.guard, &headers, Some(&uri), false) {
        return r;
    }
    let body = serde_json::to_string(&shared.source.table()).unwrap_or_else(|_| "{}".into());
    let mut r = body.into_response();
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static("application/json"));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    r
}

const LIVE_HTML: &str = r##"<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>altruist — live swarm</title>
<script src="live.js" defer></script>
</head>
<body>
<h1>Live swarm: <span id="source">…</span></h1>
<p id="status">waiting for signals…</p>
<canvas id="plot" width="640" height="480"></canvas>
<p>Dots: robots at their last signal's position, coloured by I (blue −1, grey 0, red +1); a ring: emitting.
Faded: older than the newest step.</p>
<table id="robots">
<thead><tr><th>id</th><th>step</th><th>age (steps)</th><th>age (s)</th><th>x</th><th>y</th><th>I</th><th>ΔI</th><th>S</th><th>emitting</th><th>cell</th></tr></thead>
<tbody></tbody>
</table>
</body>
</html>
"##;

const LIVE_JS: &str = r##""use strict";
// Polls live.json (with the page's ?token=…) and draws the table.
const canvas = document.getElementById("plot");
const ctx = canvas.getContext("2d");
function colour(i) {
  const t = Math.max(-1, Math.min(1, i));
  const mix = (a, b) => Math.round(a + (b - a) * Math.abs(t));
  return t >= 0 ? `rgb(${mix(150, 220)},${mix(150, 40)},${mix(150, 40)})`
                : `rgb(${mix(150, 40)},${mix(150, 80)},${mix(150, 220)})`;
}
function draw(table) {
  document.getElementById("source").textContent = table.source;
  const newest = table.newest_step === null ? "—" : table.newest_step;
  document.getElementById("status").textContent =
    `${table.robots.length} robots, newest step ${newest}, ${table.signals} signals, ${table.malformed} malformed`;
  let [w, h] = table.world || [0, 0];
  let x0 = 0, y0 = 0;
  if (!table.world && table.robots.length) {
    const xs = table.robots.map(r => r.x), ys = table.robots.map(r => r.y);
    x0 = Math.min(...xs) - 1; y0 = Math.min(...ys) - 1;
    w = Math.max(...xs) + 1 - x0; h = Math.max(...ys) + 1 - y0;
  }
  const k = Math.min(canvas.width / Math.max(w, 1e-6), canvas.height / Math.max(h, 1e-6));
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  ctx.strokeStyle = "#888";
  ctx.strokeRect(0, 0, w * k, h * k);
  for (const r of table.robots) {
    const px = (r.x - x0) * k, py = (r.y - y0) * k;
    ctx.globalAlpha = r.age_steps === 0 ? 1 : 0.35;
    ctx.fillStyle = colour(r.intensity);
    ctx.beginPath(); ctx.arc(px, py, 4, 0, 2 * Math.PI); ctx.fill();
    if (r.emitting) { ctx.strokeStyle = "#000"; ctx.beginPath(); ctx.arc(px, py, 6, 0, 2 * Math.PI); ctx.stroke(); }
  }
  ctx.globalAlpha = 1;
  const body = document.querySelector("#robots tbody");
  body.replaceChildren(...table.robots.map(r => {
    const tr = document.createElement("tr");
    for (const v of [r.robot_id, r.step, r.age_steps, r.age_seconds.toFixed(2), r.x.toFixed(2), r.y.toFixed(2),
                     r.intensity.toFixed(3), r.variation.toFixed(3), r.sign, r.emitting ? "yes" : "no",
                     `${r.cell[0]},${r.cell[1]}`]) {
      const td = document.createElement("td"); td.textContent = String(v); tr.appendChild(td);
    }
    return tr;
  }));
}
async function poll() {
  try {
    const response = await fetch("live.json" + location.search, { cache: "no-store" });
    if (response.ok) draw(await response.json());
    else document.getElementById("status").textContent = `live.json: HTTP ${response.status}`;
  } catch (e) {
    document.getElementById("status").textContent = `the viewer is gone (${e})`;
  }
  setTimeout(poll, 250);
}
poll();
"##;
