//! Every command of README.md and of the user guide (`docs/*.md`) runs as written, and
//! every output shown beside one is what the tool prints.
//!
//! The rules, by which a page's ```` ```sh ```` blocks are run:
//! - Only ```` ```sh ```` blocks run. ```` ```text ````, ```` ```toml ````, ```` ```python ````,
//!   ```` ```console ```` and ```` ```bash ```` (a script's listing, such as a Slurm job file) do not.
//! - Each line is one command; a line ending in `\` goes on with the next. Blank lines
//!   and lines starting with `#` are skipped.
//! - Each page runs in a fresh temporary directory holding a copy of `problems/`, so
//!   every relative path means what it means in a clone; its blocks run in order in that
//!   directory, as in a reader's shell, and `cd DIR` moves the later commands of the page.
//!   `HOME` is that directory too, so `~/…` stays inside it.
//! - A command runs in `sh -c`, with the built binary (`common::cargo_bin`) first on
//!   `PATH`, so a bare `stickslip` is the binary under test, and `cargo run --release --`
//!   is replaced by `stickslip`. The job-array variables are removed as `common::stickslip`
//!   removes them.
//! - Skipped: the other `cargo` commands (the build, the tests, `cargo install`: this test
//!   runs inside them) and the Python package's lines (`pip`, `python`, `python3`,
//!   `.venv/…`), which `python/tests` covers.
//! - A command must exit 0, or the code a trailing comment `# exit N` names (a documented
//!   error).
//! - `stickslip serve` starts in the background, on a free port that replaces the port it
//!   names (`--port N`, default 8765) in every later command of the page; the test waits
//!   for its `listening on` line and stops it at the end of the page.
//! - A ```` ```text ```` block that follows a ```` ```sh ```` block of one command, with only
//!   blank lines between, is that command's stdout byte for byte (its stderr for a command
//!   marked `# exit N`).
//!
//! On a failure the message names the page, the line and the command, with both streams.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::Duration;

use crate::common;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The longest a documented command may take: the pages' examples are quick.
const COMMAND_LIMIT: Duration = Duration::from_secs(60);

/// What `common::stickslip` removes, so that no test runs inside a job array.
const JOB_ARRAY_VARIABLES: [&str; 4] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_COUNT",
    "JOB_COMPLETION_INDEX",
];

/// The port `stickslip serve` listens on unless `--port` says otherwise.
const DEFAULT_PORT: &str = "8765";

/// One test per page, so the pages run side by side.
macro_rules! pages {
    ($($test:ident => $page:literal),* $(,)?) => {
        const PAGES: &[&str] = &[$($page),*];
        $(
            #[test]
            fn $test() {
                run_page($page);
            }
        )*
    };
}

pages! {
    readme_commands_run => "README.md",
    guide_index_commands_run => "docs/README.md",
    guide_simulate_commands_run => "docs/simulate.md",
    guide_drive_trains_commands_run => "docs/drive-trains.md",
    guide_compare_commands_run => "docs/compare.md",
    guide_sweep_commands_run => "docs/sweep.md",
    guide_design_commands_run => "docs/design.md",
    guide_safe_region_commands_run => "docs/safe-region.md",
    guide_report_commands_run => "docs/report.md",
    guide_identify_commands_run => "docs/identify.md",
    guide_risk_commands_run => "docs/risk.md",
    guide_serve_commands_run => "docs/serve.md",
    guide_python_commands_run => "docs/python.md",
    guide_problem_files_commands_run => "docs/problem-files.md",
    guide_command_line_commands_run => "docs/command-line.md",
    guide_metrics_commands_run => "docs/metrics.md",
    guide_library_commands_run => "docs/library.md",
}

#[test]
fn every_page_of_the_guide_is_run() {
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(Path::new(ROOT).join("docs")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".md") && !PAGES.contains(&format!("docs/{name}").as_str()) {
            missing.push(name);
        }
    }
    assert!(missing.is_empty(), "pages of docs/ not in `pages!`: {missing:?}");
}

/// README's opening promise: its first command, and that command's output as printed
/// there (the first text block, after the second command and a paragraph).
#[test]
fn the_readme_opens_with_the_least_damping_and_its_real_output() {
    let blocks = blocks(&read("README.md"));
    let first = blocks.iter().find(|b| b.language == "sh").expect("a shell block");
    assert_eq!(
        first.lines.first().map(|(_, line)| line.as_str()),
        Some("cargo run --release -- min-damping problems/min-damping.toml")
    );
    let shown = blocks.iter().find(|b| b.language == "text").expect("the output block");
    let out = common::stickslip()
        .arg("min-damping")
        .arg(common::problem("min-damping.toml"))
        .assert()
        .success();
    assert_eq!(String::from_utf8_lossy(&out.get_output().stdout), shown.text());
}

/// A fenced block of a page: its language and its lines with their line numbers.
struct Block {
    language: String,
    lines: Vec<(usize, String)>,
    /// Only blank lines between it and the block before it.
    follows_directly: bool,
}

impl Block {
    fn text(&self) -> String {
        self.lines.iter().map(|(_, line)| format!("{line}\n")).collect()
    }
}

fn read(page: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join(page)).unwrap_or_else(|e| panic!("{page}: {e}"))
}

fn blocks(markdown: &str) -> Vec<Block> {
    let mut blocks = Vec::new();
    let mut open: Option<Block> = None;
    let mut only_blank_since_last = false;
    for (index, line) in markdown.lines().enumerate() {
        match (&mut open, line.strip_prefix("```")) {
            (None, Some(language)) => {
                open = Some(Block {
                    language: language.trim().to_string(),
                    lines: Vec::new(),
                    follows_directly: only_blank_since_last,
                })
            }
            (Some(_), Some("")) => {
                blocks.push(open.take().unwrap());
                only_blank_since_last = true;
            }
            (Some(block), _) => block.lines.push((index + 1, line.to_string())),
            (None, None) => only_blank_since_last &= line.trim().is_empty(),
        }
    }
    assert!(open.is_none(), "a block is not closed");
    blocks
}

/// One command of a shell block: the line it starts on and its text, continuations joined.
fn commands(block: &Block) -> Vec<(usize, String)> {
    let mut commands: Vec<(usize, String)> = Vec::new();
    let mut continued = false;
    for (number, line) in &block.lines {
        if continued {
            let last = commands.last_mut().unwrap();
            last.1.push('\n');
            last.1.push_str(line);
        } else if !line.trim().is_empty() && !line.trim_start().starts_with('#') {
            commands.push((*number, line.to_string()));
        }
        continued = line.ends_with('\\');
    }
    commands
}

/// The exit code a command is documented to give: `# exit N` at its end, else 0.
fn expected_exit(command: &str) -> i32 {
    match command.rfind("# exit ") {
        Some(at) => {
            let code = &command[at + "# exit ".len()..];
            let digits: String = code.chars().take_while(char::is_ascii_digit).collect();
            digits
                .parse()
                .unwrap_or_else(|_| panic!("`# exit` without a number: {command}"))
        }
        None => 0,
    }
}

/// A command this test leaves to the build or to the Python package's tests.
fn is_skipped(command: &str) -> bool {
    let first = command.split_whitespace().next().unwrap_or("");
    (first == "cargo" && !command.starts_with("cargo run --release -- "))
        || ["pip", "pip3", "python", "python3"].contains(&first)
        || first.starts_with(".venv/")
}

/// A page's run: its directory and the servers it started.
struct Session {
    page: &'static str,
    _dir: common::TempDir,
    cwd: PathBuf,
    home: PathBuf,
    servers: Vec<Child>,
    /// The port the page names and the free one it stands for.
    port: Option<(String, String)>,
}

impl Drop for Session {
    fn drop(&mut self) {
        for server in &mut self.servers {
            let _ = std::process::Command::new("kill").arg(server.id().to_string()).status();
            let _ = server.wait();
        }
    }
}

fn run_page(page: &'static str) {
    let dir = common::tempdir().unwrap();
    copy_dir(&Path::new(ROOT).join("problems"), &dir.path().join("problems"));
    let mut session = Session {
        page,
        cwd: dir.path().to_path_buf(),
        home: dir.path().to_path_buf(),
        _dir: dir,
        servers: Vec::new(),
        port: None,
    };
    let blocks = blocks(&read(page));
    for (index, block) in blocks.iter().enumerate() {
        if block.language != "sh" {
            continue;
        }
        let commands = commands(block);
        let shown = blocks
            .get(index + 1)
            .filter(|next| next.language == "text" && next.follows_directly && commands.len() == 1);
        for (line, command) in &commands {
            let printed = session.run(*line, command);
            if let Some(shown) = shown {
                assert_eq!(
                    printed,
                    shown.text(),
                    "{page}:{line}: `{command}` printed\n{printed}\nwhere the page shows\n{}",
                    shown.text()
                );
            }
        }
    }
}

impl Session {
    /// Runs one command as the rules say; returns what it printed (stderr for an expected failure).
    fn run(&mut self, line: usize, command: &str) -> String {
        let page = self.page;
        if is_skipped(command) {
            return String::new();
        }
        let mut command = command.replacen("cargo run --release -- ", "stickslip ", 1);
        if let Some((named, free)) = &self.port {
            command = command.replace(&format!(":{named}"), &format!(":{free}"));
        }
        if let Some(dir) = command.strip_prefix("cd ") {
            self.cwd = self.cwd.join(dir.trim());
            assert!(self.cwd.is_dir(), "{page}:{line}: `{command}`: no such directory");
            return String::new();
        }
        if command.starts_with("stickslip serve") {
            self.serve(line, &command);
            return String::new();
        }
        let expected = expected_exit(&command);
        let mut shell = common::Command::new("sh");
        shell
            .arg("-c")
            .arg(&command)
            .current_dir(&self.cwd)
            .env("PATH", self.path_with_the_binary())
            .env("HOME", &self.home)
            .timeout(COMMAND_LIMIT);
        for name in JOB_ARRAY_VARIABLES {
            shell.env_remove(name);
        }
        let out = shell
            .output()
            .unwrap_or_else(|e| panic!("{page}:{line}: `{command}`: {e}"));
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(
            out.status.code(),
            Some(expected),
            "{page}:{line}: `{command}` exited with {:?}, the page expects {expected}\n--- stdout\n{stdout}\n--- stderr\n{stderr}",
            out.status.code()
        );
        if expected == 0 {
            stdout
        } else {
            stderr
        }
    }

    /// Starts a server in the background on a free port and waits until it listens.
    fn serve(&mut self, line: usize, command: &str) {
        let page = self.page;
        let free = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port()
            .to_string();
        let without_comment = command.split(" #").next().unwrap();
        let mut args: Vec<String> = without_comment.split_whitespace().skip(1).map(str::to_string).collect();
        let named = match args.iter().position(|a| a == "--port") {
            Some(at) => std::mem::replace(&mut args[at + 1], free.clone()),
            None => {
                args.extend(["--port".to_string(), free.clone()]);
                DEFAULT_PORT.to_string()
            }
        };
        let mut server = std::process::Command::new(common::cargo_bin("stickslip"));
        for name in JOB_ARRAY_VARIABLES {
            server.env_remove(name);
        }
        let mut server = server
            .args(&args)
            .current_dir(&self.cwd)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{page}:{line}: `{command}`: {e}"));
        let mut stderr = BufReader::new(server.stderr.take().unwrap());
        self.servers.push(server);
        let mut printed = String::new();
        while !printed.lines().any(|l| l.starts_with("listening on ")) {
            assert!(
                stderr.read_line(&mut printed).unwrap() > 0,
                "{page}:{line}: `{command}` ended before it listened:\n{printed}"
            );
        }
        // Keep reading, so that the server's later notes never meet a closed pipe.
        std::thread::spawn(move || std::io::copy(&mut stderr, &mut std::io::sink()));
        self.port = Some((named, free));
    }

    fn path_with_the_binary(&self) -> std::ffi::OsString {
        let binary = common::cargo_bin("stickslip");
        let mut dirs = vec![binary.parent().unwrap().to_path_buf()];
        dirs.extend(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()));
        std::env::join_paths(dirs).unwrap()
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}
