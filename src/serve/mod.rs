//! The browser design explorer behind `stickslip serve`: an HTTP server (axum on
//! tokio) with one page and a JSON API over the library's queries.
//!
//! A request body is a problem as JSON, with the same sections and keys as the
//! TOML file (`{"system": {"mass": 1.0, …}, "friction": {…}}`; a dotted key such
//! as `"system.damping_ratio"` in `[sweep]` may be written nested or as one key).
//! It is turned into TOML text and read by [`ProblemSpec::parse`], so that a bad
//! value gets the command line's message (HTTP 400, `{"error": message}`), and the
//! answers are the command line's `--format json` text, made by the same renderers.
//!
//! What a request cannot do:
//! - read or write a file: a `[measurement]` section, or any key that names a path
//!   (`file`, `path`, `dir`, `out`), is refused with 400;
//! - send more than [`MAX_BODY`] bytes (413), or ask for more than
//!   [`MAX_SWEEP_POINTS`] sweep points or [`MAX_SERIES_ROWS`] series rows (400);
//! - hold a worker: every computation runs on tokio's blocking pool under the
//!   server's time limit, and an answer that is late is a 503 with a message
//!   while the other requests go on being answered. A sweep stops at its time
//!   limit; another computation runs to its end in the background, unanswered.

use std::future::Future;
use std::io::Write;
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use serde_json::{Map, Value};

use crate::commands;
use crate::commands::advice::Query;
use crate::error::{Error, InputError};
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
/// `"series": true` returns (the duration over the output step).
pub const MAX_SERIES_ROWS: f64 = 200_000.0;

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
    /// The time limit of one computation; a later answer is a 503.
    pub timeout: Duration,
}

/// The state every handler shares.
#[derive(Debug)]
struct Shared {
    /// The starting problem as JSON, without the sections the server refuses.
    problem: Value,
    timeout: Duration,
}

/// The router of the page and the API, for a validated starting problem: an
/// error names the starting problem's first bad value, as the command line does.
pub fn app(settings: Settings) -> Result<Router, Error> {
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
    let shared = Arc::new(Shared {
        problem,
        timeout: settings.timeout,
    });
    Ok(Router::new()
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
        .route("/api/simulate", post(simulate))
        .route("/api/min-damping", post(min_damping))
        .route("/api/design", post(design))
        .route("/api/safe-region", post(safe_region))
        .route("/api/report", post(guideline_report))
        .route("/api/sweep", post(sweep))
        .route("/api/problem-file", post(problem_file))
        .fallback(not_found)
        .layer(DefaultBodyLimit::max(MAX_BODY))
        .with_state(shared))
}

/// Serve `app` on `listener` (each connection with `TCP_NODELAY`) until `shutdown`
/// completes, then finish the requests in flight (graceful shutdown).
pub async fn run(
    listener: tokio::net::TcpListener,
    app: Router,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    use axum::serve::ListenerExt;
    // Without Nagle's algorithm: a small answer written in two parts would otherwise
    // wait for the client's delayed acknowledgement (40 ms on Linux) before its second.
    let listener = listener.tap_io(|stream| {
        // A socket that refuses the option is served all the same, only later.
        let _ = stream.set_nodelay(true);
    });
    axum::serve(listener, app).with_graceful_shutdown(shutdown).await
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
             /api/safe-region, /api/sweep, /api/report, /api/problem-file, /api/problem and /api/schema)",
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
}

/// The body of a request as a problem: a JSON object with the sections and keys
/// of a problem file, plus the endpoint's `options`. Refused with a message: a
/// body that is no JSON object, a `[measurement]` section, a key that names a
/// path, a `null`, and anything TOML cannot hold.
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
    let table = toml::Value::try_from(Value::Object(sections)).map_err(|e| {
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
    Ok(Request { text, options: taken })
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
            "a value (TOML has no null: leave the key out)",
        )),
        Value::Object(map) => refuse_paths_and_nulls(map, place),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .try_for_each(|(i, item)| refuse_in_value(item, &format!("{place}[{i}]"))),
        _ => Ok(()),
    }
}

/// Run `work` on the blocking pool; an answer later than the server's limit is a 503.
async fn compute(
    shared: &Shared,
    work: impl FnOnce(Instant) -> Result<Answer, Failure> + Send + 'static,
) -> Result<Answer, Failure> {
    let limit = shared.timeout;
    let deadline = Instant::now() + limit;
    let late = || Failure {
        status: StatusCode::SERVICE_UNAVAILABLE,
        message: format!(
            "the computation took longer than {} s, the server's time limit (stickslip serve --timeout)",
            format_significant(limit.as_secs_f64(), 6)
        ),
    };
    match tokio::time::timeout(limit, tokio::task::spawn_blocking(move || work(deadline))).await {
        Err(_) => Err(late()),
        Ok(Err(joined)) => Err(Failure {
            status: StatusCode::INTERNAL_SERVER_ERROR,
            message: format!("the computation failed: {joined}"),
        }),
        Ok(Ok(Err(failure))) if failure.message == TIMED_OUT => Err(late()),
        Ok(Ok(answer)) => answer,
    }
}

/// The message of a sweep stopped at its deadline (replaced by the 503's own).
const TIMED_OUT: &str = "the computation reached the server's time limit";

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
/// `"series": true`, `{"metrics": …, "series": {"t": […], "x", "v", "friction", "mode"}}`.
async fn simulate(State(shared): State<Arc<Shared>>, body: Result<Bytes, BytesRejection>) -> Result<Answer, Failure> {
    let request = body_problem(body, &["series"])?;
    let series = flag(&request, "series")?;
    compute(&shared, move |_| {
        let problem = Problem::from_toml_str(&request.text, ORIGIN, &[])?;
        let metrics = problem.method().metrics(problem.design(), problem.duration())?;
        if !series {
            return Ok(Answer::json(report::metrics_json(&metrics)));
        }
        problem.check_series_size()?;
        let rows = problem.duration() / problem.output_step();
        if rows > MAX_SERIES_ROWS {
            return Err(InputError::new(
                "simulation.output_step",
                problem.output_step(),
                format!(
                    "a step ≥ {} s, so that the series of {} s has at most {MAX_SERIES_ROWS} rows (the server's limit; \
                     `stickslip simulate --series` writes longer ones)",
                    format_significant(problem.duration() / MAX_SERIES_ROWS, 6),
                    format_significant(problem.duration(), 6),
                ),
            )
            .into());
        }
        let samples = problem
            .method()
            .sample(problem.design(), problem.duration(), problem.output_step())?;
        let column = |f: fn(&crate::engine::trajectory::State) -> Value| samples.iter().map(f).collect::<Vec<_>>();
        let answer = serde_json::json!({
            "metrics": serde_json::from_str::<Value>(&report::metrics_json(&metrics)).expect("metrics are JSON"),
            "series": {
                "t": column(|s| s.t.into()),
                "x": column(|s| s.x.into()),
                "v": column(|s| s.v.into()),
                "friction": column(|s| s.friction_force.into()),
                "mode": column(|s| s.mode.name().into()),
            }
        });
        Ok(Answer::json(answer.to_string() + "\n"))
    })
    .await
}

/// `POST /api/problem-file`: the request's problem as the TOML text that the server
/// reads (checked: a problem that is not valid is a 400), for "download problem file".
async fn problem_file(body: Result<Bytes, BytesRejection>) -> Result<Answer, Failure> {
    let request = body_problem(body, &[])?;
    ProblemSpec::parse(&request.text, ORIGIN, &[])?.validate()?;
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
    compute(shared, move |_| {
        let spec = ProblemSpec::parse(&request.text, ORIGIN, &[])?;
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

/// `POST /api/safe-region`: as `stickslip safe-region --format json` over the axes of
/// `[safe_region]` (x, y); with `"svg": true` the figure that its `--out` writes.
async fn safe_region(
    State(shared): State<Arc<Shared>>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Answer, Failure> {
    let request = body_problem(body, &["svg"])?;
    let svg = flag(&request, "svg")?;
    compute(&shared, move |_| {
        let spec = ProblemSpec::parse(&request.text, ORIGIN, &[])?;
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
    compute(&shared, move |_| {
        let spec = ProblemSpec::parse(&request.text, ORIGIN, &[])?;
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

/// Bytes kept in memory until a deadline; a write after it fails, which stops a sweep.
struct Until<'a> {
    out: &'a mut Vec<u8>,
    deadline: Instant,
}

impl Write for Until<'_> {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        if Instant::now() > self.deadline {
            return Err(std::io::Error::new(std::io::ErrorKind::TimedOut, TIMED_OUT));
        }
        self.out.extend_from_slice(bytes);
        Ok(bytes.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// `POST /api/sweep`: the grid's rows as `stickslip sweep --format json`, at most
/// [`MAX_SWEEP_POINTS`] of them, computed on one thread.
async fn sweep(State(shared): State<Arc<Shared>>, body: Result<Bytes, BytesRejection>) -> Result<Answer, Failure> {
    let request = body_problem(body, &[])?;
    compute(&shared, move |deadline| {
        let spec = ProblemSpec::parse(&request.text, ORIGIN, &[])?;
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
        let mut text = format.head(sweep.grid()).into_bytes();
        let mut sink = Until {
            out: &mut text,
            deadline,
        };
        sweep
            .write_rows(0..total, &format.rows(sweep.grid()), &mut sink, &|_| {}, &workers)
            .map_err(|e| match e {
                Error::Io { .. } => Failure::bad_request(TIMED_OUT),
                e => e.into(),
            })?;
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
        assert_eq!(refused("[1, 2]").field, "the request body");
        assert_eq!(refused("{").field, "the request body");
    }
}
