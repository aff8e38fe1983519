//! `stickslip merge`: the outputs of a sharded sweep joined into one. The
//! checks (each manifest, the set of parts, every line of every rows file)
//! are the library's ([`stickslip::report::shard`]); this file reads the
//! shards and writes the joined rows atomically.

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use clap::Args;

use stickslip::error::{Error, InputError};
use stickslip::io::files::{self, AtomicFile};
use stickslip::report::parquet::{write_parquet, ParquetSweep};
use stickslip::report::rows::json_frame;
use stickslip::report::shard::{self, Join, ShardManifest, MANIFEST_FILE, MAX_MANIFEST, MAX_ROW};

use super::shared::Verbosity;

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Output directories of the shards (each holds shard.json).
    #[arg(required = true, value_name = "DIR")]
    pub shards: Vec<PathBuf>,
    /// Directory for the joined output.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Checks the shards, then writes their rows joined into `--out`.
pub fn merge(args: &MergeArgs, verbosity: Verbosity) -> anyhow::Result<()> {
    let mut parts = Vec::new();
    for dir in &args.shards {
        let manifest_path = dir.join(MANIFEST_FILE);
        if !manifest_path.exists() {
            return Err(Error::from(shard::not_a_shard(dir)).into());
        }
        let text = files::read_input(&manifest_path, MAX_MANIFEST)?;
        let manifest = ShardManifest::parse(&text, &manifest_path.display().to_string())?;
        manifest.check(dir).map_err(Error::from)?;
        parts.push((manifest, dir.as_path()));
    }
    // Checked before anything is created, on the path as the kernel will reach it
    // (`missing/..` is the shards' parent): --out among the shards would overwrite one.
    let out = files::resolved(&args.out);
    for dir in &args.shards {
        let shard = files::resolved(dir);
        if out.starts_with(&shard) || shard.starts_with(&out) {
            return Err(Error::from(InputError::option(
                "--out",
                args.out.display(),
                format!(
                    "a directory apart from the shards' (it is, lies in or holds the shard directory {})",
                    dir.display()
                ),
            ))
            .into());
        }
    }
    shard::order_parts(&mut parts).map_err(Error::from)?;
    let first = &parts[0].0;
    if first.format == "parquet" {
        return merge_parquet(&parts, &args.out, verbosity);
    }
    let mut join = Join::new(first, json_frame());
    let name = first.rows_file();
    // The shards' rows are read only after the output is created: protect them now.
    for (_, dir) in &parts {
        files::protect_input(&dir.join(&name));
    }
    let out_dir = files::OutputDir::create("--out", &args.out)?;
    let out_path = args.out.join(&name);
    let mut out = AtomicFile::create(&out_path)?;
    out.write_all(join.head().as_bytes())
        .map_err(|e| Error::io(&out_path, e))?;
    for (m, dir) in &parts {
        let mut part = join.part(m, dir);
        let rows_path = dir.join(&name);
        let file = match std::fs::File::open(&rows_path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(Error::from(part.missing()).into()),
            opened => opened.map_err(|e| Error::io(&rows_path, e))?,
        };
        let mut reader = std::io::BufReader::with_capacity(1 << 20, file);
        let mut line = Vec::new();
        loop {
            line.clear();
            let n = std::io::Read::take(&mut reader, MAX_ROW as u64 + 1)
                .read_until(b'\n', &mut line)
                .map_err(|e| Error::io(&rows_path, e))?;
            if n == 0 {
                break;
            }
            let (text, end) = part.line(&line).map_err(Error::from)?;
            out.write_all(text).map_err(|e| Error::io(&out_path, e))?;
            out.write_all(end).map_err(|e| Error::io(&out_path, e))?;
        }
        part.finish().map_err(Error::from)?;
    }
    out.write_all(join.tail().as_bytes())
        .map_err(|e| Error::io(&out_path, e))?;
    out.commit()?;
    out_dir.keep();
    verbosity.note(format!(
        "wrote {} ({} points from {} shards)",
        out_path.display(),
        join.written(),
        parts.len()
    ));
    Ok(())
}

/// The FNV-1a hash of the bytes of the file `path` (of the shard `m` in `dir`), read in blocks.
fn file_checksum(m: &ShardManifest, dir: &Path, path: &Path) -> Result<u64, Error> {
    let mut file = match std::fs::File::open(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(shard::missing_rows(m, dir).into()),
        opened => opened.map_err(|e| Error::unreadable(path, e))?,
    };
    let mut hash = shard::FNV1A_START;
    let mut block = vec![0u8; 1 << 20];
    loop {
        let n = std::io::Read::read(&mut file, &mut block).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            return Ok(hash);
        }
        hash = shard::fnv1a(hash, &block[..n]);
    }
}

/// Joins Parquet shards (checked and ordered): each file's checksum before
/// it is parsed, its columns and metadata against the first shard's, its
/// row count; the rows are decoded and written again through the same
/// writer and row groups, so that the result is the unsharded sweep's file.
/// The Parquet rows file at `path`, opened and checked.
fn open_parquet(path: &Path) -> Result<ParquetSweep, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::unreadable(path, e))?;
    ParquetSweep::read(file, path)
}

fn merge_parquet(parts: &[(ShardManifest, &Path)], out_dir: &Path, verbosity: Verbosity) -> anyhow::Result<()> {
    let name = parts[0].0.rows_file();
    let mut files = Vec::with_capacity(parts.len());
    for (m, dir) in parts {
        let path = dir.join(&name);
        let hash = file_checksum(m, dir, &path)?;
        shard::check_checksum(m, dir, hash).map_err(Error::from)?;
        let file = open_parquet(&path)?;
        shard::check_rows(m, dir, file.rows()).map_err(Error::from)?;
        if let Some((first, _)) = files.first() {
            let first: &ParquetSweep = first;
            if first.columns() != file.columns() {
                return Err(Error::from(shard::differs_from_first(m, dir, "columns")).into());
            }
            if first.metadata() != file.metadata() {
                return Err(Error::from(shard::differs_from_first(m, dir, "key-value metadata")).into());
            }
        }
        files.push((file, path));
    }
    for (_, path) in &files {
        files::protect_input(path);
    }
    let out_dir_guard = files::OutputDir::create("--out", out_dir)?;
    let out_path = out_dir.join(&name);
    let mut out = AtomicFile::create(&out_path)?;
    let first = &files[0].0;
    let mut written = 0;
    write_parquet(&mut out, &out_path, first.columns(), first.metadata(), |rows| {
        for (file, _) in &files {
            file.for_each_row(|values, metrics| rows.push(values, metrics))?;
        }
        written = rows.rows();
        Ok(())
    })?;
    out.commit()?;
    out_dir_guard.keep();
    verbosity.note(format!(
        "wrote {} ({written} points from {} shards)",
        out_path.display(),
        parts.len()
    ));
    Ok(())
}
