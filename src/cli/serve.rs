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
    /// Time limit of one computation (s), from 0.01 to 3600; a later answer is HTTP 503.
    #[arg(long, default_value_t = 10.0, value_name = "SECONDS")]
    pub timeout: f64,
}

/// Serves the page and the API until Ctrl-C (or SIGTERM), then finishes the requests in flight.
pub fn serve(args: &ServeArgs) -> anyhow::Result<()> {
    if !(0.01..=3600.0).contains(&args.timeout) {
        return Err(Error::from(InputError::new(
            "--timeout",
            args.timeout,
            "a number of seconds from 0.01 to 3600",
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
    })?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start the server's runtime: {e}"))?;
    runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind((args.host, args.port))
            .await
            .map_err(|e| {
                Error::from(InputError::new(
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
                 anyone who can connect can run computations on this machine",
                args.host
            );
        }
        eprintln!("press Ctrl-C to stop");
        serve::run(listener, app, stopped()).await?;
        anyhow::Ok(())
    })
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
