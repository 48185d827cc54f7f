//! The HTTP side: the embedded page, the WebSocket endpoint, and one connection's loop.

use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;

use altruist_sim::Simulation;
use axum::Router;
use axum::extract::State;
use axum::extract::ws::{Message, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::http::{HeaderMap, HeaderValue, StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use futures_util::{SinkExt, StreamExt};
use tokio::net::TcpListener;
use tokio::sync::{Semaphore, mpsc, watch};

use altruist_protocol::{Command, CommandError, FRAME_WINDOW, Origin, ServerMessage, Session};

use crate::session::{self, Outgoing};
use crate::{Caps, ServeConfig, ViewerError, authority, check_protection, is_loopback};

use altruist_protocol::page::{INDEX_HTML, VIEWER_CSS, VIEWER_JS};

/// Commands queued for a simulation at most; more get a `busy` error.
const COMMAND_QUEUE: usize = 64;

struct Shared {
    caps: Caps,
    origin: Origin,
    /// The initial simulation, cloned for each new tab.
    template: Simulation,
    simulations: Arc<Semaphore>,
    guard: Guard,
}

/// Who may be answered: the `Host` names and the token (shared with the live viewer).
#[derive(Clone, Debug)]
pub(crate) struct Guard {
    /// Only loopback `Host` headers are accepted (against DNS rebinding) when bound to loopback.
    pub(crate) loopback_only: bool,
    /// The `Host` names accepted on another address (empty: any, with the token).
    pub(crate) allowed_hosts: Vec<String>,
    /// The secret the page and its WebSocket must carry as `?token=…`.
    pub(crate) token: Option<String>,
}

/// A bound server: [`Server::local_addr`] is known, [`Server::run`] serves.
pub struct Server {
    listener: TcpListener,
    addr: SocketAddr,
    shared: Arc<Shared>,
}

impl std::fmt::Debug for Server {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Server").field("addr", &self.addr).field("caps", &self.shared.caps).finish()
    }
}

impl Server {
    pub(crate) async fn bind(config: ServeConfig) -> Result<Server, ViewerError> {
        check_protection(&config)?;
        let origin = Origin { scenario: config.scenario, raster: config.raster };
        let caps = config.caps;
        // Building a large world takes a while: off the async threads.
        let (origin, template) =
            tokio::task::spawn_blocking(move || altruist_protocol::build(&origin, &caps).map(|sim| (origin, sim)))
                .await
                .map_err(|e| ViewerError::Io(std::io::Error::other(e)))??;
        let wanted = format!("{}:{}", config.host, config.port);
        let host = config.host.trim_start_matches('[').trim_end_matches(']').to_string();
        let listener = TcpListener::bind((host.as_str(), config.port))
            .await
            .map_err(|source| ViewerError::Bind { addr: wanted.clone(), source })?;
        let addr = listener.local_addr().map_err(|source| ViewerError::Bind { addr: wanted, source })?;
        let shared = Arc::new(Shared {
            caps,
            origin,
            template,
            simulations: Arc::new(Semaphore::new(caps.max_simulations)),
            guard: Guard {
                loopback_only: is_loopback(&config.host),
                allowed_hosts: config.allowed_hosts,
                token: config.token,
            },
        });
        Ok(Server { listener, addr, shared })
    }

    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's URL, `http://host:port/`, with `?token=…` when there is a token.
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
            .route("/viewer.js", get(script))
            .route("/viewer.css", get(style))
            .route("/ws", get(upgrade))
            .with_state(self.shared);
        axum::serve(self.listener, app).with_graceful_shutdown(shutdown).await?;
        Ok(())
    }
}

pub(crate) fn asset(content_type: &'static str, body: &'static str) -> Response {
    let mut r = body.into_response();
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    h.insert(header::REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(
            "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'",
        ),
    );
    r
}

/// Refuses, against DNS rebinding and strangers: a `Host` that is not loopback when bound to
/// loopback, or not in the allow-list when there is one; the page or its WebSocket without the
/// token when there is one (`uri`: `None` for the static scripts, which hold no secret); and
/// WebSocket upgrades from another origin.
pub(crate) fn check_request(
    shared: &Guard,
    headers: &HeaderMap,
    uri: Option<&Uri>,
    websocket: bool,
) -> Result<(), Response> {
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok()).unwrap_or("");
    let name = host_name(host);
    if shared.loopback_only {
        if !is_loopback(name) {
            return Err((StatusCode::FORBIDDEN, "this viewer only answers on a loopback address\n").into_response());
        }
    } else if !shared.allowed_hosts.is_empty() && !shared.allowed_hosts.iter().any(|h| h.eq_ignore_ascii_case(name)) {
        return Err((StatusCode::FORBIDDEN, "this viewer does not answer to that host name\n").into_response());
    }
    if let (Some(token), Some(uri)) = (&shared.token, uri)
        && !query_token(uri).is_some_and(|t| same_secret(t, token))
    {
        return Err((
            StatusCode::FORBIDDEN,
            "this viewer needs its token: open the URL that `altruist serve` printed\n",
        )
            .into_response());
    }
    if websocket && let Some(origin) = headers.get(header::ORIGIN) {
        let origin = origin.to_str().unwrap_or("");
        let authority = origin.strip_prefix("http://").or_else(|| origin.strip_prefix("https://")).unwrap_or("");
        if !authority.eq_ignore_ascii_case(host) {
            return Err((StatusCode::FORBIDDEN, "cross-origin WebSocket refused\n").into_response());
        }
    }
    Ok(())
}

/// The `token` parameter of a request's query.
fn query_token(uri: &Uri) -> Option<&str> {
    uri.query()?.split('&').find_map(|pair| pair.strip_prefix("token="))
}

/// Compares two secrets in a time that depends on their lengths only.
fn same_secret(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// The host part of a `Host` header (`[::1]:8080` → `[::1]`, `localhost:80` → `localhost`).
fn host_name(host: &str) -> &str {
    if host.starts_with('[') {
        return host.find(']').map_or(host, |end| &host[..=end]);
    }
    host.rsplit_once(':').map_or(host, |(name, _)| name)
}

async fn index(State(shared): State<Arc<Shared>>, headers: HeaderMap, uri: Uri) -> Response {
    match check_request(&shared.guard, &headers, Some(&uri), false) {
        Ok(()) => asset("text/html; charset=utf-8", INDEX_HTML),
        Err(r) => r,
    }
}

async fn script(State(shared): State<Arc<Shared>>, headers: HeaderMap) -> Response {
    match check_request(&shared.guard, &headers, None, false) {
        Ok(()) => asset("text/javascript; charset=utf-8", VIEWER_JS),
        Err(r) => r,
    }
}

async fn style(State(shared): State<Arc<Shared>>, headers: HeaderMap) -> Response {
    match check_request(&shared.guard, &headers, None, false) {
        Ok(()) => asset("text/css; charset=utf-8", VIEWER_CSS),
        Err(r) => r,
    }
}

async fn upgrade(State(shared): State<Arc<Shared>>, headers: HeaderMap, uri: Uri, ws: WebSocketUpgrade) -> Response {
    if let Err(r) = check_request(&shared.guard, &headers, Some(&uri), true) {
        return r;
    }
    let limit = shared.caps.transport_limit();
    ws.max_message_size(limit).max_frame_size(limit).on_upgrade(move |socket| connection(socket, shared))
}

fn text(message: &ServerMessage) -> Message {
    Message::Text(Utf8Bytes::from(message.to_json()))
}

/// One tab: forwards validated commands to its simulation, sends what it publishes.
async fn connection(mut socket: WebSocket, shared: Arc<Shared>) {
    let permit = match shared.simulations.clone().try_acquire_owned() {
        Ok(permit) => permit,
        Err(_) => {
            let message = format!(
                "too many live simulations: this server runs at most {}, one per tab; close another tab and reload",
                shared.caps.max_simulations
            );
            let _ = socket.send(text(&ServerMessage::error("busy", message))).await;
            let _ = socket.send(Message::Close(None)).await;
            return;
        }
    };
    let (mut sink, mut stream) = socket.split();
    let (command_tx, command_rx) = std::sync::mpsc::sync_channel::<Command>(COMMAND_QUEUE);
    let (out_tx, mut out_rx) = mpsc::channel::<Outgoing>(COMMAND_QUEUE);
    let (frame_tx, mut frame_rx) = watch::channel(None);
    let worker_shared = shared.clone();
    tokio::task::spawn_blocking(move || {
        // The permit is held for as long as the simulation lives.
        let _permit = permit;
        let guard = out_tx.clone();
        session::guarded(&guard, move || {
            let Shared { caps, origin, template, .. } = &*worker_shared;
            let start = |now| Session::new(origin.clone(), template.clone(), *caps, now);
            session::run(start, command_rx, out_tx, frame_tx);
        });
    });
    let caps = shared.caps;
    let mut credits = FRAME_WINDOW;
    loop {
        tokio::select! {
            biased;
            outgoing = out_rx.recv() => {
                let Some(outgoing) = outgoing else { break };
                if sink.send(message(outgoing)).await.is_err() {
                    break;
                }
            }
            incoming = stream.next() => {
                let reply = match incoming {
                    None | Some(Err(_)) => break,
                    Some(Ok(Message::Text(t))) => match Command::parse(t.as_str(), &caps) {
                        Ok(Command::Ack {}) => {
                            credits = (credits + 1).min(FRAME_WINDOW);
                            None
                        }
                        Ok(command) => match command_tx.try_send(command) {
                            Ok(()) => None,
                            Err(std::sync::mpsc::TrySendError::Full(_)) => Some(ServerMessage::error(
                                "busy",
                                "too many commands queued for this simulation; slow down",
                            )),
                            Err(std::sync::mpsc::TrySendError::Disconnected(_)) => break,
                        },
                        Err(e) => Some(error_message(&e)),
                    },
                    Some(Ok(Message::Binary(b))) => {
                        let e = if b.len() > caps.max_message_bytes {
                            CommandError::TooLarge { size: b.len(), limit: caps.max_message_bytes }
                        } else {
                            CommandError::Binary
                        };
                        Some(error_message(&e))
                    }
                    Some(Ok(Message::Close(_))) => break,
                    Some(Ok(_)) => None, // ping/pong: axum answers pings itself
                };
                if let Some(reply) = reply
                    && sink.send(text(&reply)).await.is_err() {
                        break;
                    }
            }
            changed = frame_rx.changed(), if credits > 0 => {
                if changed.is_err() {
                    // The simulation ended: send what it said last (an `internal` error) first.
                    while let Some(outgoing) = out_rx.recv().await {
                        if sink.send(message(outgoing)).await.is_err() {
                            break;
                        }
                    }
                    break;
                }
                // The replies queued before this frame go first (the session queues them before it
                // publishes), whichever branch the select would have woken for.
                let mut gone = false;
                while let Ok(outgoing) = out_rx.try_recv() {
                    if sink.send(message(outgoing)).await.is_err() {
                        gone = true;
                        break;
                    }
                }
                if gone {
                    break;
                }
                let latest = frame_rx.borrow_and_update().clone();
                let Some(published) = latest else { continue };
                credits -= 1;
                if sink.send(Message::Binary(published.frame.clone())).await.is_err() {
                    break;
                }
                if let Some(z) = &published.z
                    && sink.send(Message::Binary(z.clone())).await.is_err() {
                        break;
                    }
                if let Some(robot) = &published.robot
                    && sink.send(Message::Text(Utf8Bytes::from(robot.clone()))).await.is_err() {
                        break;
                    }
            }
        }
    }
    // Dropping the command sender and the receivers stops the simulation, which frees its permit.
    drop(command_tx);
}

fn message(outgoing: Outgoing) -> Message {
    match outgoing {
        Outgoing::Text(t) => Message::Text(Utf8Bytes::from(t)),
        Outgoing::Binary(b) => Message::Binary(b),
    }
}

fn error_message(e: &CommandError) -> ServerMessage {
    ServerMessage::error(e.code(), e.to_string())
}

#[cfg(test)]
mod tests {
    use super::{host_name, query_token, same_secret};

    #[test]
    fn tokens_are_read_from_the_query_and_compared_whole() {
        let uri: axum::http::Uri = "/ws?x=1&token=abc-123".parse().unwrap();
        assert_eq!(query_token(&uri), Some("abc-123"));
        assert_eq!(query_token(&"/".parse().unwrap()), None);
        assert!(same_secret("abc-123", "abc-123"));
        assert!(!same_secret("abc-123", "abc-124") && !same_secret("abc", "abc-123"));
    }

    #[test]
    fn host_names() {
        assert_eq!(host_name("127.0.0.1:8080"), "127.0.0.1");
        assert_eq!(host_name("localhost"), "localhost");
        assert_eq!(host_name("[::1]:80"), "[::1]");
        assert_eq!(host_name("evil.example:80"), "evil.example");
    }
}
