//! Running the command-line tool and checking what it did, on std alone: a
//! `Command` whose `assert()` gives the exit code and both streams to check,
//! and the few text expectations the tests use (exact text, `contains`,
//! `starts_with`, `.not()`, `.and()`). It stands in for assert_cmd and
//! predicates, whose regex engines would double the test build's own crates.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

/// The path of one of this package's binaries.
pub fn cargo_bin(name: &str) -> PathBuf {
    assert_eq!(name, "stickslip", "the package has one binary");
    PathBuf::from(env!("CARGO_BIN_EXE_stickslip"))
}

/// A command to run, with an optional time limit.
pub struct Command {
    inner: std::process::Command,
    timeout: Option<Duration>,
}

impl Command {
    /// The package's binary `name`.
    pub fn cargo_bin(name: &str) -> Result<Command, String> {
        Ok(Command::new(cargo_bin(name)))
    }

    /// Any program.
    pub fn new(program: impl AsRef<OsStr>) -> Command {
        Command {
            inner: std::process::Command::new(program),
            timeout: None,
        }
    }

    pub fn arg(&mut self, arg: impl AsRef<OsStr>) -> &mut Self {
        self.inner.arg(arg);
        self
    }

    pub fn args<I: IntoIterator<Item = S>, S: AsRef<OsStr>>(&mut self, args: I) -> &mut Self {
        self.inner.args(args);
        self
    }

    pub fn env(&mut self, key: impl AsRef<OsStr>, value: impl AsRef<OsStr>) -> &mut Self {
        self.inner.env(key, value);
        self
    }

    pub fn envs<I: IntoIterator<Item = (K, V)>, K: AsRef<OsStr>, V: AsRef<OsStr>>(&mut self, vars: I) -> &mut Self {
        self.inner.envs(vars);
        self
    }

    pub fn env_remove(&mut self, key: impl AsRef<OsStr>) -> &mut Self {
        self.inner.env_remove(key);
        self
    }

    pub fn current_dir(&mut self, dir: impl AsRef<Path>) -> &mut Self {
        self.inner.current_dir(dir);
        self
    }

    /// Kill the run if it lasts longer than `limit` (the test then fails).
    pub fn timeout(&mut self, limit: Duration) -> &mut Self {
        self.timeout = Some(limit);
        self
    }

    /// Run it to the end, stdin closed, both streams captured.
    pub fn output(&mut self) -> std::io::Result<Output> {
        self.inner
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        let Some(limit) = self.timeout else {
            return self.inner.output();
        };
        let mut child = self.inner.spawn()?;
        // Read both pipes beside the wait, so that a chatty child cannot block on a full pipe.
        let read = |pipe: Option<Box<dyn std::io::Read + Send>>| {
            std::thread::spawn(move || {
                let mut bytes = Vec::new();
                if let Some(mut pipe) = pipe {
                    std::io::Read::read_to_end(&mut pipe, &mut bytes).ok();
                }
                bytes
            })
        };
        let stdout = read(child.stdout.take().map(|p| Box::new(p) as _));
        let stderr = read(child.stderr.take().map(|p| Box::new(p) as _));
        let start = Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait()? {
                break status;
            }
            if start.elapsed() > limit {
                child.kill().ok();
                child.wait().ok();
                panic!("{:?} ran longer than {limit:?}", self.inner);
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        Ok(Output {
            status,
            stdout: stdout.join().unwrap(),
            stderr: stderr.join().unwrap(),
        })
    }

    /// Run it and check what it did.
    pub fn assert(&mut self) -> Assert {
        let output = self.output().unwrap_or_else(|e| panic!("{:?}: {e}", self.inner));
        Assert {
            command: format!("{:?}", self.inner),
            output,
        }
    }
}

/// A finished run.
pub struct Assert {
    command: String,
    output: Output,
}

impl Assert {
    fn fail(&self, what: &str) -> ! {
        panic!(
            "{}: {what}\n--- exit: {:?}\n--- stdout\n{}\n--- stderr\n{}",
            self.command,
            self.output.status.code(),
            String::from_utf8_lossy(&self.output.stdout),
            String::from_utf8_lossy(&self.output.stderr)
        )
    }

    /// Exit code 0.
    pub fn success(self) -> Self {
        if !self.output.status.success() {
            self.fail("expected success");
        }
        self
    }

    /// A non-zero exit code.
    pub fn failure(self) -> Self {
        if self.output.status.success() {
            self.fail("expected failure");
        }
        self
    }

    /// This exit code.
    pub fn code(self, code: i32) -> Self {
        if self.output.status.code() != Some(code) {
            self.fail(&format!("expected exit code {code}"));
        }
        self
    }

    /// Standard output meets `expected`.
    pub fn stdout(self, expected: impl Into<Expect>) -> Self {
        let expected = expected.into();
        if !expected.holds(&String::from_utf8_lossy(&self.output.stdout)) {
            self.fail(&format!("stdout is not {expected:?}"));
        }
        self
    }

    /// Standard error meets `expected`.
    pub fn stderr(self, expected: impl Into<Expect>) -> Self {
        let expected = expected.into();
        if !expected.holds(&String::from_utf8_lossy(&self.output.stderr)) {
            self.fail(&format!("stderr is not {expected:?}"));
        }
        self
    }

    /// The run's exit status and streams.
    pub fn get_output(&self) -> &Output {
        &self.output
    }
}

/// What a stream's text must be.
#[derive(Debug, Clone)]
pub enum Expect {
    Exactly(String),
    Contains(String),
    StartsWith(String),
    Not(Box<Expect>),
    And(Box<Expect>, Box<Expect>),
}

impl Expect {
    fn holds(&self, text: &str) -> bool {
        match self {
            Expect::Exactly(s) => text == s,
            Expect::Contains(s) => text.contains(s.as_str()),
            Expect::StartsWith(s) => text.starts_with(s.as_str()),
            Expect::Not(e) => !e.holds(text),
            Expect::And(a, b) => a.holds(text) && b.holds(text),
        }
    }

    /// The opposite.
    #[allow(clippy::should_implement_trait)]
    pub fn not(self) -> Expect {
        Expect::Not(Box::new(self))
    }

    /// Both.
    pub fn and(self, other: Expect) -> Expect {
        Expect::And(Box::new(self), Box::new(other))
    }
}

impl From<&str> for Expect {
    fn from(s: &str) -> Expect {
        Expect::Exactly(s.to_string())
    }
}

impl From<String> for Expect {
    fn from(s: String) -> Expect {
        Expect::Exactly(s)
    }
}

impl From<&String> for Expect {
    fn from(s: &String) -> Expect {
        Expect::Exactly(s.clone())
    }
}

/// The text contains `part`.
pub fn contains(part: impl Into<String>) -> Expect {
    Expect::Contains(part.into())
}

/// The text starts with `start`.
pub fn starts_with(start: impl Into<String>) -> Expect {
    Expect::StartsWith(start.into())
}

#[test]
fn expectations_hold_and_fail_as_written() {
    assert!(contains("ab").and(starts_with("x")).holds("xab"));
    assert!(!contains("ab").not().holds("xab"));
    assert!(Expect::from("a\n").holds("a\n") && !Expect::from("a").holds("a\n"));
    let run = Command::new("sh")
        .args(["-c", "echo out; echo err >&2; exit 3"])
        .assert();
    run.code(3).stdout("out\n").stderr(contains("err"));
}

#[test]
#[should_panic(expected = "ran longer than")]
fn a_run_past_its_time_limit_is_killed_and_fails() {
    Command::new("sleep")
        .arg("5")
        .timeout(Duration::from_millis(100))
        .output()
        .unwrap();
}
