//! The parts of a sharded sweep and how they are joined again.
//!
//! `sweep --shard K/N` evaluates the `K`-th of `N` contiguous runs of a
//! grid's points ([`Shard::range`]) and writes, beside its rows file, a
//! [`ShardManifest`]: which part it is, of how many points, in which format,
//! a hash of the effective problem and a checksum of the rows. Joining the
//! parts checks each manifest ([`ShardManifest::check`]), that the parts are
//! one sweep and each part is there once ([`order_parts`]), and every line of
//! every rows file ([`Join`], [`PartRows`]): whole lines, one header, the
//! row count and the checksum of the manifest. These are decisions only: the
//! caller reads and writes the files.
//!
//! The hash is the 64-bit FNV-1a (offset basis `0xcbf29ce484222325`, prime
//! `0x100000001b3`): fast and stable across platforms, it catches damage
//! and mix-ups, not forgery.

use std::ops::Range;
use std::path::Path;

use crate::error::{Error, InputError, Place};
use crate::problem::spec::ProblemSpec;

/// The offset basis of the 64-bit FNV-1a hash.
pub const FNV1A_START: u64 = 0xcbf2_9ce4_8422_2325;

/// The 64-bit FNV-1a hash of `bytes`, continued from `hash` (start with
/// [`FNV1A_START`]). Not cryptographic: it catches damage, not forgery.
pub fn fnv1a(hash: u64, bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(hash, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

/// A writer that passes the bytes on to `inner` and keeps their FNV-1a hash
/// (a shard's checksum), so that the rows are hashed as they are written.
pub struct Checksummed<W> {
    inner: W,
    hash: u64,
}

impl<W: std::io::Write> Checksummed<W> {
    /// Hash what is written to `inner` from now on.
    pub fn new(inner: W) -> Checksummed<W> {
        Checksummed {
            inner,
            hash: FNV1A_START,
        }
    }

    /// The FNV-1a hash of the bytes written so far.
    pub fn hash(&self) -> u64 {
        self.hash
    }
}

impl<W: std::io::Write> std::io::Write for Checksummed<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hash = fnv1a(self.hash, &buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// A 64-bit FNV-1a hash as the 16 lower-case hex digits of a manifest.
pub fn hex_hash(hash: u64) -> String {
    format!("{hash:016x}")
}

/// The FNV-1a hash of `bytes` in the 16 hex digits of a manifest.
pub fn hex_fnv1a(bytes: &[u8]) -> String {
    hex_hash(fnv1a(FNV1A_START, bytes))
}

/// The `K`-th of `N` deterministic, contiguous parts of a sweep (K from 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which part, `K`, from 1 to [`count`](Shard::count).
    pub index: u64,
    /// How many parts, `N` (≥ 1).
    pub count: u64,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let parse = || {
            let (k, n) = s.split_once('/')?;
            Some((k.trim().parse::<u64>().ok()?, n.trim().parse::<u64>().ok()?))
        };
        match parse() {
            Some((index, count)) if index >= 1 && index <= count => Ok(Shard { index, count }),
            _ => Err(format!("`{s}` is not K/N with 1 ≤ K ≤ N (e.g. 2/8)")),
        }
    }
}

impl Shard {
    /// The point indices of this part of a sweep of `total` points.
    pub fn range(self, total: u64) -> Range<u64> {
        let at = |k: u64| (u128::from(total) * u128::from(k) / u128::from(self.count)) as u64;
        at(self.index - 1)..at(self.index)
    }

    /// The shard picked by a job array: Slurm's `SLURM_ARRAY_TASK_ID` (less
    /// `SLURM_ARRAY_TASK_MIN`, default 0) of `SLURM_ARRAY_TASK_COUNT` or
    /// `shards`, or a Kubernetes indexed job's `JOB_COMPLETION_INDEX` (from 0)
    /// of `shards`; both set, they must pick the same shard. `None` outside a
    /// job array. `var` reads an environment variable.
    pub fn from_environment(
        shards: Option<u64>,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<Option<Shard>, InputError> {
        if shards == Some(0) {
            return Err(InputError::option("--shards", 0, "a whole number ≥ 1"));
        }
        let read = |name: &str| -> Result<Option<u64>, InputError> {
            var(name)
                .map(|v| {
                    v.trim()
                        .parse::<u64>()
                        .map_err(|_| InputError::at(Place::Environment, name, &v, "a whole number ≥ 0"))
                })
                .transpose()
        };
        // Each variable set: its name, value, how it counts, and the 0-based position it gives.
        let slurm = match read("SLURM_ARRAY_TASK_ID")? {
            Some(id) => {
                let min = read("SLURM_ARRAY_TASK_MIN")?;
                let first = min.unwrap_or(0);
                let position = id.checked_sub(first).ok_or_else(|| {
                    InputError::at(
                        Place::Environment,
                        "SLURM_ARRAY_TASK_ID",
                        id,
                        format!("a task id ≥ SLURM_ARRAY_TASK_MIN = {first}"),
                    )
                })?;
                let base = match min {
                    Some(min) => format!("counted from SLURM_ARRAY_TASK_MIN = {min}"),
                    None => "0-based, as SLURM_ARRAY_TASK_MIN is not set".to_string(),
                };
                Some(("SLURM_ARRAY_TASK_ID", id, base, first, position))
            }
            None => None,
        };
        let kubernetes =
            read("JOB_COMPLETION_INDEX")?.map(|index| ("JOB_COMPLETION_INDEX", index, "0-based".to_string(), 0, index));
        let (name, value, base, first, position) = match (slurm, kubernetes) {
            (Some(s), Some(k)) if s.4 != k.4 => {
                return Err(InputError::at(
                    Place::Environment,
                    format!("{}, {}", s.0, k.0),
                    format!("{}, {} (shard {}, shard {})", s.1, k.1, s.4 + 1, k.4 + 1),
                    "the same shard from both (or only one of them set)",
                ))
            }
            (Some(s), _) => s,
            (None, Some(k)) => k,
            (None, None) => return Ok(None),
        };
        // Only Slurm tells the count; --shards wins over it.
        let slurm_count = if name == "SLURM_ARRAY_TASK_ID" {
            read("SLURM_ARRAY_TASK_COUNT")?
        } else {
            None
        };
        let (count, counted_by) = match (shards, slurm_count) {
            (Some(n), _) => (n, "--shards"),
            (None, Some(0)) => {
                return Err(InputError::at(
                    Place::Environment,
                    "SLURM_ARRAY_TASK_COUNT",
                    0,
                    "a whole number ≥ 1",
                ))
            }
            (None, Some(n)) => (n, "SLURM_ARRAY_TASK_COUNT"),
            (None, None) => {
                return Err(InputError::option(
                    "--shards",
                    "missing",
                    "the number of shards of the job array (--shards N)",
                ))
            }
        };
        if position >= count {
            return Err(InputError::at(
                Place::Environment,
                name,
                format!("{value} ({base}), which gives shard {}", position + 1),
                format!(
                    "a value from {first} to {} (shards 1 to {count}, as {counted_by} = {count})",
                    first + (count - 1)
                ),
            ));
        }
        Ok(Some(Shard {
            index: position + 1,
            count,
        }))
    }
}

/// The formats of a shard's rows file, each also its file extension.
pub const FORMATS: [&str; 3] = ["csv", "json", "parquet"];

/// The name of a shard's manifest in its output directory.
pub const MANIFEST_FILE: &str = "shard.json";

/// The largest manifest a join reads (bytes): a real one is a few hundred.
pub const MAX_MANIFEST: u64 = 64 << 10;

/// The longest line of a rows file a join reads (bytes): a row of every
/// field and metric is well under 4 KiB; a longer line is damage, not data.
pub const MAX_ROW: usize = 1 << 20;

/// What `sweep --shard` writes beside its rows (as [`MANIFEST_FILE`]) so
/// that a join can check and order the parts. As read from a file it may
/// say anything: [`check`](ShardManifest::check) it before use.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShardManifest {
    /// Which part, `K` (from 1).
    pub shard: u64,
    /// How many parts, `N`.
    pub shards: u64,
    /// Points of the whole sweep.
    pub points: u64,
    /// Index of this part's first point.
    pub first_point: u64,
    /// Index one past this part's last point.
    pub end_point: u64,
    /// Format of the rows file: `csv`, `json` or `parquet` (see [`FORMATS`]).
    pub format: String,
    /// FNV-1a hash of the effective problem (after --set), so parts of different sweeps are not joined.
    pub problem_hash: String,
    /// Rows in the rows file (`end_point - first_point`).
    pub rows: u64,
    /// FNV-1a hash of the rows file's bytes, so a damaged or replaced file is refused.
    pub checksum: String,
}

/// An error about the shard directory `dir`: what is wrong with it, and what is allowed.
fn bad_shard(dir: &Path, what: impl std::fmt::Display, allowed: impl Into<String>) -> InputError {
    InputError::option("merge", format!("{}: {what}", dir.display()), allowed)
}

/// The error for a directory given to a join that holds no [`MANIFEST_FILE`].
pub fn not_a_shard(dir: &Path) -> InputError {
    InputError::option(
        "merge",
        dir.display(),
        "an output directory of `sweep --shard K/N --out DIR` (it holds shard.json)",
    )
}

impl ShardManifest {
    /// The manifest of part `shard` of a sweep of `points` points of `spec`,
    /// whose rows file (`format`: `csv` or `json`) has the FNV-1a hash `checksum`.
    pub fn new(shard: Shard, points: u64, format: &str, spec: &ProblemSpec, checksum: u64) -> ShardManifest {
        let range = shard.range(points);
        ShardManifest {
            shard: shard.index,
            shards: shard.count,
            points,
            first_point: range.start,
            end_point: range.end,
            format: format.to_string(),
            problem_hash: hex_fnv1a(toml::to_string(spec).unwrap_or_default().as_bytes()),
            rows: range.end - range.start,
            checksum: hex_hash(checksum),
        }
    }

    /// The manifest as its file holds it: pretty JSON and a newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a manifest is plain data") + "\n"
    }

    /// The manifest in `text`, read from `origin` (named in the error).
    pub fn parse(text: &str, origin: &str) -> Result<ShardManifest, Error> {
        serde_json::from_str(text).map_err(|e| Error::Syntax {
            origin: origin.to_string(),
            message: format!("not a shard manifest: {e}"),
        })
    }

    /// The name of the rows file beside the manifest: `sweep.csv`, `sweep.json` or `sweep.parquet`.
    pub fn rows_file(&self) -> String {
        format!("sweep.{}", self.format)
    }

    /// Refuses a manifest (of the directory `dir`) that cannot describe a part of a real sweep.
    pub fn check(&self, dir: &Path) -> Result<(), InputError> {
        let m = self;
        if m.shards == 0 || !(1..=m.shards).contains(&m.shard) {
            return Err(bad_shard(
                dir,
                format!("shard {} of {}", m.shard, m.shards),
                "a shard K of N with 1 ≤ K ≤ N, as sweep --shard K/N wrote it",
            ));
        }
        if !FORMATS.contains(&m.format.as_str()) {
            return Err(bad_shard(
                dir,
                format!("format {:?}", m.format),
                "\"csv\", \"json\" or \"parquet\"",
            ));
        }
        let range = Shard {
            index: m.shard,
            count: m.shards,
        }
        .range(m.points);
        if (m.first_point, m.end_point) != (range.start, range.end) || m.rows != range.end - range.start {
            return Err(bad_shard(
                dir,
                format!("points {} to {} ({} rows)", m.first_point, m.end_point, m.rows),
                format!(
                    "points {} to {} ({} rows), shard {} of {} of a sweep of {} points",
                    range.start,
                    range.end,
                    range.end - range.start,
                    m.shard,
                    m.shards,
                    m.points
                ),
            ));
        }
        Ok(())
    }
}

/// Sorts checked manifests (each with its directory) by part and refuses
/// them unless they are the parts of one sweep, each part exactly once.
/// `parts` must not be empty.
pub fn order_parts<D: AsRef<Path>>(parts: &mut [(ShardManifest, D)]) -> Result<(), InputError> {
    parts.sort_by_key(|(m, _)| m.shard);
    let (first, first_dir) = (&parts[0].0, parts[0].1.as_ref());
    // Said apart: the most likely mix-up, and the one a user can see in the directories.
    if let Some((m, dir)) = parts.iter().find(|(m, _)| m.format != first.format) {
        return Err(InputError::option(
            "merge",
            format!(
                "{} holds {} rows, {} holds {} rows",
                first_dir.display(),
                first.format,
                dir.as_ref().display(),
                m.format
            ),
            "shards of one format (sweep --format with the same value for every shard)",
        ));
    }
    for (m, dir) in parts.iter() {
        if (m.shards, m.points, &m.format, &m.problem_hash)
            != (first.shards, first.points, &first.format, &first.problem_hash)
        {
            return Err(InputError::option(
                "merge",
                dir.as_ref().display(),
                "shards of the same sweep (same problem, --set, format and shard count)",
            ));
        }
    }
    // Compared without building 1..=N: N comes from a file and may be 2^64 - 1.
    let indices: Vec<u64> = parts.iter().map(|(m, _)| m.shard).collect();
    if !indices.iter().copied().eq(1..=first.shards) {
        return Err(InputError::option(
            "merge",
            format!("shards {indices:?}"),
            format!("each of the shards 1 to {} exactly once", first.shards),
        ));
    }
    Ok(())
}

/// The join of the parts of one sweep, in order: what the output holds
/// around the rows, and the state shared by the parts (the CSV header, the
/// rows written so far).
///
/// Two CSV parts of a sweep of 3 points, given out of order:
///
/// ```
/// use std::path::Path;
/// use stickslip::report::shard::{hex_fnv1a, order_parts, Join, ShardManifest};
///
/// let rows = ["a,b\n1,2\n", "a,b\n3,4\n5,6\n"];
/// let manifest = |shard: u64, first_point: u64, end_point: u64| ShardManifest {
///     shard,
///     shards: 2,
///     points: 3,
///     first_point,
///     end_point,
///     format: "csv".into(),
///     problem_hash: "0".repeat(16),
///     rows: end_point - first_point,
///     checksum: hex_fnv1a(rows[shard as usize - 1].as_bytes()),
/// };
/// let mut parts = vec![(manifest(2, 1, 3), Path::new("b")), (manifest(1, 0, 1), Path::new("a"))];
/// for (m, dir) in &parts {
///     m.check(dir)?;
/// }
/// order_parts(&mut parts)?;
/// let mut join = Join::new(&parts[0].0, ("[\n", "]\n"));
/// let mut out = join.head().as_bytes().to_vec();
/// for (m, dir) in &parts {
///     let mut part = join.part(m, dir);
///     for line in rows[m.shard as usize - 1].split_inclusive('\n') {
///         let (row, end) = part.line(line.as_bytes())?;
///         out.extend_from_slice(row);
///         out.extend_from_slice(end);
///     }
///     part.finish()?;
/// }
/// out.extend_from_slice(join.tail().as_bytes());
/// assert_eq!(out, b"a,b\n1,2\n3,4\n5,6\n");
/// assert_eq!(join.written(), 3);
///
/// // A part cut short is refused, naming its directory.
/// let mut part = join.part(&parts[1].0, parts[1].1);
/// part.line(b"a,b\n")?;
/// part.line(b"3,4\n")?;
/// let error = part.finish().unwrap_err();
/// assert_eq!(error.value, "b: sweep.csv has 1 rows");
/// # Ok::<(), stickslip::InputError>(())
/// ```
#[derive(Debug)]
pub struct Join {
    json: bool,
    points: u64,
    frame: (&'static str, &'static str),
    header: Option<Vec<u8>>,
    written: u64,
}

impl Join {
    /// The join of the parts of the sweep that `first` belongs to (checked
    /// and ordered); `json_frame` is the line that opens and the line that
    /// closes a JSON rows file.
    pub fn new(first: &ShardManifest, json_frame: (&'static str, &'static str)) -> Join {
        Join {
            json: first.format == "json",
            points: first.points,
            frame: json_frame,
            header: None,
            written: 0,
        }
    }

    /// What the output begins with, before the first part's rows.
    pub fn head(&self) -> &'static str {
        if self.json {
            self.frame.0
        } else {
            ""
        }
    }

    /// What the output ends with, after the last part's rows.
    pub fn tail(&self) -> &'static str {
        if self.json {
            self.frame.1
        } else {
            ""
        }
    }

    /// Rows written to the output so far.
    pub fn written(&self) -> u64 {
        self.written
    }

    /// The checker of the rows file of the next part (`manifest`, in `dir`).
    pub fn part<'a>(&'a mut self, manifest: &'a ShardManifest, dir: &'a Path) -> PartRows<'a> {
        PartRows {
            name: manifest.rows_file(),
            join: self,
            manifest,
            dir,
            hash: FNV1A_START,
            rows: 0,
            lines: 0,
            closed: false,
        }
    }
}

/// One part's rows file, checked line by line as it is read.
#[derive(Debug)]
pub struct PartRows<'a> {
    join: &'a mut Join,
    manifest: &'a ShardManifest,
    dir: &'a Path,
    name: String,
    hash: u64,
    rows: u64,
    lines: u64,
    closed: bool,
}

impl PartRows<'_> {
    /// The error for a part whose rows file does not exist.
    pub fn missing(&self) -> InputError {
        missing_rows(self.manifest, self.dir)
    }

    /// Checks the next `line` of the rows file (with its `\n`; at most
    /// [`MAX_ROW`] + 1 bytes are needed to refuse a longer one) and returns
    /// what goes to the output for it, in order (either may be empty).
    pub fn line<'l>(&mut self, line: &'l [u8]) -> Result<(&'l [u8], &'static [u8]), InputError> {
        let (dir, name) = (self.dir, &self.name);
        let json = self.join.json;
        let (open, close) = self.join.frame;
        self.hash = fnv1a(self.hash, line);
        self.lines += 1;
        let lines = self.lines;
        if line.len() > MAX_ROW {
            return Err(bad_shard(
                dir,
                format!("line {lines} of {name} is longer than {MAX_ROW} bytes"),
                "rows as the sweep wrote them",
            ));
        }
        if line.last() != Some(&b'\n') {
            return Err(bad_shard(
                dir,
                format!("{name} ends inside line {lines}"),
                "a whole rows file as the sweep wrote it (this one was cut short)",
            ));
        }
        if self.closed {
            return Err(bad_shard(
                dir,
                format!("line {lines} of {name} follows the closing ]"),
                "a JSON array and nothing after it",
            ));
        }
        if lines == 1 {
            let expected = if json { open.as_bytes() } else { line };
            return match &self.join.header {
                _ if line != expected => Err(bad_shard(
                    dir,
                    format!("{name} does not begin with \"[\""),
                    "a JSON array",
                )),
                Some(h) if !json && h.as_slice() != line => Err(bad_shard(
                    dir,
                    format!("the header of {name} differs from the first shard's"),
                    "the same columns in every shard",
                )),
                Some(_) => Ok((&[], &[])),
                None => {
                    self.join.header = Some(line.to_vec());
                    // The JSON opening line is the join's head, written once.
                    Ok((if json { &[] } else { line }, &[]))
                }
            };
        }
        if json && line == close.as_bytes() {
            self.closed = true;
            return Ok((&[], &[]));
        }
        self.rows += 1;
        let m = self.manifest;
        if self.rows > m.rows {
            return Err(bad_shard(
                dir,
                format!("{name} has more than {} rows", m.rows),
                format!("{} rows, as its shard.json says", m.rows),
            ));
        }
        let body = &line[..line.len() - 1];
        if json {
            let row = body.strip_suffix(b",").unwrap_or(body);
            if !serde_json::from_slice::<serde_json::Value>(row).is_ok_and(|v| v.is_object()) {
                return Err(bad_shard(
                    dir,
                    format!("line {lines} of {name} is not a JSON object"),
                    "one JSON object per row",
                ));
            }
            self.join.written += 1;
            let comma: &[u8] = if self.join.written < self.join.points {
                b",\n"
            } else {
                b"\n"
            };
            Ok((row, comma))
        } else {
            let columns = |l: &[u8]| l.iter().filter(|&&b| b == b',').count();
            if self.join.header.as_deref().map(columns) != Some(columns(line)) {
                return Err(bad_shard(
                    dir,
                    format!("line {lines} of {name} has another number of columns than the header"),
                    "one value per column in every row",
                ));
            }
            self.join.written += 1;
            Ok((line, &[]))
        }
    }

    /// Checks the rows file as a whole once its last line is read: closed
    /// (JSON), as many rows as the manifest says, and its checksum.
    pub fn finish(self) -> Result<(), InputError> {
        let (dir, name, m) = (self.dir, &self.name, self.manifest);
        if self.join.json && !self.closed && self.lines > 0 {
            return Err(bad_shard(
                dir,
                format!("{name} has no closing \"]\""),
                "a whole JSON array",
            ));
        }
        check_rows(m, dir, self.rows)?;
        check_checksum(m, dir, self.hash)
    }
}

/// Refuses a rows file (of the shard `manifest`, in `dir`) that holds another
/// number of rows than the manifest says.
pub fn check_rows(manifest: &ShardManifest, dir: &Path, rows: u64) -> Result<(), InputError> {
    if rows != manifest.rows {
        return Err(bad_shard(
            dir,
            format!("{} has {rows} rows", manifest.rows_file()),
            format!(
                "{} rows, as its shard.json says (a truncated or edited shard)",
                manifest.rows
            ),
        ));
    }
    Ok(())
}

/// Refuses a rows file (of the shard `manifest`, in `dir`) whose bytes have
/// another FNV-1a hash than `hash`, the manifest's checksum.
pub fn check_checksum(manifest: &ShardManifest, dir: &Path, hash: u64) -> Result<(), InputError> {
    let checksum = hex_hash(hash);
    if checksum != manifest.checksum {
        return Err(bad_shard(
            dir,
            format!("{} has checksum {checksum}", manifest.rows_file()),
            format!(
                "the checksum {} of its shard.json (the file changed after the sweep wrote it)",
                manifest.checksum
            ),
        ));
    }
    Ok(())
}

/// Refuses a Parquet rows file (of the shard `manifest`, in `dir`) whose
/// columns or metadata (`what`) differ from the first shard's.
pub fn differs_from_first(manifest: &ShardManifest, dir: &Path, what: &str) -> InputError {
    bad_shard(
        dir,
        format!("the {what} of {} differ from the first shard's", manifest.rows_file()),
        "shards written by one sweep: the same columns and metadata in every shard",
    )
}

/// The error for a shard whose rows file (named by `manifest`) is missing.
pub fn missing_rows(manifest: &ShardManifest, dir: &Path) -> InputError {
    bad_shard(
        dir,
        format!("no {}", manifest.rows_file()),
        "a shard directory as the sweep wrote it",
    )
}
