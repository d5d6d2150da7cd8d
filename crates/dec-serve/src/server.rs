//! The HTTP server: axum on a small tokio runtime, moving bytes to and from
//! [`crate::api::handle`].
//!
//! Computations run on tokio's blocking pool, at most [`MAX_RUNNING`] at once; up to
//! [`MAX_WAITING`] more wait (asynchronously: the server keeps accepting and answering),
//! any beyond get 429. A page sends `X-Dec-Client: ID` with its requests: a request still
//! waiting when a newer one from the same client for the same route arrives is dropped
//! with 409 (superseded), so moving a slider never queues stale work. A computation that
//! has started is stopped too: each request carries a [`Cancel`] token, which the newer
//! request cancels (and so does a client that goes away before its answer); the chart's
//! cells and the response's rows check it ([`crate::handle_with_cancel`]) and the request
//! ends with 409. Every computing reply carries `X-Dec-Work: N`, the units of work done
//! (chart cells or rows for a chain, rows of a delayed single-link chart, response rows),
//! so a client can see how much of a superseded computation ran.

use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr, TcpListener};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::body::{Body, Bytes};
use axum::extract::rejection::BytesRejection;
use axum::extract::DefaultBodyLimit;
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode, Uri};
use axum::response::Response;
use axum::Router;
use tokio::sync::Semaphore;

use dec_model::cancel::Cancel;

use crate::api::{body_too_large, handle, handle_with_cancel, Reply, Request, MAX_BODY_BYTES};
use crate::views::Explorer;

/// Computations running at once.
pub const MAX_RUNNING: usize = 2;
/// Requests waiting for a computation slot; past that, 429.
pub const MAX_WAITING: usize = 64;
/// Longest wait for a slot before 503.
pub const MAX_WAIT: Duration = Duration::from_secs(30);

/// Where to listen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServeConfig {
    /// The address to bind (127.0.0.1 by default in the CLI).
    pub bind: IpAddr,
    /// The port (0: any free one).
    pub port: u16,
}

/// Why the server could not run.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The address could not be bound.
    #[error("cannot listen on {address}: {source}")]
    Bind {
        /// The address.
        address: SocketAddr,
        /// The cause.
        source: std::io::Error,
    },
    /// The runtime or the server failed.
    #[error("the server failed: {0}")]
    Io(#[from] std::io::Error),
}

struct Shared {
    explorer: Explorer,
    slots: Semaphore,
    waiting: AtomicUsize,
    counter: AtomicU64,
    latest: Mutex<HashMap<(String, String), (u64, Cancel)>>,
}

/// Most clients remembered for superseding (the map is cleared past this).
const MAX_CLIENTS: usize = 1024;

impl Shared {
    /// Records `generation` (with its token) as the newest request of `key`, cancelling
    /// the one it supersedes, waiting or running.
    fn note(&self, key: &(String, String), generation: u64, cancel: &Cancel) {
        if let Ok(mut latest) = self.latest.lock() {
            if latest.len() >= MAX_CLIENTS && !latest.contains_key(key) {
                latest.clear();
            }
            if let Some((_, older)) = latest.insert(key.clone(), (generation, cancel.clone())) {
                older.cancel();
            }
        }
    }

    fn is_latest(&self, key: &(String, String), generation: u64) -> bool {
        self.latest
            .lock()
            .map(|latest| latest.get(key).is_none_or(|(g, _)| *g == generation))
            .unwrap_or(true)
    }

    /// Forgets `key`'s entry if it is still `generation`'s (the request has ended).
    fn forget(&self, key: &(String, String), generation: u64) {
        if let Ok(mut latest) = self.latest.lock() {
            if latest.get(key).is_some_and(|(g, _)| *g == generation) {
                latest.remove(key);
            }
        }
    }
}

/// Cancels its token when dropped armed: the request's future was dropped (the client
/// went away) before the answer.
struct CancelOnDrop(Option<Cancel>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        if let Some(cancel) = self.0.take() {
            cancel.cancel();
        }
    }
}

/// The client id of a page's request: `X-Dec-Client`, 1 to 64 letters, digits or `-`.
fn client(headers: &HeaderMap) -> Option<String> {
    let value = headers.get("x-dec-client")?.to_str().ok()?;
    let ok = !value.is_empty()
        && value.len() <= 64
        && value.chars().all(|c| c.is_ascii_alphanumeric() || c == '-');
    ok.then(|| value.to_string())
}

fn to_response(reply: Reply, elapsed: Option<Duration>) -> Response {
    let mut response = Response::new(Body::from(reply.body));
    *response.status_mut() =
        StatusCode::from_u16(reply.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    let headers = response.headers_mut();
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(reply.content_type),
    );
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    headers.insert(
        "x-content-type-options",
        HeaderValue::from_static("nosniff"),
    );
    if let Some(name) = reply.download {
        if let Ok(value) = HeaderValue::from_str(&format!("attachment; filename=\"{name}\"")) {
            headers.insert(header::CONTENT_DISPOSITION, value);
        }
    }
    if let Some(elapsed) = elapsed {
        let ms = elapsed.as_secs_f64() * 1e3;
        if let Ok(value) = HeaderValue::from_str(&format!("compute;dur={ms:.1}")) {
            headers.insert("server-timing", value);
        }
    }
    response
}

async fn answer(
    shared: axum::extract::State<Arc<Shared>>,
    method: Method,
    uri: Uri,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    let body = match body {
        Ok(body) => body,
        Err(rejection) => {
            let reply = if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
                body_too_large()
            } else {
                Reply::error(400, "body", &rejection.body_text())
            };
            return to_response(reply, None);
        }
    };
    let path = uri.path().to_string();
    let query = uri.query().unwrap_or("").to_string();
    let method = method.as_str().to_string();
    // The static files need no slot.
    if matches!(path.as_str(), "/app.js" | "/style.css" | "/favicon.ico") {
        let request = Request {
            method: &method,
            path: &path,
            query: &query,
            body: &body,
        };
        return to_response(handle(&shared.explorer, &request), None);
    }
    let key = client(&headers).map(|c| (c, path.clone()));
    let generation = shared.counter.fetch_add(1, Ordering::Relaxed);
    let cancel = Cancel::new();
    let mut guard = CancelOnDrop(Some(cancel.clone()));
    if let Some(key) = &key {
        shared.note(key, generation, &cancel);
    }
    if shared.waiting.fetch_add(1, Ordering::SeqCst) >= MAX_WAITING {
        shared.waiting.fetch_sub(1, Ordering::SeqCst);
        let reply = Reply::error(429, "", "too many requests at once; try again");
        return to_response(reply, None);
    }
    let permit = tokio::time::timeout(MAX_WAIT, shared.slots.acquire()).await;
    shared.waiting.fetch_sub(1, Ordering::SeqCst);
    let Ok(Ok(permit)) = permit else {
        let reply = Reply::error(503, "", "the explorer is busy; try again");
        return to_response(reply, None);
    };
    if let Some(key) = &key {
        if !shared.is_latest(key, generation) {
            drop(permit);
            let reply = Reply::error(409, "", "superseded by a newer request");
            return to_response(reply, None);
        }
    }
    let work = Arc::clone(&shared);
    let token = cancel.clone();
    let result = tokio::task::spawn_blocking(move || {
        let start = Instant::now();
        let request = Request {
            method: &method,
            path: &path,
            query: &query,
            body: &body,
        };
        let reply = handle_with_cancel(&work.explorer, &request, &token);
        (reply, start.elapsed())
    })
    .await;
    drop(permit);
    guard.0 = None;
    if let Some(key) = &key {
        shared.forget(key, generation);
    }
    let mut response = match result {
        Ok((reply, elapsed)) => to_response(reply, Some(elapsed)),
        Err(e) => to_response(
            Reply::error(500, "", &format!("the computation stopped: {e}")),
            None,
        ),
    };
    response
        .headers_mut()
        .insert("x-dec-work", HeaderValue::from(cancel.units_done()));
    response
}

/// Binds `config`'s address (so a taken port is reported at once), calls `listening`
/// with the address bound (the port chosen when `config.port` is 0), then serves until the
/// process ends.
pub fn serve(
    explorer: Explorer,
    config: ServeConfig,
    listening: impl FnOnce(SocketAddr),
) -> Result<(), ServeError> {
    let address = SocketAddr::new(config.bind, config.port);
    let listener =
        TcpListener::bind(address).map_err(|source| ServeError::Bind { address, source })?;
    listener.set_nonblocking(true)?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .max_blocking_threads(MAX_RUNNING + 2)
        .enable_io()
        .enable_time()
        .build()?;
    let shared = Arc::new(Shared {
        explorer,
        slots: Semaphore::new(MAX_RUNNING),
        waiting: AtomicUsize::new(0),
        counter: AtomicU64::new(0),
        latest: Mutex::new(HashMap::new()),
    });
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::from_std(listener)?;
        listening(listener.local_addr()?);
        let app = Router::new()
            .fallback(answer)
            .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
            .with_state(shared);
        axum::serve(listener, app).await
    })?;
    Ok(())
}
