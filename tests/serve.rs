//! `stickslip serve`: the API answers what the command line prints, refuses what it
//! must, keeps its limits, and answers many clients at once. Each test starts the
//! binary on an ephemeral port (`--port 0`, the port read from its first stderr line)
//! and talks to it with a small HTTP/1.1 client on `std::net::TcpStream`.

use crate::common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// A running `stickslip serve`, stopped (SIGTERM, then a wait) when dropped.
struct Server {
    child: Child,
    port: u16,
    stderr: std::sync::mpsc::Receiver<String>,
}

impl Server {
    fn start(args: &[&str]) -> Server {
        let mut child = std::process::Command::new(common::cargo_bin("stickslip"))
            .arg("serve")
            .args(args)
            .args(["--port", "0"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
        let first = lines.next().expect("a first stderr line").unwrap();
        let port = first
            .strip_prefix("listening on http://127.0.0.1:")
            .and_then(|rest| rest.strip_suffix('/'))
            .unwrap_or_else(|| panic!("first stderr line: {first}"))
            .parse()
            .unwrap();
        let (send, stderr) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in lines.map_while(Result::ok) {
                if send.send(line).is_err() {
                    break;
                }
            }
        });
        Server { child, port, stderr }
    }

    fn get(&self, path: &str) -> (u16, String) {
        http(self.port, "GET", path, b"")
    }

    fn post(&self, path: &str, body: &str) -> (u16, String) {
        http(self.port, "POST", path, body.as_bytes())
    }

    /// Send `signal` (2 for Ctrl-C's SIGINT, 15 for SIGTERM); the exit status of the graceful shutdown.
    fn stop(mut self, signal: i32) -> std::process::ExitStatus {
        // SAFETY: a signal to our own child, by its id.
        unsafe { libc_kill(self.child.id() as i32, signal) };
        let started = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            assert!(
                started.elapsed() < Duration::from_secs(10),
                "serve did not stop on SIGTERM"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

unsafe extern "C" {
    #[link_name = "kill"]
    fn libc_kill(pid: i32, signal: i32) -> i32;
    #[link_name = "sysconf"]
    fn libc_sysconf(name: i32) -> i64;
}

impl Server {
    /// The CPU time the server process has used so far (user and system, all
    /// threads), from `/proc/PID/stat`.
    fn cpu(&self) -> Duration {
        let stat = std::fs::read_to_string(format!("/proc/{}/stat", self.child.id())).unwrap();
        // The fields after the command's name, which is in parentheses: utime and stime are 14 and 15.
        let fields: Vec<&str> = stat.rsplit_once(')').unwrap().1.split_whitespace().collect();
        let ticks: u64 = fields[11].parse::<u64>().unwrap() + fields[12].parse::<u64>().unwrap();
        // SAFETY: sysconf(_SC_CLK_TCK), _SC_CLK_TCK = 2 on Linux.
        let per_second = unsafe { libc_sysconf(2) } as f64;
        Duration::from_secs_f64(ticks as f64 / per_second)
    }

    /// The CPU time the server uses in `window`, once `settle` has passed.
    fn cpu_in(&self, settle: Duration, window: Duration) -> Duration {
        std::thread::sleep(settle);
        let before = self.cpu();
        std::thread::sleep(window);
        self.cpu() - before
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            self.child.kill().ok();
            self.child.wait().ok();
        }
    }
}

/// One HTTP/1.1 request with `Connection: close`; the status and the body.
fn http(port: u16, method: &str, path: &str, body: &[u8]) -> (u16, String) {
    http_with(
        port,
        method,
        path,
        &[
            ("Host", &format!("127.0.0.1:{port}")),
            ("Content-Type", "application/json"),
        ],
        body,
    )
}

/// One HTTP/1.1 request with `Connection: close` and these headers (no others but its
/// length); the status and the body.
fn http_with(port: u16, method: &str, path: &str, headers: &[(&str, &str)], body: &[u8]) -> (u16, String) {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let mut head = format!("{method} {path} HTTP/1.1\r\nConnection: close\r\n");
    for (name, value) in headers {
        head.push_str(&format!("{name}: {value}\r\n"));
    }
    head.push_str(&format!("Content-Length: {}\r\n\r\n", body.len()));
    stream.write_all(head.as_bytes()).unwrap();
    // A body over the limit may be refused before it is all sent: the answer still comes.
    let _ = stream.write_all(body);
    let mut answer = Vec::new();
    let _ = stream.read_to_end(&mut answer);
    let text = String::from_utf8(answer).expect("a UTF-8 answer");
    let (head, body) = text
        .split_once("\r\n\r\n")
        .unwrap_or_else(|| panic!("no head in {text:?}"));
    let status = head.split(' ').nth(1).unwrap().parse().unwrap();
    let length = head.lines().find_map(|l| {
        l.to_ascii_lowercase()
            .strip_prefix("content-length:")
            .map(|v| v.trim().parse::<usize>().unwrap())
    });
    if let Some(length) = length {
        assert_eq!(body.len(), length, "the body's length is its Content-Length");
    }
    (status, body.to_string())
}

/// A shipped problem file as a request body: its TOML read as JSON, without the
/// sections the server refuses (`[measurement]`, and `[identify]` that needs it).
fn problem_json(name: &str) -> Value {
    let text = std::fs::read_to_string(common::problem(name)).unwrap();
    let mut value = serde_json::to_value(toml::from_str::<toml::Table>(&text).unwrap()).unwrap();
    let sections = value.as_object_mut().unwrap();
    sections.remove("measurement");
    sections.remove("identify");
    value
}

/// `stickslip ARGS` on a problem file stripped like [`problem_json`]: what the server is sent.
fn cli_json(command: &str, name: &str, extra: &[&str]) -> String {
    let dir = common::tempdir().unwrap();
    let path = dir.path().join(name);
    let toml_text = toml::to_string(&toml::Value::try_from(problem_json(name)).unwrap()).unwrap();
    std::fs::write(&path, toml_text).unwrap();
    let assert = common::stickslip()
        .arg(command)
        .arg(&path)
        .args(["--format", "json"])
        .args(extra)
        .assert()
        .success();
    String::from_utf8(assert.get_output().stdout.clone()).unwrap()
}

fn shipped_problems() -> Vec<String> {
    common::names(&common::problem(""))
        .into_iter()
        .filter(|n| n.ends_with(".toml"))
        .collect()
}

fn error_of(body: &str) -> String {
    let value: Value = serde_json::from_str(body).unwrap_or_else(|e| panic!("{e}: {body}"));
    value["error"]
        .as_str()
        .unwrap_or_else(|| panic!("no error in {body}"))
        .to_string()
}

#[test]
fn every_endpoint_answers_the_cli_json_for_the_shipped_problems() {
    // The answers are compared, not the limits: a drive train's design takes seconds.
    let server = Server::start(&["--timeout", "120"]);
    let problems = shipped_problems();
    assert!(problems.len() >= 10, "{problems:?}");
    for name in &problems {
        let body = problem_json(name).to_string();
        let (status, answer) = server.post("/api/simulate", &body);
        assert_eq!(status, 200, "{name}: {answer}");
        assert_eq!(answer, cli_json("simulate", name, &[]), "{name}: /api/simulate");
        let (status, answer) = server.post("/api/min-damping", &body);
        assert_eq!(status, 200, "{name}: {answer}");
        assert_eq!(answer, cli_json("min-damping", name, &[]), "{name}: /api/min-damping");
    }
    // Every shipped problem with a design question, and every one with a sweep.
    let with = |section: &str| -> Vec<&String> {
        let found: Vec<&String> = problems
            .iter()
            .filter(|n| problem_json(n).get(section).is_some())
            .collect();
        assert!(!found.is_empty(), "a shipped problem has [{section}]");
        found
    };
    for name in with("design")
        .into_iter()
        .filter(|n| problem_json(n)["design"].get("vary").is_some())
    {
        let (status, answer) = server.post("/api/design", &problem_json(name).to_string());
        assert_eq!(status, 200, "{name}: {answer}");
        assert_eq!(answer, cli_json("design", name, &[]), "{name}: /api/design");
    }
    for name in with("sweep") {
        let (status, answer) = server.post("/api/sweep", &problem_json(name).to_string());
        assert_eq!(status, 200, "{name}: {answer}");
        assert_eq!(answer, cli_json("sweep", name, &[]), "{name}: /api/sweep");
    }
    // The margin option is the command line's --margin.
    let mut body = problem_json("min-damping.toml");
    body["margin"] = serde_json::json!(0.2);
    let (status, answer) = server.post("/api/min-damping", &body.to_string());
    assert_eq!(status, 200, "{answer}");
    assert_eq!(
        answer,
        cli_json("min-damping", "min-damping.toml", &["--margin", "0.2"])
    );
    // Safe region: the chart point, one axis, two axes; as JSON, and the SVG that --out writes.
    for (axes, stem) in [
        (vec![], "universal-chart"),
        (vec!["system.drive_velocity"], "safe-intervals"),
        (vec!["friction.static_ratio", "system.damping_ratio"], "safe-region"),
    ] {
        let mut body = problem_json("safe-region.toml");
        let mut flags = Vec::new();
        for (key, axis) in ["x", "y"].iter().zip(&axes) {
            body["safe_region"][key] = Value::from(*axis);
            flags.extend([format!("--{key}"), axis.to_string()]);
        }
        let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
        let (status, answer) = server.post("/api/safe-region", &body.to_string());
        assert_eq!(status, 200, "{axes:?}: {answer}");
        assert_eq!(answer, cli_json("safe-region", "safe-region.toml", &flags), "{axes:?}");
        body["svg"] = Value::Bool(true);
        let (status, svg) = server.post("/api/safe-region", &body.to_string());
        assert_eq!(status, 200, "{axes:?}: {svg}");
        let out = common::tempdir().unwrap();
        common::stickslip()
            .arg("safe-region")
            .arg(common::problem("safe-region.toml"))
            .args(&flags)
            .arg("--out")
            .arg(out.path())
            .assert()
            .success();
        let written = std::fs::read_to_string(out.path().join(format!("{stem}.svg"))).unwrap();
        assert_eq!(svg, written, "{axes:?}: the SVG of --out");
    }
    // The report: report.html of `stickslip report`, but for the line that says how it was made.
    let out = common::tempdir().unwrap();
    let report_file = common::problem("guideline-report.toml");
    common::stickslip()
        .arg("report")
        .arg(&report_file)
        .arg("--out")
        .arg(out.path())
        .assert()
        .success();
    let written = std::fs::read_to_string(out.path().join("report.html")).unwrap();
    let (status, html) = server.post("/api/report", &problem_json("guideline-report.toml").to_string());
    assert_eq!(status, 200, "{html}");
    let cli_command = format!(
        "stickslip report {} --out {}",
        report_file.display(),
        out.path().display()
    );
    assert!(written.contains(&cli_command));
    assert!(html.contains(stickslip::serve::REPORT_COMMAND));
    assert_eq!(html.replace(stickslip::serve::REPORT_COMMAND, &cli_command), written);
    // The problem file of the download reads back as the same problem.
    for name in &problems {
        let (status, toml_text) = server.post("/api/problem-file", &problem_json(name).to_string());
        assert_eq!(status, 200, "{name}: {toml_text}");
        let dir = common::tempdir().unwrap();
        let path = dir.path().join("saved.toml");
        std::fs::write(&path, &toml_text).unwrap();
        let printed = common::stickslip()
            .arg("simulate")
            .arg(&path)
            .args(["--format", "json"])
            .assert()
            .success();
        assert_eq!(
            String::from_utf8(printed.get_output().stdout.clone()).unwrap(),
            cli_json("simulate", name, &[]),
            "{name}"
        );
    }
    let (status, schema) = server.get("/api/schema");
    assert_eq!(status, 200);
    let printed = common::stickslip().arg("schema").assert().success();
    assert_eq!(schema.as_bytes(), printed.get_output().stdout.as_slice());
    // The starting problem is the file the server was given (the seed sample by default).
    let (status, problem) = server.get("/api/problem");
    assert_eq!(status, 200);
    assert_eq!(
        serde_json::from_str::<Value>(&problem).unwrap(),
        problem_json("seed-sample.toml")
    );
    // Ctrl-C: a graceful shutdown, exit 0 (not the CLI's 130 of a run interrupted).
    assert!(server.stop(2).success(), "a graceful shutdown exits 0");
}

#[test]
fn a_problem_given_on_the_command_line_is_the_starting_problem() {
    let server = Server::start(&[common::problem("identify-rig.toml").to_str().unwrap()]);
    let (_, problem) = server.get("/api/problem");
    let problem: Value = serde_json::from_str(&problem).unwrap();
    // Without the measurement, which no request may carry.
    assert_eq!(problem, problem_json("identify-rig.toml"));
    assert!(problem.get("measurement").is_none());
    let (status, _) = server.post("/api/simulate", &problem.to_string());
    assert_eq!(status, 200);
    assert!(server.stop(15).success(), "SIGTERM: a graceful shutdown, exit 0");
}

/// The seed sample driven by a stiff motor under PI speed control.
const SEED_MOTOR: &str = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.141\ndrive_velocity = 0.1\n\
                          [friction]\nmu = 0.1\nstatic_ratio = 1.5\n\
                          [drive]\nmodel = \"motor\"\ninertia = 0.5\nkp = 60\nki = 900\n";

/// `/api/simulate` with the series of the problem `text`, against `simulate --series` of
/// it and its metrics: every column of the CSV is the answer's (the CSV's `friction_force`
/// is the answer's `friction`). The CSV's header.
fn assert_series_is_the_cli_series(server: &Server, text: &str) -> String {
    let mut body = serde_json::to_value(toml::from_str::<toml::Table>(text).unwrap()).unwrap();
    body["series"] = Value::Bool(true);
    let (status, answer) = server.post("/api/simulate", &body.to_string());
    assert_eq!(status, 200, "{answer}");
    let answer: Value = serde_json::from_str(&answer).unwrap();
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("p.toml");
    std::fs::write(&file, text).unwrap();
    let csv_path = dir.path().join("series.csv");
    let run = common::stickslip()
        .arg("simulate")
        .arg(&file)
        .args(["--format", "json", "--series"])
        .arg(&csv_path)
        .assert()
        .success();
    let metrics: Value = serde_json::from_slice(&run.get_output().stdout).unwrap();
    assert_eq!(answer["metrics"], metrics);
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let (header, rows) = csv.split_once('\n').unwrap();
    let keys: Vec<&str> = header
        .split(',')
        .map(|name| if name == "friction_force" { "friction" } else { name })
        .collect();
    let series = &answer["series"];
    let mut answered: Vec<&str> = series.as_object().unwrap().keys().map(String::as_str).collect();
    let mut expected = keys.clone();
    answered.sort();
    expected.sort();
    assert_eq!(answered, expected, "the answer's columns are the CSV's");
    let rows: Vec<Vec<&str>> = rows.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(series["t"].as_array().unwrap().len(), rows.len());
    assert!(rows.len() > 1000);
    for (i, row) in rows.iter().enumerate() {
        for (column, key) in keys.iter().enumerate() {
            if *key == "mode" {
                assert_eq!(series["mode"][i], row[column]);
                continue;
            }
            let csv_value: f64 = row[column].parse().unwrap();
            let json_value = series[key][i].as_f64().unwrap();
            // The CSV has 12 significant digits.
            assert!(
                (csv_value - json_value).abs() <= 1e-11 * json_value.abs().max(1e-300) + 1e-300,
                "row {i} {key}: {csv_value} vs {json_value}"
            );
        }
    }
    header.to_string()
}

#[test]
fn the_series_is_the_cli_series() {
    let server = Server::start(&[]);
    let seed = std::fs::read_to_string(common::problem("seed-sample.toml")).unwrap();
    assert_eq!(
        assert_series_is_the_cli_series(&server, &seed),
        "t,x,v,friction_force,mode"
    );
    assert_eq!(
        assert_series_is_the_cli_series(&server, SEED_MOTOR),
        "t,x,v,friction_force,mode,motor_speed,motor_torque"
    );
}

#[test]
fn bad_input_gets_the_cli_message_and_its_status() {
    let server = Server::start(&[]);
    // The same bad value through the command line and the API.
    let mut body = problem_json("seed-sample.toml");
    body["system"]["mass"] = serde_json::json!(-1.0);
    let (status, answer) = server.post("/api/simulate", &body.to_string());
    assert_eq!(status, 400, "{answer}");
    let cli = common::stickslip()
        .args([
            "simulate",
            common::problem("seed-sample.toml").to_str().unwrap(),
            "--set",
            "system.mass=-1",
        ])
        .assert()
        .code(2);
    let stderr = String::from_utf8(cli.get_output().stderr.clone()).unwrap();
    let cli_message = stderr.trim().strip_prefix("error: --set system.mass=-1: ").unwrap();
    assert_eq!(error_of(&answer), cli_message);
    // An unknown section: the parser's own message.
    let (status, answer) = server.post("/api/min-damping", r#"{"sytem": {"mass": 1.0}}"#);
    assert_eq!(status, 400);
    assert!(error_of(&answer).contains("unknown field `sytem`"), "{answer}");
    // Not JSON, not an object.
    for body in ["{", "[1]", "3"] {
        let (status, answer) = server.post("/api/simulate", body);
        assert_eq!(status, 400, "{body}: {answer}");
        assert!(error_of(&answer).contains("the request body"), "{answer}");
    }
    // A flag of the wrong type.
    let mut body = problem_json("seed-sample.toml");
    body["series"] = serde_json::json!("yes");
    let (status, answer) = server.post("/api/simulate", &body.to_string());
    assert_eq!(
        (status, error_of(&answer).starts_with("series = \"yes\"")),
        (400, true),
        "{answer}"
    );
}

#[test]
fn the_risk_is_the_cli_risk_and_refused_as_it_is() {
    let server = Server::start(&[]);
    // The probability under [uncertainty], its interval, method and sensitivity: the CLI's bytes.
    let (status, answer) = server.post("/api/risk", &problem_json("risk-slideway.toml").to_string());
    assert_eq!(status, 200, "{answer}");
    assert_eq!(answer, cli_json("risk", "risk-slideway.toml", &[]));
    let value: Value = serde_json::from_str(&answer).unwrap();
    assert!(value["probability"].as_f64().is_some() && value["interval"].as_array().unwrap().len() == 2);
    // A problem without [uncertainty]: the command line's message, 400 as its exit 2.
    let cli = common::stickslip()
        .args(["risk", common::problem("seed-sample.toml").to_str().unwrap()])
        .assert()
        .code(2);
    let stderr = String::from_utf8(cli.get_output().stderr.clone()).unwrap();
    let prefix = format!("error: {}: ", common::problem("seed-sample.toml").display());
    let cli_message = stderr
        .trim()
        .strip_prefix(&prefix)
        .unwrap_or_else(|| panic!("{stderr}"));
    let (status, answer) = server.post("/api/risk", &problem_json("seed-sample.toml").to_string());
    assert_eq!((status, error_of(&answer)), (400, cli_message.to_string()), "{answer}");
    // A bad distribution is named by its key as sent.
    let mut body = problem_json("risk-slideway.toml");
    body["uncertainty"]["friction"]["mu"]["normal"]["sd"] = serde_json::json!(0.0);
    let (status, answer) = server.post("/api/risk", &body.to_string());
    assert_eq!(status, 400, "{answer}");
    assert!(
        error_of(&answer).starts_with("uncertainty.friction.mu.normal.sd = 0"),
        "{answer}"
    );
    // The request's options are the command line's flags: risk has no --margin.
    let mut body = problem_json("risk-slideway.toml");
    body["margin"] = serde_json::json!(0.2);
    let (status, answer) = server.post("/api/risk", &body.to_string());
    assert_eq!(status, 400, "{answer}");
    assert!(error_of(&answer).contains("margin"), "{answer}");
}

#[test]
fn no_request_reads_or_writes_a_file() {
    let server = Server::start(&[]);
    let mut with_measurement = problem_json("seed-sample.toml");
    with_measurement["measurement"] = serde_json::json!({ "file": "/etc/passwd", "time": "t" });
    let mut with_path = problem_json("seed-sample.toml");
    with_path["report"] = serde_json::json!({ "out": "/tmp/anything" });
    for endpoint in [
        "/api/simulate",
        "/api/min-damping",
        "/api/design",
        "/api/risk",
        "/api/sweep",
        "/api/safe-region",
        "/api/report",
        "/api/problem-file",
    ] {
        let (status, answer) = server.post(endpoint, &with_measurement.to_string());
        assert_eq!(status, 400, "{endpoint}: {answer}");
        assert!(error_of(&answer).contains("the server reads no files"), "{answer}");
        let (status, answer) = server.post(endpoint, &with_path.to_string());
        assert_eq!(status, 400, "{endpoint}: {answer}");
        assert!(error_of(&answer).starts_with("report.out = "), "{answer}");
    }
}

#[test]
fn limits_of_size_paths_and_sweeps() {
    let server = Server::start(&[]);
    let (status, answer) = server.get("/nowhere");
    assert_eq!(status, 404);
    assert!(error_of(&answer).contains("/nowhere"));
    let (status, answer) = server.post("/api/simulate", &" ".repeat((1 << 20) + 1));
    assert_eq!(status, 413, "{answer}");
    assert!(error_of(&answer).contains("1048576 bytes"));
    // Just under the limit is read (and refused for what it is, not for its size).
    let (status, _) = server.post("/api/simulate", &" ".repeat((1 << 20) - 10));
    assert_eq!(status, 400);
    // A grid of 101 × 1000 points is over the cap; the message names both numbers.
    let mut body = problem_json("seed-sample.toml");
    body["sweep"] = serde_json::json!({
        "system.damping_ratio": { "from": 0.0, "to": 0.5, "steps": 101 },
        "friction": { "static_ratio": { "from": 1.1, "to": 2.0, "steps": 1000 } },
    });
    let (status, answer) = server.post("/api/sweep", &body.to_string());
    assert_eq!(status, 400, "{answer}");
    let message = error_of(&answer);
    assert!(
        message.contains("101000 points") && message.contains("at most 100000"),
        "{message}"
    );
    // 100 × 1000 is at the cap and answered.
    body["sweep"]["system.damping_ratio"]["steps"] = serde_json::json!(100);
    let (status, answer) = server.post("/api/sweep", &body.to_string());
    assert_eq!(status, 200, "{answer}");
    assert_eq!(
        serde_json::from_str::<Value>(&answer)
            .unwrap()
            .as_array()
            .unwrap()
            .len(),
        100_000
    );
}

#[test]
fn a_slow_request_times_out_without_blocking_the_others() {
    let server = Server::start(&["--timeout", "2"]);
    // LuGre integrated numerically at 100,000 points: far beyond 2 s.
    let mut slow = problem_json("lugre-1995.toml");
    slow["sweep"] = serde_json::json!({
        "system": { "damping_ratio": { "from": 0.0, "to": 0.5, "steps": 1000 } },
        "friction": { "static_ratio": { "from": 1.1, "to": 2.0, "steps": 100 } },
    });
    let port = server.port;
    let started = Instant::now();
    let slow_request = std::thread::spawn(move || http(port, "POST", "/api/sweep", slow.to_string().as_bytes()));
    std::thread::sleep(Duration::from_millis(200));
    let fast = problem_json("seed-sample.toml").to_string();
    let expected = cli_json("simulate", "seed-sample.toml", &[]);
    let mut answered_while_slow = 0;
    while !slow_request.is_finished() && answered_while_slow < 20 {
        let sent = Instant::now();
        let (status, answer) = server.post("/api/simulate", &fast);
        assert_eq!((status, answer.as_str()), (200, expected.as_str()));
        assert!(
            sent.elapsed() < Duration::from_secs(1),
            "a fast request waited {:?}",
            sent.elapsed()
        );
        answered_while_slow += 1;
    }
    assert_eq!(answered_while_slow, 20, "fast requests answered while the slow one ran");
    let (status, answer) = slow_request.join().unwrap();
    let took = started.elapsed();
    assert_eq!(status, 503, "{answer}");
    assert!(error_of(&answer).contains("took longer than 2 s"), "{answer}");
    assert!(
        took >= Duration::from_secs(2) && took < Duration::from_secs(5),
        "{took:?}"
    );
}

#[test]
fn two_thousand_requests_from_sixteen_clients() {
    let server = Server::start(&[]);
    let names = [
        "seed-sample.toml",
        "min-damping.toml",
        "safe-region.toml",
        "tolerable-stick.toml",
    ];
    let cases: Vec<(String, String)> = names
        .iter()
        .map(|n| (problem_json(n).to_string(), cli_json("simulate", n, &[])))
        .collect();
    let cases = std::sync::Arc::new(cases);
    let port = server.port;
    let started = Instant::now();
    let clients: Vec<_> = (0..16)
        .map(|client| {
            let cases = cases.clone();
            std::thread::spawn(move || {
                (0..125)
                    .map(|i| {
                        let (body, expected) = &cases[(client + i) % cases.len()];
                        let sent = Instant::now();
                        let (status, answer) = http(port, "POST", "/api/simulate", body.as_bytes());
                        let latency = sent.elapsed();
                        assert_eq!((status, &answer), (200, expected));
                        latency
                    })
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    let mut latencies: Vec<Duration> = clients.into_iter().flat_map(|c| c.join().unwrap()).collect();
    let wall = started.elapsed();
    assert_eq!(latencies.len(), 2000);
    latencies.sort();
    let p50 = latencies[999];
    let p99 = latencies[1979];
    eprintln!(
        "serve load test: 2000 /api/simulate from 16 clients in {wall:?}: p50 {p50:?}, p99 {p99:?}, max {:?}",
        latencies[1999]
    );
    assert!(p99 < Duration::from_secs(2), "p99 {p99:?}");
    // Nothing went to stderr but the start-up lines: no request made the server complain.
    let extra: Vec<String> = server
        .stderr
        .try_iter()
        .filter(|l| !l.starts_with("press Ctrl-C"))
        .collect();
    assert!(extra.is_empty(), "{extra:?}");
}

#[test]
fn a_non_loopback_host_is_warned_about() {
    let mut child = std::process::Command::new(common::cargo_bin("stickslip"))
        .args(["serve", "--host", "0.0.0.0", "--port", "0"])
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let first = lines.next().unwrap().unwrap();
    let second = lines.next().unwrap().unwrap();
    child.kill().ok();
    child.wait().ok();
    assert!(first.starts_with("listening on http://0.0.0.0:"), "{first}");
    assert!(second.contains("no authentication"), "{second}");
}

#[test]
fn a_bad_starting_problem_or_flag_is_exit_2() {
    let dir = common::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, "[system]\nmass = -1.0\n").unwrap();
    common::stickslip()
        .arg("serve")
        .arg(&path)
        .assert()
        .code(2)
        .stderr(common::contains("system.mass = -1"));
    for (flag, value) in [("--timeout", "0"), ("--workers", "0"), ("--read-timeout", "0")] {
        common::stickslip()
            .args(["serve", flag, value])
            .assert()
            .code(2)
            .stderr(common::contains(format!("{flag} = 0: must be")));
    }
}

// ---------------------------------------------------------------------------------------------
// Who may ask: the Host, the Origin, the content type.

#[test]
fn a_foreign_host_header_is_refused() {
    let server = Server::start(&["--allow-host", "explorer.example"]);
    let port = server.port;
    let body = problem_json("seed-sample.toml").to_string();
    let json = ("Content-Type", "application/json");
    for host in [
        "attacker.com",
        "attacker.com:80",
        &format!("attacker.com:{port}"),
        "127.0.0.1.attacker.com",
    ] {
        let (status, answer) = http_with(port, "GET", "/api/problem", &[("Host", host)], b"");
        assert_eq!(status, 403, "{host}: {answer}");
        assert!(
            error_of(&answer).contains(&format!("Host: {host} names no address")),
            "{answer}"
        );
        let (status, answer) = http_with(port, "POST", "/api/simulate", &[("Host", host), json], body.as_bytes());
        assert_eq!(status, 403, "{host}: {answer}");
        let (status, _) = http_with(port, "GET", "/", &[("Host", host)], b"");
        assert_eq!(status, 403, "{host}: the page too");
    }
    // No Host at all, and an absolute URI naming another host.
    let (status, _) = http_with(port, "GET", "/api/problem", &[], b"");
    assert_eq!(status, 403);
    let (status, _) = http_with(
        port,
        "GET",
        "http://attacker.com/api/problem",
        &[("Host", &format!("127.0.0.1:{port}"))],
        b"",
    );
    assert_eq!(status, 403);
    // The names of the server: loopback names, the address served, an allowed name.
    for host in [
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        format!("LocalHost.:{port}"),
        format!("[::1]:{port}"),
        "127.0.0.2".to_string(),
        "explorer.example".to_string(),
    ] {
        let (status, answer) = http_with(port, "POST", "/api/simulate", &[("Host", &host), json], body.as_bytes());
        assert_eq!(status, 200, "{host}: {answer}");
    }
}

#[test]
fn a_post_that_is_not_json_is_refused() {
    let server = Server::start(&[]);
    let port = server.port;
    let host = format!("127.0.0.1:{port}");
    let body = problem_json("seed-sample.toml").to_string();
    // The "simple" requests a page of any site may send without a preflight, and none at all.
    for content_type in [
        Some("text/plain"),
        Some("text/plain;charset=UTF-8"),
        Some("application/x-www-form-urlencoded"),
        Some("multipart/form-data; boundary=x"),
        None,
    ] {
        let mut headers = vec![("Host", host.as_str())];
        headers.extend(content_type.map(|t| ("Content-Type", t)));
        let (status, answer) = http_with(port, "POST", "/api/simulate", &headers, body.as_bytes());
        assert_eq!(status, 415, "{content_type:?}: {answer}");
        assert!(
            error_of(&answer).contains("must be sent as application/json"),
            "{answer}"
        );
    }
    let (status, answer) = http_with(
        port,
        "POST",
        "/api/simulate",
        &[("Host", &host), ("Content-Type", "Application/JSON; charset=utf-8")],
        body.as_bytes(),
    );
    assert_eq!(status, 200, "{answer}");
}

#[test]
fn a_request_from_another_origin_is_refused() {
    let server = Server::start(&[]);
    let port = server.port;
    let host = format!("127.0.0.1:{port}");
    let body = problem_json("seed-sample.toml").to_string();
    let json = ("Content-Type", "application/json");
    for origin in [
        "http://attacker.com".to_string(),
        format!("http://attacker.com:{port}"),
        format!("http://localhost:{port}"),
        format!("http://127.0.0.1:{}", port.wrapping_add(1)),
        "null".to_string(),
        format!("ftp://127.0.0.1:{port}"),
    ] {
        let headers = [("Host", host.as_str()), ("Origin", origin.as_str()), json];
        let (status, answer) = http_with(port, "POST", "/api/simulate", &headers, body.as_bytes());
        assert_eq!(status, 403, "{origin}: {answer}");
        assert!(error_of(&answer).contains("is not this page's own"), "{answer}");
        let (status, _) = http_with(port, "GET", "/api/problem", &headers, b"");
        assert_eq!(status, 403, "{origin}: GET");
    }
    // The page's own origin, as the browser sends it with the page's fetches.
    let origin = format!("http://{host}");
    let headers = [("Host", host.as_str()), ("Origin", origin.as_str()), json];
    let (status, answer) = http_with(port, "POST", "/api/simulate", &headers, body.as_bytes());
    assert_eq!(status, 200, "{answer}");
}

// ---------------------------------------------------------------------------------------------
// Limits: cancellation in CPU seconds, the workers, slow clients, SIGTERM under load.

/// Requests that compute for far longer than a second: a Stribeck sweep (the
/// numerical engine at each point), a LuGre min-damping over an envelope (the
/// advisor's rounds), a long LuGre simulation (one run of the engine).
fn slow_requests() -> Vec<(&'static str, String)> {
    let mut sweep = problem_json("stribeck-unstable.toml");
    sweep["sweep"] = serde_json::json!({
        "system": { "damping": { "from": 0.0, "to": 0.3, "steps": 300 } },
        "friction": { "static_force": { "from": 1.1, "to": 2.0, "steps": 300 } },
    });
    let mut min_damping = problem_json("lugre-1995.toml");
    min_damping["envelope"] = serde_json::json!({
        "system": { "drive_velocity": { "from": 0.01, "to": 0.3 }, "mass": { "from": 0.5, "to": 2.0 } },
        "friction": { "static_force": { "from": 1.2, "to": 2.0 } },
    });
    let mut simulate = problem_json("lugre-1995.toml");
    simulate["simulation"]["duration"] = serde_json::json!(60000.0);
    vec![
        ("/api/sweep", sweep.to_string()),
        ("/api/min-damping", min_damping.to_string()),
        ("/api/simulate", simulate.to_string()),
    ]
}

#[test]
fn a_request_past_its_time_limit_stops_its_computation() {
    let server = Server::start(&["--timeout", "1"]);
    let idle = server.cpu_in(Duration::ZERO, Duration::from_millis(500));
    // And a risk estimate whose every draw integrates a Stribeck design numerically.
    let mut risk = problem_json("risk-slideway.toml");
    risk["friction"] =
        serde_json::json!({ "model": "stribeck", "mu": 0.08, "static_ratio": 1.4, "stribeck_velocity": 0.001 });
    risk["risk"]["tolerance"] = serde_json::json!(0.001);
    for (endpoint, body) in slow_requests().into_iter().chain([("/api/risk", risk.to_string())]) {
        let before = server.cpu();
        let (status, answer) = server.post(endpoint, &body);
        assert_eq!(status, 503, "{endpoint}: {answer}");
        assert!(error_of(&answer).contains("took longer than 1 s"), "{answer}");
        let computed = server.cpu() - before;
        // The computation ran until its limit, and stopped there: within 0.2 s the
        // process is as idle as before it.
        let after = server.cpu_in(Duration::from_millis(200), Duration::from_secs(1));
        eprintln!("{endpoint}: {computed:?} of CPU until the 503, {after:?} in the second after it (idle: {idle:?})");
        assert!(
            computed >= Duration::from_millis(100),
            "{endpoint} computed {computed:?}"
        );
        assert!(
            after <= idle + Duration::from_millis(100),
            "{endpoint}: {after:?} of CPU after the 503"
        );
    }
}

#[test]
fn a_request_beyond_the_workers_is_busy_at_once() {
    let server = Server::start(&["--workers", "1", "--timeout", "2"]);
    let port = server.port;
    let (endpoint, slow) = slow_requests().remove(0);
    let started = Instant::now();
    let slow_request = std::thread::spawn(move || http(port, "POST", endpoint, slow.as_bytes()));
    let fast = problem_json("seed-sample.toml").to_string();
    // Once the slow request holds the worker (the server computes), every other
    // computation is refused at once.
    while server.cpu_in(Duration::ZERO, Duration::from_millis(100)) == Duration::ZERO {
        assert!(!slow_request.is_finished(), "{:?}", slow_request.join());
    }
    let mut busy = 0;
    while !slow_request.is_finished() {
        let (status, answer) = server.post("/api/simulate", &fast);
        if status == 503 {
            assert!(
                error_of(&answer).contains("the server is busy: 1 computations"),
                "{answer}"
            );
            busy += 1;
        } else {
            assert_eq!(status, 200, "{answer}");
            if busy > 0 {
                // The worker is free only once the slow computation's 2 s limit has stopped it;
                // its own reply may still be on its way (a loaded machine delays it).
                assert!(
                    started.elapsed() >= Duration::from_secs(2),
                    "answered after a busy answer {:?} into the slow request's 2 s",
                    started.elapsed()
                );
                break;
            }
        }
        // What needs no worker is answered.
        assert_eq!(server.get("/api/problem").0, 200);
    }
    assert!(busy > 0, "no request was refused while the only worker computed");
    assert_eq!(slow_request.join().unwrap().0, 503);
    // The worker is free again once the cancelled computation has stopped.
    let mut answered = None;
    for _ in 0..100 {
        let (status, answer) = server.post("/api/simulate", &fast);
        if status == 200 {
            answered = Some(answer);
            break;
        }
        assert!(error_of(&answer).contains("busy"), "{answer}");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(answered, Some(cli_json("simulate", "seed-sample.toml", &[])));
}

#[test]
fn sigterm_under_load_stops_the_server_at_once() {
    let server = Server::start(&["--timeout", "600"]);
    let port = server.port;
    let clients: Vec<_> = slow_requests()
        .into_iter()
        .map(|(endpoint, body)| std::thread::spawn(move || http(port, "POST", endpoint, body.as_bytes())))
        .collect();
    // Computing: well over a core's second of CPU in the last second.
    let started = Instant::now();
    while server.cpu_in(Duration::ZERO, Duration::from_millis(300)) < Duration::from_millis(200) {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the slow requests never computed"
        );
    }
    let signalled = Instant::now();
    assert!(server.stop(15).success(), "SIGTERM: exit 0");
    let took = signalled.elapsed();
    eprintln!("SIGTERM with 3 computations running: exited in {took:?}");
    // Each computation would run for minutes; the grace is half a second.
    assert!(took < Duration::from_secs(5), "{took:?}");
    for client in clients {
        let (status, answer) = client.join().unwrap();
        assert_eq!(status, 503, "{answer}");
        assert!(error_of(&answer).contains("the server is stopping"), "{answer}");
    }
}

/// Whether the server closes `stream` (an end of file, an error, or an answer
/// whose status is given) before `patience`, while `feed` is called between reads.
fn closed_by_server(
    stream: &mut TcpStream,
    patience: Duration,
    mut feed: impl FnMut(&mut TcpStream),
) -> Option<String> {
    stream.set_read_timeout(Some(Duration::from_millis(100))).unwrap();
    let started = Instant::now();
    let mut got = Vec::new();
    while started.elapsed() < patience {
        let mut buffer = [0u8; 4096];
        match stream.read(&mut buffer) {
            Ok(0) => return Some(String::from_utf8_lossy(&got).to_string()),
            Ok(n) => got.extend_from_slice(&buffer[..n]),
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => feed(stream),
            Err(_) => return Some(String::from_utf8_lossy(&got).to_string()),
        }
    }
    None
}

#[test]
fn slow_and_silent_connections_are_closed() {
    let server = Server::start(&["--read-timeout", "0.5"]);
    let port = server.port;
    let patience = Duration::from_secs(20);
    let connect = || TcpStream::connect(("127.0.0.1", port)).unwrap();
    // Silent: connected, nothing sent.
    let mut silent = connect();
    assert!(
        closed_by_server(&mut silent, patience, |_| {}).is_some(),
        "a silent connection stayed open"
    );
    // A head sent a byte at a time, for ever.
    let mut slow_head = connect();
    let trickle = b"POST /api/simulate HTTP/1.1\r\nX-Slow: "
        .iter()
        .copied()
        .chain(std::iter::repeat(b'a'));
    let mut trickle = trickle.into_iter();
    let closed = closed_by_server(&mut slow_head, patience, |s| {
        let _ = s.write_all(&[trickle.next().unwrap()]);
    });
    assert!(closed.is_some(), "a head that never ends stayed open");
    // A body that stops: 408.
    let mut slow_body = connect();
    let head = format!(
        "POST /api/simulate HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{{\"system\""
    );
    slow_body.write_all(head.as_bytes()).unwrap();
    let answer = closed_by_server(&mut slow_body, patience, |_| {}).expect("a body that stops stayed open");
    assert!(answer.starts_with("HTTP/1.1 408"), "{answer}");
    assert!(answer.contains("did not arrive within 0.5 s"), "{answer}");
    // Idle after an answer (keep-alive).
    let mut idle = connect();
    let request = format!("GET /api/schema HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n");
    idle.write_all(request.as_bytes()).unwrap();
    let answer = closed_by_server(&mut idle, patience, |_| {}).expect("an idle connection stayed open");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    // A large answer never read: the server stops writing it and closes.
    let mut body = problem_json("seed-sample.toml");
    body["sweep"] = serde_json::json!({
        "system.damping_ratio": { "from": 0.0, "to": 0.5, "steps": 100 },
        "friction": { "static_ratio": { "from": 1.1, "to": 2.0, "steps": 1000 } },
    });
    let body = body.to_string();
    let mut unread = connect();
    let head = format!(
        "POST /api/sweep HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        body.len()
    );
    unread.write_all(head.as_bytes()).unwrap();
    unread.write_all(body.as_bytes()).unwrap();
    // Computed (the server idle again), then four times the limit without reading.
    while server.cpu_in(Duration::ZERO, Duration::from_millis(200)) > Duration::ZERO {}
    std::thread::sleep(Duration::from_secs(2));
    let mut answer = Vec::new();
    unread.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let _ = unread.read_to_end(&mut answer);
    let text = String::from_utf8_lossy(&answer);
    let (head, rows) = text.split_once("\r\n\r\n").expect("the answer's head");
    let length: usize = head
        .lines()
        .find_map(|l| {
            l.to_ascii_lowercase()
                .strip_prefix("content-length:")
                .map(|v| v.trim().parse().unwrap())
        })
        .unwrap();
    assert!(
        rows.len() < length,
        "the whole answer of {length} bytes was sent to a client that did not read"
    );
    // The server answers as before.
    assert_eq!(server.get("/api/problem").0, 200);
}

// ---------------------------------------------------------------------------------------------
// Messages speak of the JSON that was sent.

#[test]
fn messages_name_the_json_keys_and_numbers_that_were_sent() {
    let server = Server::start(&[]);
    let refused = |body: &Value| {
        let (status, answer) = server.post("/api/simulate", &body.to_string());
        assert_eq!(status, 400, "{answer}");
        let message = error_of(&answer);
        assert!(!message.contains("TOML") && !message.contains("line"), "{message}");
        message
    };
    // A value of the wrong kind: its path, not a line of the TOML the server made.
    let mut body = problem_json("seed-sample.toml");
    body["system"]["mass"] = serde_json::json!("heavy");
    let message = refused(&body);
    assert!(
        message.contains("system.mass: invalid type: string \"heavy\""),
        "{message}"
    );
    // An unknown key inside a section.
    let mut body = problem_json("seed-sample.toml");
    body["system"]["mas"] = serde_json::json!(1.0);
    assert!(refused(&body).contains("system.mas: unknown field `mas`"));
    // A number that no 64-bit float holds, as written (not "system.mass = 0").
    let text = problem_json("seed-sample.toml")
        .to_string()
        .replacen("\"mass\":1.0", "\"mass\":1e-400", 1);
    assert!(text.contains("1e-400"), "{text}");
    let (status, answer) = server.post("/api/simulate", &text);
    assert_eq!(status, 400, "{answer}");
    assert!(
        error_of(&answer).starts_with("system.mass = 1e-400: must be"),
        "{answer}"
    );
    // The entries of design.vary are numbered from 1, as the command line numbers them.
    let mut body = problem_json("design-slideway.toml");
    body["design"]["vary"][0]["min"] = Value::Null;
    let (status, answer) = server.post("/api/design", &body.to_string());
    assert_eq!(status, 400, "{answer}");
    assert!(error_of(&answer).starts_with("design.vary[1].min = null"), "{answer}");
    body["design"]["vary"][0]["min"] = serde_json::json!("low");
    let (status, answer) = server.post("/api/design", &body.to_string());
    assert_eq!(status, 400, "{answer}");
    assert!(
        error_of(&answer).contains("design.vary[1].min: invalid type"),
        "{answer}"
    );
    // One lower bound for the output step of a series: the step it names is answered.
    let mut body = problem_json("seed-sample.toml");
    body["series"] = Value::Bool(true);
    body["simulation"] = serde_json::json!({ "duration": 100.0, "output_step": 1e-9 });
    let message = refused(&body);
    let bound = message
        .split("a step ≥ ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .unwrap_or_else(|| panic!("{message}"));
    body["simulation"]["output_step"] = serde_json::json!(bound.parse::<f64>().unwrap());
    let (status, answer) = server.post("/api/simulate", &body.to_string());
    assert_eq!(status, 200, "{bound}: {answer}");
}

/// The drill string (a rotary file) as the page holds it, and its linear twin: the same
/// problem with the linear keys, renamed here by hand.
fn drill_string_and_its_linear_twin(server: &Server) -> (Value, Value) {
    let (status, problem) = server.get("/api/problem");
    assert_eq!(status, 200, "{problem}");
    let rotary: Value = serde_json::from_str(&problem).unwrap();
    let mut linear = rotary.clone();
    let rename = |section: &mut Value, from: &str, to: &str| {
        let object = section.as_object_mut().unwrap();
        let value = object.remove(from).unwrap_or_else(|| panic!("{from} in {object:?}"));
        object.insert(to.to_string(), value);
    };
    let system = &mut linear["system"];
    system.as_object_mut().unwrap().remove("units");
    rename(system, "inertia", "mass");
    rename(system, "drive_speed", "drive_velocity");
    let friction = &mut linear["friction"];
    rename(friction, "kinetic_torque", "kinetic_force");
    rename(friction, "static_torque", "static_force");
    rename(friction, "stribeck_speed", "stribeck_velocity");
    (rotary, linear)
}

#[test]
fn a_rotary_problem_is_answered_in_its_units() {
    let server = Server::start(&[common::problem("drill-string.toml").to_str().unwrap()]);
    let (rotary, linear) = drill_string_and_its_linear_twin(&server);
    // The starting problem is the file's, its set-point in rad/s (the key the page's slider edits).
    let mut file = problem_json("drill-string.toml");
    let rpm = file["system"]
        .as_object_mut()
        .unwrap()
        .remove("drive_speed_rpm")
        .unwrap();
    assert_eq!(rpm, serde_json::json!(40));
    file["system"]["drive_speed"] = serde_json::json!(40.0 * std::f64::consts::TAU / 60.0);
    assert_eq!(rotary, file);
    // The same numbers as the linear twin: the metrics, every sample, the least damping.
    for (endpoint, extra) in [("/api/simulate", Some("series")), ("/api/min-damping", None)] {
        let answer = |problem: &Value| {
            let mut body = problem.clone();
            if let Some(flag) = extra {
                body[flag] = Value::Bool(true);
            }
            let (status, answer) = server.post(endpoint, &body.to_string());
            assert_eq!(status, 200, "{endpoint}: {answer}");
            serde_json::from_str::<Value>(&answer).unwrap()
        };
        let (mut turned, straight) = (answer(&rotary), answer(&linear));
        if endpoint == "/api/min-damping" {
            assert_eq!(turned.as_object_mut().unwrap().remove("units"), Some("rotary".into()));
        }
        assert_eq!(turned, straight, "{endpoint}");
    }
    // How the page names the problem's quantities and units.
    let (status, names) = server.get("/api/units");
    assert_eq!(status, 200, "{names}");
    let names: Value = serde_json::from_str(&names).unwrap();
    for (linear_path, rotary_path) in [
        ("system.mass", "system.inertia"),
        ("system.drive_velocity", "system.drive_speed"),
        ("friction.kinetic_force", "friction.kinetic_torque"),
        ("drive.kp", "drive.kp"),
    ] {
        assert_eq!(names["rotary"]["paths"][linear_path], rotary_path);
        assert_eq!(names["linear"]["paths"][linear_path], linear_path);
    }
    assert!(
        names["rotary"]["paths"].get("friction.mu").is_none(),
        "no coefficient in rotary units"
    );
    for (linear_unit, rotary_unit) in [
        ("kg", "kg·m²"),
        ("N/m", "N·m/rad"),
        ("N·s/m", "N·m·s/rad"),
        ("m/s", "rad/s"),
        ("N", "N·m"),
        ("m", "rad"),
        ("s", "s"),
    ] {
        assert_eq!(names["rotary"]["units"][linear_unit], rotary_unit);
        assert_eq!(names["linear"]["units"][linear_unit], linear_unit);
    }
}

#[test]
fn a_rotary_problem_is_refused_in_its_units() {
    let server = Server::start(&[common::problem("drill-string.toml").to_str().unwrap()]);
    let (rotary, linear) = drill_string_and_its_linear_twin(&server);
    let refused = |endpoint: &str, body: &Value| {
        let (status, answer) = server.post(endpoint, &body.to_string());
        assert_eq!(status, 400, "{endpoint}: {answer}");
        error_of(&answer)
    };
    // A bad inertia, by the key and unit the file and the page give it, as the command line says.
    let cli = common::stickslip()
        .arg("simulate")
        .arg(common::problem("drill-string.toml"))
        .args(["--set", "system.inertia=-1"])
        .assert()
        .code(2);
    let stderr = String::from_utf8(cli.get_output().stderr.clone()).unwrap();
    let cli_message = stderr
        .trim()
        .strip_prefix("error: --set system.inertia=-1: ")
        .unwrap_or_else(|| panic!("{stderr}"));
    let mut body = rotary.clone();
    body["system"]["inertia"] = serde_json::json!(-1.0);
    for endpoint in [
        "/api/simulate",
        "/api/min-damping",
        "/api/problem-file",
        "/api/safe-region",
    ] {
        let message = refused(endpoint, &body);
        assert_eq!(message, cli_message, "{endpoint}");
        assert!(
            message.starts_with("system.inertia = -1") && message.contains("(kg·m²)") && !message.contains("mass"),
            "{endpoint}: {message}"
        );
    }
    // Its linear twin is named as before.
    let mut body = linear.clone();
    body["system"]["mass"] = serde_json::json!(-1.0);
    assert!(refused("/api/simulate", &body).starts_with("system.mass = -1: must be a finite number > 0 (kg)"));
    // A friction torque, and a value of the wrong kind at its rotary path.
    let mut body = rotary.clone();
    body["friction"]["static_torque"] = serde_json::json!(100.0);
    let message = refused("/api/simulate", &body);
    assert!(
        message.starts_with("friction.static_torque = 100")
            && message.contains("friction torque")
            && message.contains("(N·m)"),
        "{message}"
    );
    let mut body = rotary.clone();
    body["system"]["inertia"] = serde_json::json!("heavy");
    let message = refused("/api/simulate", &body);
    assert!(
        message.contains("system.inertia: invalid type: string \"heavy\""),
        "{message}"
    );
    // A key of the other units, with its counterpart.
    let mut body = rotary.clone();
    body["system"]["mass"] = serde_json::json!(1.0);
    let message = refused("/api/simulate", &body);
    assert!(
        message.contains("its rotary counterpart is system.inertia"),
        "{message}"
    );
}
