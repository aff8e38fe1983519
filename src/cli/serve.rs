//! `stickslip serve`: the browser design explorer on a local HTTP server.

use std::net::IpAddr;
use std::path::PathBuf;
use std::time::Duration;

use clap::Args;

use stickslip::error::{Error, InputError};
use stickslip::serve::{self, Settings};

use super::shared::read_problem;

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// The problem the page opens on (TOML) [default: the reference paper's sample design].
    pub file: Option<PathBuf>,
    /// Address to listen on; anything but a loopback address lets other machines in.
    #[arg(long, default_value = "127.0.0.1", value_name = "ADDRESS")]
    pub host: IpAddr,
    /// Port to listen on; 0 picks a free one (the URL printed says which).
    #[arg(long, default_value_t = 8765, value_name = "PORT")]
    pub port: u16,
    /// Time limit of one computation (s), from 0.01 to 3600; a later answer is HTTP 503 and the
    /// computation is stopped.
    #[arg(long, default_value_t = 10.0, value_name = "SECONDS")]
    pub timeout: f64,
    /// Computations at once, from 1 to 1024; one more request is HTTP 503 at once
    /// [default: 4 per core, at least 16].
    #[arg(long, value_name = "N")]
    pub workers: Option<usize>,
    /// Time a connection has to send its request head, from its opening or its last answer
    /// (an idle connection is closed then), and then its body (s), from 0.1 to 600.
    #[arg(long, default_value_t = 10.0, value_name = "SECONDS")]
    pub read_timeout: f64,
    /// A further name the Host header may give, beside localhost, the loopback addresses and the
    /// address served (the machine's name with --host 0.0.0.0, a proxy's); may be repeated.
    #[arg(long = "allow-host", value_name = "NAME")]
    pub allow_hosts: Vec<String>,
}

/// Serves the page and the API until Ctrl-C (or SIGTERM), then cancels the computations
/// running and finishes the answers in flight, within a second.
pub fn serve(args: &ServeArgs) -> anyhow::Result<()> {
    let seconds = |flag: &str, value: f64, range: std::ops::RangeInclusive<f64>| -> anyhow::Result<()> {
        if range.contains(&value) {
            return Ok(());
        }
        let allowed = format!("a number of seconds from {} to {}", range.start(), range.end());
        Err(Error::from(InputError::option(flag, value, allowed)).into())
    };
    seconds("--timeout", args.timeout, 0.01..=3600.0)?;
    seconds("--read-timeout", args.read_timeout, 0.1..=600.0)?;
    let workers = args.workers.unwrap_or_else(serve::default_workers);
    if !(1..=1024).contains(&workers) {
        return Err(Error::from(InputError::option(
            "--workers",
            workers,
            "a whole number from 1 to 1024",
        ))
        .into());
    }
    let (problem, origin) = match &args.file {
        Some(path) => (read_problem(path)?, path.display().to_string()),
        None => (serve::DEFAULT_PROBLEM.to_string(), "the seed sample".to_string()),
    };
    let app = serve::app(Settings {
        problem,
        origin,
        timeout: Duration::from_secs_f64(args.timeout),
        workers,
        read_timeout: Duration::from_secs_f64(args.read_timeout),
        allowed_hosts: args.allow_hosts.clone(),
    })?;
    // The blocking pool holds the computations, at most `workers` of them at once.
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .max_blocking_threads(workers)
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start the server's runtime: {e}"))?;
    let served = runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind((args.host, args.port))
            .await
            .map_err(|e| {
                Error::from(InputError::option(
                    "--port",
                    args.port,
                    format!("a port free on {} ({e})", args.host),
                ))
            })?;
        let address = listener.local_addr()?;
        // The first line on stderr, whatever the verbosity: scripts read the port from it.
        eprintln!("listening on http://{address}/");
        if !args.host.is_loopback() {
            eprintln!(
                "warning: --host {} lets other machines reach the page, which has no authentication; \
                 anyone who can connect can run computations on this machine (by an address, or a \
                 name given with --allow-host)",
                args.host
            );
        }
        eprintln!("press Ctrl-C to stop");
        serve::run(listener, app, stopped()).await?;
        anyhow::Ok(())
    });
    // The computations were cancelled: a worker that has not yet noticed is not waited for.
    runtime.shutdown_timeout(Duration::from_millis(100));
    served
}

/// Ctrl-C or SIGTERM.
async fn stopped() {
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut signal) => {
                signal.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    let interrupt = async {
        if tokio::signal::ctrl_c().await.is_err() {
            std::future::pending::<()>().await;
        }
    };
    tokio::select! {
        () = terminate => {}
        () = interrupt => {}
    }
}
