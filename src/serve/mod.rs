//! The browser design explorer behind `stickslip serve`: an HTTP/1.1 server (hyper
//! and axum on tokio) with one page and a JSON API over the library's queries.
//!
//! A request body is a problem as JSON, with the same sections and keys as the
//! TOML file (`{"system": {"mass": 1.0, …}, "friction": {…}}`; a dotted key such
//! as `"system.damping_ratio"` in `[sweep]` may be written nested or as one key).
//! It is turned into TOML text and read by [`ProblemSpec::parse`], so that a bad
//! value gets the command line's message (HTTP 400, `{"error": message}`), and the
//! answers are the command line's `--format json` text, made by the same renderers.
//! A message speaks of the JSON that was sent: a key's path with arrays numbered
//! from 1 as the command line numbers `design.vary[1]`, never a line of the TOML
//! text the server made, and a number as written (`1e-400`, which no 64-bit float
//! holds, is refused as written rather than read as 0), and names a rotary
//! problem's keys and units as the command line does ([`Units::speak_error`]).
//!
//! Who may ask (a web page of another site must not reach the API through the
//! user's browser):
//! - the `Host` header (or an absolute request URI) must name the server: a
//!   loopback address, `localhost`, the address served, any address of the machine
//!   when it serves all of them (`--host 0.0.0.0`), or a name of
//!   [`Settings::allowed_hosts`] (`--allow-host`); another is 403, which stops DNS
//!   rebinding, where a page's own name is made to point at 127.0.0.1;
//! - a request with an `Origin` header must come from the page's own origin
//!   (`http://` or `https://` and the request's `Host`): another, or `null`, is 403;
//! - a `POST` must say `Content-Type: application/json` (415 otherwise), so that no
//!   page can send one without the browser's preflight, which the server never
//!   grants, and no form body is read as JSON.
//!
//! What a request cannot do:
//! - read or write a file: a `[measurement]` section, or any key that names a path
//!   (`file`, `path`, `dir`, `out`), is refused with 400;
//! - send more than [`MAX_BODY`] bytes (413), or ask for more than
//!   [`MAX_SWEEP_POINTS`] sweep points or [`MAX_RESPONSE_SERIES_ROWS`] series rows (400);
//! - hold a socket: a connection must send its request head within the read
//!   timeout ([`Settings::read_timeout`]) of opening or of its last answer (else
//!   it is closed), and its body within the same time again (else 408); a client
//!   that takes none of its answer for as long is cut off;
//! - hold a worker: every computation runs on tokio's blocking pool, at most
//!   [`Settings::workers`] at once (one more is a 503 "busy" at once), under the
//!   server's time limit. At the limit, or when the client goes away, the
//!   computation is cancelled ([`crate::numerics::cancel`]): the numerical
//!   engine, a sweep's chunks, the advisor's rounds, a risk estimate's draws
//!   and lines stop within a fraction of a second and free their worker, and
//!   the late answer is a 503 with a message while the other requests go on
//!   being answered.
//!
//! On Ctrl-C or SIGTERM the server stops accepting, cancels every computation
//! (their requests get a 503), finishes the answers in flight and returns within
//! [`SHUTDOWN_GRACE`], whatever the clients do.

use std::future::Future;
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::body::{Body, Bytes};
use axum::extract::rejection::BytesRejection;
use axum::extract::{DefaultBodyLimit, Request as HttpRequest, State};
use axum::http::{header, HeaderMap, Method, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use http_body_util::BodyExt;
use serde_json::{Map, Value};

use crate::commands;
use crate::commands::advice::Query;
use crate::error::{Error, InputError};
use crate::model::units::{Units, DRIVE_SPEED_RPM, QUANTITIES, RAD_PER_S_PER_RPM};
use crate::numerics::cancel::{self, Cancel};
use crate::numerics::format::format_significant;
use crate::problem::spec::{json_schema, Problem, ProblemSpec};
use crate::query::sweep::{Sweep, Workers};
use crate::report;
use crate::report::rows::RowFormat;

/// The problem the page opens on when `stickslip serve` is given none: the
/// reference paper's sample design (`problems/seed-sample.toml`).
pub const DEFAULT_PROBLEM: &str = include_str!("../../problems/seed-sample.toml");

/// Largest request body (bytes): larger ones are answered 413.
pub const MAX_BODY: usize = 1 << 20;

/// Most points of a `[sweep]` grid that one `/api/sweep` request computes.
pub const MAX_SWEEP_POINTS: u64 = 100_000;

/// Most rows of the time series that one `/api/simulate` request with
/// `"series": true` returns (the duration over the output step): a response's
/// limit, below the library's [`crate::problem::spec::MAX_SERIES_ROWS`] for a
/// series written to a file.
pub const MAX_RESPONSE_SERIES_ROWS: f64 = 200_000.0;

/// How long the server waits, once stopped, for the answers in flight (its
/// computations are cancelled at once) before it returns regardless.
pub const SHUTDOWN_GRACE: Duration = Duration::from_millis(500);

/// The origin named in the messages of a request's problem.
const ORIGIN: &str = "request";

/// Keys that name a file or a directory in some command's input: refused in a request.
const PATH_KEYS: [&str; 6] = ["file", "path", "dir", "directory", "out", "output"];

const INDEX_HTML: &str = include_str!("page/index.html");
const APP_JS: &str = include_str!("page/app.js");
const STYLE_CSS: &str = include_str!("page/style.css");

/// What the server is started with.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The starting problem's TOML text (`GET /api/problem` answers it as JSON).
    pub problem: String,
    /// Where that text came from, for its error messages (a file name).
    pub origin: String,
    /// The time limit of one computation; a later answer is a 503, and the computation is cancelled.
    pub timeout: Duration,
    /// Computations at once (blocking workers); one more request is a 503 at once.
    pub workers: usize,
    /// The time a connection has to send its request head (from its opening or its
    /// last answer: an idle connection is closed then), and then its body.
    pub read_timeout: Duration,
    /// Names the `Host` header may give beside the loopback names and the address served.
    pub allowed_hosts: Vec<String>,
}

/// Computations at once by default: 4 per core, at least 16 (the page sends a
/// few at once, and most take milliseconds).
pub fn default_workers() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    (4 * cores).max(16)
}

/// The state every handler shares.
#[derive(Debug)]
struct Shared {
    /// The starting problem as JSON, without the sections the server refuses.
    problem: Value,
    timeout: Duration,
    read_timeout: Duration,
    workers: usize,
    /// A permit per computation running.
    running: Arc<tokio::sync::Semaphore>,
    /// Cancelled when the server stops: the parent of every computation's token.
    stopping: Cancel,
    /// The address served and the further names of the `Host` header.
    served: SocketAddr,
    allowed_hosts: Vec<String>,
}

/// The explorer for a validated starting problem, ready to [`run`].
#[derive(Debug)]
pub struct App {
    settings: Settings,
    problem: Value,
}

/// The explorer for `settings`, once its starting problem is valid: an error
/// names the starting problem's first bad value, as the command line does.
pub fn app(settings: Settings) -> Result<App, Error> {
    Problem::from_toml_str(&settings.problem, &settings.origin, &[])?;
    let table: toml::Table = toml::from_str(&settings.problem)
        .map_err(|e| InputError::new(settings.origin.clone(), "the problem file", e.to_string()))?;
    let mut problem = serde_json::to_value(table)
        .map_err(|e| InputError::new(settings.origin.clone(), "the problem file", e.to_string()))?;
    if let Some(sections) = problem.as_object_mut() {
        // The starting problem is sent back in requests: nothing in it may be refused there.
        sections.remove("measurement");
        sections.remove("identify");
    }
    speed_in_rad_per_s(&mut problem);
    Ok(App { settings, problem })
}

/// A rotary problem's set-point given in rpm (`system.drive_speed_rpm`) as
/// `system.drive_speed` in rad/s, its value as the problem reader computes it:
/// the key the page's drive-speed slider edits.
fn speed_in_rad_per_s(problem: &mut Value) {
    let Some(rpm_key) = DRIVE_SPEED_RPM.strip_prefix("system.") else {
        return;
    };
    let Some(system) = problem.get_mut("system").and_then(Value::as_object_mut) else {
        return;
    };
    if let Some(rpm) = system.get(rpm_key).and_then(Value::as_f64) {
        system.remove(rpm_key);
        let speed = Units::Rotary.path("system.drive_velocity");
        let key = speed.strip_prefix("system.").unwrap_or(speed);
        system.insert(key.to_string(), (rpm * RAD_PER_S_PER_RPM).into());
    }
}

impl App {
    /// The router of the page and the API for a server on `served`, and the token
    /// that cancels every computation it starts.
    pub fn router(&self, served: SocketAddr) -> (Router, Cancel) {
        let stopping = Cancel::new();
        let shared = Arc::new(Shared {
            problem: self.problem.clone(),
            timeout: self.settings.timeout,
            read_timeout: self.settings.read_timeout,
            workers: self.settings.workers,
            running: Arc::new(tokio::sync::Semaphore::new(self.settings.workers)),
            stopping: stopping.clone(),
            served,
            allowed_hosts: self
                .settings
                .allowed_hosts
                .iter()
                .map(|h| h.trim_end_matches('.').to_ascii_lowercase())
                .collect(),
        });
        let router = Router::new()
            .route("/", get(|| async { page("text/html; charset=utf-8", INDEX_HTML) }))
            .route(
                "/app.js",
                get(|| async { page("text/javascript; charset=utf-8", APP_JS) }),
            )
            .route(
                "/style.css",
                get(|| async { page("text/css; charset=utf-8", STYLE_CSS) }),
            )
            .route("/api/problem", get(starting_problem))
            .route("/api/schema", get(schema))
            .route("/api/metrics", get(metric_units))
            .route("/api/units", get(unit_names))
            .route("/api/simulate", post(simulate))
            .route("/api/min-damping", post(min_damping))
            .route("/api/design", post(design))
            .route("/api/risk", post(risk))
            .route("/api/safe-region", post(safe_region))
            .route("/api/report", post(guideline_report))
            .route("/api/sweep", post(sweep))
            .route("/api/problem-file", post(problem_file))
            .fallback(not_found)
            .layer(DefaultBodyLimit::max(MAX_BODY))
            // Outermost: who may ask, and the body read under its time limit, before any route.
            .layer(middleware::from_fn_with_state(shared.clone(), guard))
            .with_state(shared);
        (router, stopping)
    }
}

/// Serve the explorer on `listener` (each connection with `TCP_NODELAY` and the
/// read timeout) until `shutdown` completes; then cancel every computation, let
/// the answers in flight finish for at most [`SHUTDOWN_GRACE`], and return.
pub async fn run(
    listener: tokio::net::TcpListener,
    app: App,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    use hyper_util::rt::{TokioIo, TokioTimer};
    let (router, stopping) = app.router(listener.local_addr()?);
    let read_timeout = app.settings.read_timeout;
    // Every connection holds a receiver; `closed()` on the sender is "all connections ended".
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    tokio::pin!(shutdown);
    loop {
        let stream = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => stream,
                // Out of file descriptors, or a connection reset before it was accepted:
                // wait a little rather than spin, and go on.
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        // Without Nagle's algorithm: a small answer written in two parts would otherwise
        // wait for the client's delayed acknowledgement (40 ms on Linux) before its second.
        // A socket that refuses the option is served all the same, only later.
        let _ = stream.set_nodelay(true);
        let service = hyper_util::service::TowerToHyperService::new(router.clone());
        let mut stop = stop_rx.clone();
        tokio::spawn(async move {
            let mut builder = hyper::server::conn::http1::Builder::new();
            // The head's timer runs from the connection's opening and again from each
            // answer: it closes slow and idle connections alike.
            builder.timer(TokioTimer::new()).header_read_timeout(read_timeout);
            let io = WriteDeadline {
                inner: TokioIo::new(stream),
                limit: read_timeout,
                stalled: None,
            };
            let connection = builder.serve_connection(io, service);
            tokio::pin!(connection);
            tokio::select! {
                _ = connection.as_mut() => return,
                _ = stop.wait_for(|stopped| *stopped) => connection.as_mut().graceful_shutdown(),
            }
            let _ = connection.await;
        });
    }
    drop(listener);
    stopping.cancel();
    let _ = stop_tx.send(true);
    drop(stop_rx);
    let _ = tokio::time::timeout(SHUTDOWN_GRACE, stop_tx.closed()).await;
    Ok(())
}

/// A connection whose answer fails once the client has taken none of it for
/// `limit`: a client that asks and never reads does not hold the socket.
struct WriteDeadline<T> {
    inner: T,
    limit: Duration,
    /// Running while a write waits for the client.
    stalled: Option<std::pin::Pin<Box<tokio::time::Sleep>>>,
}

impl<T> WriteDeadline<T> {
    /// A write that is pending: an error once it has been for `limit`.
    fn stall(&mut self, cx: &mut std::task::Context<'_>) -> std::task::Poll<std::io::Error> {
        let limit = self.limit;
        let sleep = self.stalled.get_or_insert_with(|| Box::pin(tokio::time::sleep(limit)));
        sleep
            .as_mut()
            .poll(cx)
            .map(|()| std::io::Error::new(std::io::ErrorKind::TimedOut, "the client took none of the answer"))
    }

    /// A write's outcome, with the stall it ends or continues.
    fn track<R>(
        &mut self,
        cx: &mut std::task::Context<'_>,
        polled: std::task::Poll<std::io::Result<R>>,
    ) -> std::task::Poll<std::io::Result<R>> {
        match polled {
            std::task::Poll::Pending => self.stall(cx).map(Err),
            ready => {
                self.stalled = None;
                ready
            }
        }
    }
}

impl<T: hyper::rt::Read + Unpin> hyper::rt::Read for WriteDeadline<T> {
    fn poll_read(
        self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
        buf: hyper::rt::ReadBufCursor<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::pin::Pin::new(&mut self.get_mut().inner).poll_read(cx, buf)
    }
}

impl<T: hyper::rt::Write + Unpin> hyper::rt::Write for WriteDeadline<T> {
    fn poll_write(
        self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
        buf: &[u8],
    ) -> std::task::Poll<std::io::Result<usize>> {
        let this = self.get_mut();
        let polled = std::pin::Pin::new(&mut this.inner).poll_write(cx, buf);
        this.track(cx, polled)
    }

    fn poll_write_vectored(
        self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
        bufs: &[std::io::IoSlice<'_>],
    ) -> std::task::Poll<std::io::Result<usize>> {
        let this = self.get_mut();
        let polled = std::pin::Pin::new(&mut this.inner).poll_write_vectored(cx, bufs);
        this.track(cx, polled)
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }

    fn poll_flush(
        self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        let this = self.get_mut();
        let polled = std::pin::Pin::new(&mut this.inner).poll_flush(cx);
        this.track(cx, polled)
    }

    fn poll_shutdown(
        self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::pin::Pin::new(&mut self.get_mut().inner).poll_shutdown(cx)
    }
}

// ---------------------------------------------------------------------------------------------
// Who may ask.

/// Refuse a request from elsewhere (its `Host`, its `Origin`, a `POST` that is not
/// JSON), then read its body within the read timeout and [`MAX_BODY`].
async fn guard(State(shared): State<Arc<Shared>>, request: HttpRequest, next: Next) -> Response {
    match admitted(&shared, request).await {
        Ok(request) => next.run(request).await,
        Err(failure) => failure.into_response(),
    }
}

async fn admitted(shared: &Shared, request: HttpRequest) -> Result<HttpRequest, Failure> {
    let host = request_host(&request)?;
    shared.check_host(&host)?;
    check_origin(request.headers(), &host)?;
    if request.method() != Method::POST {
        return Ok(request);
    }
    check_json(request.headers())?;
    let too_large = || Failure {
        status: StatusCode::PAYLOAD_TOO_LARGE,
        message: format!("the request body is larger than {MAX_BODY} bytes (1 MiB), the server's limit"),
    };
    let declared = request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if declared.is_some_and(|n| n > MAX_BODY as u64) {
        return Err(too_large());
    }
    let (parts, body) = request.into_parts();
    let limited = http_body_util::Limited::new(body, MAX_BODY);
    let bytes = match tokio::time::timeout(shared.read_timeout, limited.collect()).await {
        Ok(Ok(collected)) => collected.to_bytes(),
        Ok(Err(e)) if e.downcast_ref::<http_body_util::LengthLimitError>().is_some() => return Err(too_large()),
        Ok(Err(e)) => return Err(Failure::bad_request(format!("the request body could not be read: {e}"))),
        Err(_) => {
            return Err(Failure {
                status: StatusCode::REQUEST_TIMEOUT,
                message: format!(
                    "the request body did not arrive within {} s (stickslip serve --read-timeout)",
                    format_significant(shared.read_timeout.as_secs_f64(), 6)
                ),
            })
        }
    };
    Ok(HttpRequest::from_parts(parts, Body::from(bytes)))
}

fn forbidden(message: String) -> Failure {
    Failure {
        status: StatusCode::FORBIDDEN,
        message,
    }
}

/// The authority the request names: its URI's (absolute form), else its `Host` header.
fn request_host(request: &HttpRequest) -> Result<String, Failure> {
    if let Some(authority) = request.uri().authority() {
        return Ok(authority.as_str().to_string());
    }
    match request.headers().get(header::HOST).map(|v| v.to_str()) {
        Some(Ok(host)) => Ok(host.to_string()),
        Some(Err(_)) => Err(forbidden(
            "the Host header is not text: it must name this server".into(),
        )),
        None => Err(forbidden(
            "a request must have a Host header that names this server".into(),
        )),
    }
}

/// `host[:port]` or `[v6][:port]` without its port, lower case, without a final dot.
fn host_name(authority: &str) -> String {
    let name = match authority.strip_prefix('[') {
        Some(rest) => rest.split(']').next().unwrap_or_default(),
        None => match authority.rsplit_once(':') {
            Some((name, port)) if port.bytes().all(|b| b.is_ascii_digit()) => name,
            _ => authority,
        },
    };
    name.trim_end_matches('.').to_ascii_lowercase()
}

impl Shared {
    /// Whether `authority` names this server. The port is not compared: a name
    /// of the server reaches it whatever port a proxy in front of it uses.
    fn check_host(&self, authority: &str) -> Result<(), Failure> {
        let name = host_name(authority);
        let served = self.served.ip();
        let allowed = name == "localhost"
            || self.allowed_hosts.contains(&name)
            || name.parse::<IpAddr>().is_ok_and(|ip| {
                // An address names the machine it reaches: no page's name is rebound to it.
                ip.is_loopback() || ip == served || served.is_unspecified()
            });
        if allowed {
            return Ok(());
        }
        Err(forbidden(format!(
            "Host: {authority} names no address of this server, which answers for {}, localhost and \
             the loopback addresses (stickslip serve --allow-host NAME adds a name)",
            self.served
        )))
    }
}

/// A request with an `Origin` must come from the page itself: `http(s)://` and its own `Host`.
fn check_origin(headers: &HeaderMap, host: &str) -> Result<(), Failure> {
    let Some(origin) = headers.get(header::ORIGIN) else {
        // Not from a browser's page of another site: a browser names the origin of
        // every cross-origin request, and of every same-origin POST.
        return Ok(());
    };
    let text = origin.to_str().unwrap_or_default();
    let own = ["http://", "https://"].iter().any(|scheme| {
        text.get(..scheme.len()).is_some_and(|s| s.eq_ignore_ascii_case(scheme))
            && text[scheme.len()..].eq_ignore_ascii_case(host)
    });
    if own {
        return Ok(());
    }
    Err(forbidden(format!(
        "Origin: {} is not this page's own (http://{host}): the API answers only the page it serves",
        String::from_utf8_lossy(origin.as_bytes())
    )))
}

/// A `POST` body must be declared JSON.
fn check_json(headers: &HeaderMap) -> Result<(), Failure> {
    let declared = headers
        .get(header::CONTENT_TYPE)
        .map(|v| String::from_utf8_lossy(v.as_bytes()).to_string());
    let media_type = declared
        .as_deref()
        .map(|t| t.split(';').next().unwrap_or_default().trim());
    if media_type.is_some_and(|t| t.eq_ignore_ascii_case("application/json")) {
        return Ok(());
    }
    Err(Failure {
        status: StatusCode::UNSUPPORTED_MEDIA_TYPE,
        message: format!(
            "Content-Type: {}: a request body must be sent as application/json",
            declared.as_deref().unwrap_or("(none)")
        ),
    })
}

// ---------------------------------------------------------------------------------------------
// Answers.

/// An answer that is not a success: its status and `{"error": message}`.
#[derive(Debug)]
struct Failure {
    status: StatusCode,
    message: String,
}

impl Failure {
    fn bad_request(message: impl Into<String>) -> Failure {
        Failure {
            status: StatusCode::BAD_REQUEST,
            message: message.into(),
        }
    }
}

impl From<Error> for Failure {
    fn from(error: Error) -> Failure {
        let status = if error.is_input_error() {
            StatusCode::BAD_REQUEST
        } else {
            StatusCode::INTERNAL_SERVER_ERROR
        };
        Failure {
            status,
            message: error.to_string(),
        }
    }
}

impl From<InputError> for Failure {
    fn from(error: InputError) -> Failure {
        Failure::from(Error::from(error))
    }
}

impl IntoResponse for Failure {
    fn into_response(self) -> Response {
        let body = serde_json::json!({ "error": self.message }).to_string() + "\n";
        (self.status, [(header::CONTENT_TYPE, "application/json")], body).into_response()
    }
}

/// A successful answer: its media type and text.
struct Answer {
    media_type: &'static str,
    text: String,
}

impl Answer {
    fn json(text: String) -> Answer {
        Answer {
            media_type: "application/json",
            text,
        }
    }
}

impl IntoResponse for Answer {
    fn into_response(self) -> Response {
        ([(header::CONTENT_TYPE, self.media_type)], self.text).into_response()
    }
}

fn page(media_type: &'static str, text: &'static str) -> Response {
    (
        [(header::CONTENT_TYPE, media_type), (header::CACHE_CONTROL, "no-cache")],
        text,
    )
        .into_response()
}

async fn not_found(uri: axum::http::Uri) -> Failure {
    Failure {
        status: StatusCode::NOT_FOUND,
        message: format!(
            "no such page: {} (the page is /, the API /api/simulate, /api/min-damping, /api/design, \
             /api/risk, /api/safe-region, /api/sweep, /api/report, /api/problem-file, /api/problem, /api/schema, /api/metrics and /api/units)",
            uri.path()
        ),
    }
}

async fn starting_problem(State(shared): State<Arc<Shared>>) -> Answer {
    Answer::json(serde_json::to_string_pretty(&shared.problem).expect("a JSON value") + "\n")
}

async fn schema() -> Answer {
    // As `stickslip schema` prints it.
    Answer::json(serde_json::to_string_pretty(&json_schema()).expect("a JSON value") + "\n")
}

/// `GET /api/metrics`: every metric's name and unit in the order `stickslip simulate`
/// prints them, so that the page lists the metrics of an answer without a copy of its own
/// (a motor drive's last: an answer without a motor has none of them).
async fn metric_units() -> Answer {
    let metrics: Vec<Value> = every_metric()
        .map(|(name, unit)| serde_json::json!({ "name": name, "unit": unit }))
        .collect();
    Answer::json(Value::Array(metrics).to_string() + "\n")
}

/// Every metric's name and (linear) unit, in the order `stickslip simulate` prints them.
fn every_metric() -> impl Iterator<Item = &'static (&'static str, &'static str)> {
    crate::engine::metrics::METRICS
        .iter()
        .chain(&crate::engine::metrics::OSCILLATION_METRICS)
        .chain(&crate::engine::metrics::DRIVE_METRICS)
}

/// `GET /api/units`: how each units system (`linear`, `rotary`) names the problem's
/// quantities, so that the page labels its sliders, metrics and plots in the
/// problem's units without a copy of the table: `{"rotary": {"paths": {linear path:
/// path}, "units": {linear unit: unit}}, …}`, the paths of every quantity that
/// has a key in those units, the units of every quantity and metric.
async fn unit_names() -> Answer {
    let mut answer = Map::new();
    for units in [Units::Linear, Units::Rotary] {
        let paths: Map<String, Value> = QUANTITIES
            .iter()
            .filter(|q| units == Units::Linear || q.1.is_some())
            .map(|q| (q.0.to_string(), units.path(q.0).into()))
            .collect();
        let named: Map<String, Value> = QUANTITIES
            .iter()
            .map(|q| q.2)
            .chain(every_metric().map(|m| m.1))
            .filter(|unit| !unit.is_empty())
            .map(|unit| (unit.to_string(), units.unit(unit).into()))
            .collect();
        answer.insert(
            units.name().to_string(),
            serde_json::json!({ "paths": paths, "units": named }),
        );
    }
    Answer::json(Value::Object(answer).to_string() + "\n")
}

// ---------------------------------------------------------------------------------------------
// Requests: the body as a problem, the computation under the time limit.

/// A request's problem as TOML text, and the request's own options (keys that
/// are not sections of a problem file, such as `"series"`), taken out of it.
#[derive(Debug)]
pub struct Request {
    /// The problem as TOML text, for [`ProblemSpec::parse`].
    pub text: String,
    /// The options named in `options`, as given.
    pub options: Map<String, Value>,
    /// The problem as JSON (dotted keys expanded), for messages that name its keys.
    json: Value,
    /// The units its problem is written in, in which its messages name its keys.
    units: Units,
}

/// The body of a request as a problem: a JSON object with the sections and keys
/// of a problem file, plus the endpoint's `options`. Refused with a message: a
/// body that is no JSON object, a number no 64-bit float holds, a `[measurement]`
/// section, a key that names a path, a `null`, and anything TOML cannot hold.
pub fn request(body: &[u8], options: &[&str]) -> Result<Request, InputError> {
    let value: Value = serde_json::from_slice(body)
        .map_err(|e| InputError::new("the request body", "not JSON", format!("a JSON object ({e})")))?;
    let Value::Object(mut sections) = value else {
        return Err(InputError::new(
            "the request body",
            "not a JSON object",
            "a JSON object with the sections of a problem file, e.g. {\"system\": {…}, \"friction\": {…}}",
        ));
    };
    if let Some(refused) = vanishing_number(body) {
        return Err(refused);
    }
    let mut taken = Map::new();
    for option in options {
        if let Some(v) = sections.remove(*option) {
            taken.insert(option.to_string(), v);
        }
    }
    let sections = expand_dotted(sections);
    if sections.contains_key("measurement") {
        return Err(InputError::new(
            "measurement",
            "a section of the request",
            "absent: the server reads no files (fit a measurement with `stickslip identify` on the command line)",
        ));
    }
    refuse_paths_and_nulls(&sections, "")?;
    let json = Value::Object(sections);
    let table = toml::Value::try_from(&json).map_err(|e| {
        InputError::new(
            "the request body",
            "not a problem",
            format!("a problem file's values ({e})"),
        )
    })?;
    let text = toml::to_string(&table).map_err(|e| {
        InputError::new(
            "the request body",
            "not a problem",
            format!("a problem file's values ({e})"),
        )
    })?;
    Ok(Request {
        units: ProblemSpec::units_of(&text, &[]),
        text,
        options: taken,
        json,
    })
}

impl Request {
    /// The request's problem, parsed as the command line parses a file. A value
    /// of the wrong kind or an unknown key is named by its path in the JSON.
    fn spec(&self) -> Result<ProblemSpec, Error> {
        ProblemSpec::parse(&self.text, ORIGIN, &[]).map_err(|error| match error {
            // The parser's message quotes a line of the TOML text the server made: the
            // same problem read from the JSON itself names the key instead.
            Error::Syntax { message, .. } => self.syntax_error().unwrap_or(Error::Syntax {
                origin: "the request body".into(),
                message,
            }),
            error => error,
        })
    }

    /// The request's problem, validated.
    fn problem(&self) -> Result<Problem, Error> {
        Ok(self.spec()?.validate()?)
    }

    /// `None` where a rotary problem's key is refused by its name (the parser's
    /// message names it as sent already).
    fn syntax_error(&self) -> Option<Error> {
        let (json, text) = self.linear()?;
        let message = match serde_path_to_error::deserialize::<_, ProblemSpec>(json.as_ref()) {
            Err(e) => {
                let path = self.units.speak_text(&json_path(e.path()));
                let inner = e.into_inner().to_string();
                if path.is_empty() {
                    inner
                } else {
                    format!("{path}: {inner}")
                }
            }
            // Read from JSON but not from TOML (no such problem is known): TOML's message without its place.
            Ok(_) => toml::from_str::<ProblemSpec>(&text)
                .err()
                .map_or_else(|| "not a problem".to_string(), |e| e.message().trim_end().to_string()),
        };
        Some(Error::Syntax {
            origin: "the request body".into(),
            message,
        })
    }

    /// The problem as JSON and as TOML text with the linear keys that the typed
    /// reading takes: a rotary problem's renamed as the parser renames them
    /// ([`Units::translate`]), any other as sent; `None` where the renaming refuses a key.
    fn linear(&self) -> Option<(std::borrow::Cow<'_, Value>, std::borrow::Cow<'_, str>)> {
        use std::borrow::Cow;
        let sent = Some((Cow::Borrowed(&self.json), Cow::Borrowed(self.text.as_str())));
        if self.units == Units::Linear {
            return sent;
        }
        let Ok(mut table) = toml::from_str::<toml::Table>(&self.text) else {
            return sent;
        };
        Units::translate(&mut table).ok()?;
        match (serde_json::to_value(&table), toml::to_string(&table)) {
            (Ok(json), Ok(text)) => Some((Cow::Owned(json), Cow::Owned(text))),
            _ => sent,
        }
    }
}

/// A key's path as the command line writes it: `design.vary[1].min`, arrays from 1.
fn json_path(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut text = String::new();
    for segment in path {
        match segment {
            Segment::Seq { index } => text.push_str(&format!("[{}]", index + 1)),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                if !text.is_empty() {
                    text.push('.');
                }
                text.push_str(key);
            }
            Segment::Unknown => {}
        }
    }
    text
}

/// The first number of `body` (valid JSON) that is not zero but that a 64-bit
/// float rounds to zero (`1e-400`), refused as written at its path: read, it
/// would be reported, or worse used, as 0.
fn vanishing_number(body: &[u8]) -> Option<InputError> {
    // Where the scan is: an object (with the key whose value is being read) or an array.
    enum Frame {
        Object(Option<String>),
        Array(usize),
    }
    let mut stack: Vec<Frame> = Vec::new();
    let mut i = 0;
    while i < body.len() {
        match body[i] {
            b'{' => stack.push(Frame::Object(None)),
            b'[' => stack.push(Frame::Array(0)),
            b'}' | b']' => {
                stack.pop();
            }
            b',' => match stack.last_mut() {
                Some(Frame::Array(n)) => *n += 1,
                Some(Frame::Object(key)) => *key = None,
                None => {}
            },
            b'"' => {
                let start = i;
                i += 1;
                while i < body.len() && body[i] != b'"' {
                    i += if body[i] == b'\\' { 2 } else { 1 };
                }
                if let Some(Frame::Object(key @ None)) = stack.last_mut() {
                    *key = serde_json::from_slice::<String>(&body[start..=i.min(body.len() - 1)]).ok();
                }
            }
            b'-' | b'0'..=b'9' => {
                let start = i;
                while i + 1 < body.len() && matches!(body[i + 1], b'0'..=b'9' | b'.' | b'e' | b'E' | b'+' | b'-') {
                    i += 1;
                }
                let text = String::from_utf8_lossy(&body[start..=i]).to_string();
                let mantissa = text.split(['e', 'E']).next().unwrap_or_default();
                let vanishes =
                    text.parse::<f64>().is_ok_and(|x| x == 0.0) && mantissa.bytes().any(|b| matches!(b, b'1'..=b'9'));
                if vanishes {
                    let mut path = String::new();
                    for frame in &stack {
                        match frame {
                            Frame::Object(Some(key)) => {
                                if !path.is_empty() {
                                    path.push('.');
                                }
                                path.push_str(key);
                            }
                            Frame::Array(n) => path.push_str(&format!("[{}]", n + 1)),
                            Frame::Object(None) => {}
                        }
                    }
                    // As written: `InputError::new` would show the number read, 0.
                    return Some(InputError {
                        place: crate::error::Place::Problem,
                        field: path,
                        value: text,
                        allowed: "a number that a 64-bit float holds, 0 or at least 4.9e-324 in size \
                                  (a smaller one would be read as 0)"
                            .into(),
                    });
                }
            }
            _ => {}
        }
        i += 1;
    }
    None
}

/// `{"a.b": 1}` as `{"a": {"b": 1}}`, in every object, merged with what is there.
fn expand_dotted(map: Map<String, Value>) -> Map<String, Value> {
    let mut out = Map::new();
    for (key, value) in map {
        let value = expand_value(value);
        let mut parts: Vec<&str> = key.split('.').collect();
        let last = parts.pop().unwrap_or_default();
        let mut place = &mut out;
        for part in parts {
            let entry = place
                .entry(part.to_string())
                .or_insert_with(|| Value::Object(Map::new()));
            if !entry.is_object() {
                *entry = Value::Object(Map::new());
            }
            place = entry.as_object_mut().expect("made an object above");
        }
        match (place.get_mut(last), value) {
            (Some(Value::Object(there)), Value::Object(new)) => there.extend(new),
            (_, value) => {
                place.insert(last.to_string(), value);
            }
        }
    }
    out
}

fn expand_value(value: Value) -> Value {
    match value {
        Value::Object(map) => Value::Object(expand_dotted(map)),
        Value::Array(items) => Value::Array(items.into_iter().map(expand_value).collect()),
        other => other,
    }
}

fn refuse_paths_and_nulls(map: &Map<String, Value>, at: &str) -> Result<(), InputError> {
    for (key, value) in map {
        let place = if at.is_empty() {
            key.clone()
        } else {
            format!("{at}.{key}")
        };
        if PATH_KEYS.contains(&key.as_str()) {
            return Err(InputError::new(
                place,
                value,
                "absent: the server reads and writes no files, so a request names no path",
            ));
        }
        refuse_in_value(value, &place)?;
    }
    Ok(())
}

fn refuse_in_value(value: &Value, place: &str) -> Result<(), InputError> {
    match value {
        Value::Null => Err(InputError::new(
            place,
            "null",
            "a value (a problem has no null: leave the key out)",
        )),
        Value::Object(map) => refuse_paths_and_nulls(map, place),
        // Numbered from 1, as the command line numbers `design.vary[1]`.
        Value::Array(items) => items
            .iter()
            .enumerate()
            .try_for_each(|(i, item)| refuse_in_value(item, &format!("{place}[{}]", i + 1))),
        _ => Ok(()),
    }
}

/// Cancels its token when dropped: when the client goes away, hyper drops the
/// request's future, and the computation stops with it.
struct CancelOnDrop(Cancel);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

/// Run `work` on the blocking pool under a cancellation token, if a worker is
/// free (else a 503 at once). At the time limit the token is cancelled and the
/// answer is a 503; the worker is free again when the computation has stopped.
/// Its error is named in `units`, the request's problem's, as the command line names it.
async fn compute(
    shared: &Shared,
    units: Units,
    work: impl FnOnce() -> Result<Answer, Error> + Send + 'static,
) -> Result<Answer, Failure> {
    let unavailable = |message: String| Failure {
        status: StatusCode::SERVICE_UNAVAILABLE,
        message,
    };
    let Ok(permit) = shared.running.clone().try_acquire_owned() else {
        return Err(unavailable(format!(
            "the server is busy: {} computations are running, its most (stickslip serve --workers); \
             try again when one has ended",
            shared.workers
        )));
    };
    let limit = shared.timeout;
    let token = shared.stopping.child(Some(Instant::now() + limit));
    let _cancel_on_drop = CancelOnDrop(token.clone());
    let work_token = token.clone();
    let task = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        cancel::scope(Some(&work_token), work)
    });
    let outcome = tokio::time::timeout(limit, task).await;
    let stopped = || {
        if shared.stopping.is_cancelled() {
            unavailable("the server is stopping (Ctrl-C or SIGTERM): the computation was cancelled".into())
        } else {
            unavailable(format!(
                "the computation took longer than {} s, the server's time limit (stickslip serve --timeout), \
                 and was stopped",
                format_significant(limit.as_secs_f64(), 6)
            ))
        }
    };
    match outcome {
        Err(_) => Err(stopped()),
        Ok(Err(joined)) => Err(Failure {
            status: StatusCode::INTERNAL_SERVER_ERROR,
            message: format!("the computation failed: {joined}"),
        }),
        // Cancelled, whatever error that made on the way out.
        Ok(Ok(Err(_))) if token.is_cancelled() => Err(stopped()),
        Ok(Ok(answer)) => answer.map_err(|error| Failure::from(units.speak_error(error))),
    }
}

/// The body as a problem, with its options, or the 400 (413 for too large a body).
fn body_problem(body: Result<Bytes, BytesRejection>, options: &[&str]) -> Result<Request, Failure> {
    let body = body.map_err(|rejection| Failure {
        status: rejection.status(),
        message: if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
            format!("the request body is larger than {MAX_BODY} bytes (1 MiB), the server's limit")
        } else {
            rejection.body_text()
        },
    })?;
    Ok(request(&body, options)?)
}

fn flag(request: &Request, name: &str) -> Result<bool, Failure> {
    match request.options.get(name) {
        None => Ok(false),
        Some(Value::Bool(b)) => Ok(*b),
        Some(other) => Err(InputError::new(name, other, "true or false").into()),
    }
}

/// `POST /api/simulate`: the metrics as `stickslip simulate --format json`; with
/// `"series": true`, `{"metrics": …, "series": {"t": […], "x", "v", "friction", "mode"}}`,
/// and `"motor_speed"`, `"motor_torque"` in the series of a motor drive.
async fn simulate(State(shared): State<Arc<Shared>>, body: Result<Bytes, BytesRejection>) -> Result<Answer, Failure> {
    let request = body_problem(body, &["series"])?;
    let series = flag(&request, "series")?;
    compute(&shared, request.units, move || {
        let problem = request.problem()?;
        // The server's bound on the step first: it is above the library's, so that a
        // step raised to meet one message is not refused by the other.
        if series && problem.duration() / problem.output_step() > MAX_RESPONSE_SERIES_ROWS {
            return Err(InputError::new(
                "simulation.output_step",
                problem.output_step(),
                format!(
                    "a step ≥ {} s, so that the series of {} s has at most {MAX_RESPONSE_SERIES_ROWS} rows (the server's limit; \
                     `stickslip simulate --series` writes longer ones)",
                    format_significant(problem.duration() / MAX_RESPONSE_SERIES_ROWS, 6),
                    format_significant(problem.duration(), 6),
                ),
            )
            .into());
        }
        let metrics = problem.method().metrics(problem.design(), problem.duration())?;
        if !series {
            return Ok(Answer::json(report::metrics_json(&metrics)));
        }
        problem.check_series_size()?;
        let samples = problem
            .method()
            .sample(problem.design(), problem.duration(), problem.output_step())?;
        let column = |f: fn(&crate::engine::trajectory::State) -> Value| samples.iter().map(f).collect::<Vec<_>>();
        let mut series = serde_json::json!({
            "t": column(|s| s.t.into()),
            "x": column(|s| s.x.into()),
            "v": column(|s| s.v.into()),
            "friction": column(|s| s.friction_force.into()),
            "mode": column(|s| s.mode.name().into()),
        });
        if samples.first().is_some_and(|s| s.motor.is_some()) {
            // As `--series` names them; a motor drive's every sample carries its motor.
            series["motor_speed"] = column(|s| s.motor.map_or(Value::Null, |m| m.speed.into())).into();
            series["motor_torque"] = column(|s| s.motor.map_or(Value::Null, |m| m.torque.into())).into();
        }
        let answer = serde_json::json!({
            "metrics": serde_json::from_str::<Value>(&report::metrics_json(&metrics)).expect("metrics are JSON"),
            "series": series,
        });
        Ok(Answer::json(answer.to_string() + "\n"))
    })
    .await
}

/// `POST /api/problem-file`: the request's problem as the TOML text that the server
/// reads (checked: a problem that is not valid is a 400), for "download problem file".
async fn problem_file(body: Result<Bytes, BytesRejection>) -> Result<Answer, Failure> {
    let request = body_problem(body, &[])?;
    request
        .problem()
        .map_err(|error| Failure::from(request.units.speak_error(error)))?;
    Ok(Answer {
        media_type: "application/toml",
        text: format!(
            "# A stickslip problem file, saved from the design explorer (stickslip serve).\n{}",
            request.text
        ),
    })
}

/// The request's `"margin"` option, the command line's `--margin`: in place of `design.margin`.
fn margin_option(request: &Request) -> Result<Option<f64>, Failure> {
    match request.options.get("margin") {
        None => Ok(None),
        Some(value) => match value.as_f64() {
            Some(m) => Ok(Some(m)),
            None => Err(InputError::new("margin", value, "a number from 0 to 1 (the required v_min/u)").into()),
        },
    }
}

/// `POST /api/min-damping` and `POST /api/design`: as `stickslip min-damping` and
/// `stickslip design` with `--format json` (`"margin"` is their `--margin`).
async fn advise(shared: &Shared, body: Result<Bytes, BytesRejection>, query: Query) -> Result<Answer, Failure> {
    let request = body_problem(body, &["margin"])?;
    let margin = margin_option(&request)?;
    compute(shared, request.units, move || {
        let spec = request.spec()?;
        Ok(Answer::json(
            commands::advice::advise(&spec, query, margin, "margin")?.json(),
        ))
    })
    .await
}

async fn min_damping(
    State(shared): State<Arc<Shared>>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Answer, Failure> {
    advise(&shared, body, Query::MinDamping).await
}

async fn design(State(shared): State<Arc<Shared>>, body: Result<Bytes, BytesRejection>) -> Result<Answer, Failure> {
    advise(&shared, body, Query::Design).await
}

/// `POST /api/risk`: as `stickslip risk --format json`, the probability of
/// failing the requirement under the problem's `[uncertainty]`. The body is the
/// whole problem, with no overrides: a drawn parameter's value in it is the
/// file's, which every draw replaces (the page sends the file's own).
async fn risk(State(shared): State<Arc<Shared>>, body: Result<Bytes, BytesRejection>) -> Result<Answer, Failure> {
    let request = body_problem(body, &[])?;
    compute(&shared, request.units, move || {
        let spec = request.spec()?;
        Ok(Answer::json(commands::risk::risk(&spec, &[])?.json()))
    })
    .await
}

/// `POST /api/safe-region`: as `stickslip safe-region --format json` over the axes of
/// `[safe_region]` (x, y); with `"svg": true` the figure that its `--out` writes.
async fn safe_region(
    State(shared): State<Arc<Shared>>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Answer, Failure> {
    let request = body_problem(body, &["svg"])?;
    let svg = flag(&request, "svg")?;
    compute(&shared, request.units, move || {
        let spec = request.spec()?;
        let answer = commands::safe_region::safe_region(&spec, None, None, ("safe_region.x", "safe_region.y"))?;
        Ok(if svg {
            Answer {
                media_type: "image/svg+xml",
                text: answer.svg()?,
            }
        } else {
            Answer::json(answer.json())
        })
    })
    .await
}

/// `POST /api/report`: the guideline report as `stickslip report` writes its `report.html`
/// (figures inline).
async fn guideline_report(
    State(shared): State<Arc<Shared>>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Answer, Failure> {
    let request = body_problem(body, &[])?;
    compute(&shared, request.units, move || {
        let spec = request.spec()?;
        let report = commands::guideline::report(&spec, REPORT_COMMAND)?;
        Ok(Answer {
            media_type: "text/html; charset=utf-8",
            text: report.html,
        })
    })
    .await
}

/// How a report from the server says it was made.
pub const REPORT_COMMAND: &str = "stickslip serve, POST /api/report";

/// `POST /api/sweep`: the grid's rows as `stickslip sweep --format json`, at most
/// [`MAX_SWEEP_POINTS`] of them, computed on one thread.
async fn sweep(State(shared): State<Arc<Shared>>, body: Result<Bytes, BytesRejection>) -> Result<Answer, Failure> {
    let request = body_problem(body, &[])?;
    compute(&shared, request.units, move || {
        let spec = request.spec()?;
        let sweep = Sweep::from_spec(&spec)?;
        let total = sweep.grid().len();
        if total > MAX_SWEEP_POINTS {
            return Err(InputError::new(
                "sweep",
                format!("a grid of {total} points"),
                format!(
                    "at most {MAX_SWEEP_POINTS} points per request (the server's limit; `stickslip sweep` computes larger grids)"
                ),
            )
            .into());
        }
        let workers = Workers::new(Some(1))?;
        sweep.validate(0..total, &workers)?;
        let format = RowFormat::Json;
        let mut text = format.head(&sweep).into_bytes();
        // The rows stop at the next chunk once the computation is cancelled.
        sweep.write_rows(0..total, &format.rows(&sweep), &mut text, &|_| {}, &workers)?;
        text.extend_from_slice(format.tail().as_bytes());
        Ok(Answer::json(String::from_utf8(text).expect("rows are UTF-8")))
    })
    .await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_is_the_problem_file_as_toml() {
        let body = br#"{"system": {"mass": 1, "stiffness": 2.0, "damping_ratio": 0.141, "drive_velocity": 0.1},
            "friction": {"mu": 0.1, "static_ratio": 1.5},
            "sweep": {"system.damping_ratio": {"from": 0.0, "to": 0.5, "steps": 6}},
            "series": true}"#;
        let request = request(body, &["series"]).unwrap();
        assert_eq!(request.options.get("series"), Some(&Value::Bool(true)));
        let spec = ProblemSpec::parse(&request.text, "request", &[]).unwrap();
        assert_eq!(spec.system.mass, Some(1.0));
        assert_eq!(Sweep::from_spec(&spec).unwrap().grid().len(), 6);
    }

    #[test]
    fn paths_measurements_and_nulls_are_refused() {
        let refused = |body: &str| request(body.as_bytes(), &[]).unwrap_err();
        assert_eq!(
            refused(r#"{"measurement": {"peak_velocity": 1.0}}"#).field,
            "measurement"
        );
        assert_eq!(refused(r#"{"report": {"out": "/tmp/x"}}"#).field, "report.out");
        assert_eq!(refused(r#"{"system": {"mass": null}}"#).field, "system.mass");
        assert_eq!(
            refused(r#"{"design": {"vary": [{"min": 1}, {"min": null}]}}"#).field,
            "design.vary[2].min"
        );
        assert_eq!(refused("[1, 2]").field, "the request body");
        assert_eq!(refused("{").field, "the request body");
    }

    #[test]
    fn a_number_that_rounds_to_zero_is_refused_as_written() {
        let refused = |body: &str| request(body.as_bytes(), &[]).unwrap_err();
        let error = refused(r#"{"system": {"stiffness": 2, "mass": 1e-400}}"#);
        assert_eq!((error.field.as_str(), error.value.as_str()), ("system.mass", "1e-400"));
        let error = refused(r#"{"a": [1, {"b\"]": [0, 0.0, -0E5, 0.5e-330]}]}"#);
        assert_eq!(
            (error.field.as_str(), error.value.as_str()),
            ("a[2].b\"][4]", "0.5e-330")
        );
        // Zeros, small numbers a float holds, and numbers inside strings are read.
        assert!(request(br#"{"x": [0, -0.0, 0e10, 5e-324, 1e300], "y": "1e-400"}"#, &[]).is_ok());
    }
}
