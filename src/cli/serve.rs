//! `dikslam serve`: the HTTP API on one address and one SQLite file, until Ctrl-C.

use dikslam::config::Config;
use dikslam::service::Application;
use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ServeArgs {
    /// Address to listen on (default 127.0.0.1:8080; there is no authentication, keep it local).
    #[arg(long)]
    bind: Option<SocketAddr>,
    /// SQLite database file (created if missing; default dikslam.db).
    #[arg(long)]
    db: Option<PathBuf>,
    /// TOML configuration file; DIKSLAM_* environment variables and these flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
}

pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    init_logging();
    let mut config = Config::load(args.config.as_deref(), std::env::vars())?;
    if let Some(bind) = args.bind {
        config.server.bind = bind;
    }
    if let Some(db) = args.db {
        config.store.db_path = db;
    }
    config.validate()?;
    let runtime = tokio::runtime::Runtime::new()?;
    runtime.block_on(async {
        let app = Application::build(&config).await?;
        let addr = app.local_addr()?;
        if !addr.ip().is_loopback() {
            tracing::warn!(%addr, "listening beyond loopback: the API has no authentication");
        }
        outln!(
            "dikslam listening on http://{addr} (db {}; API page http://{addr}/docs/)",
            config.store.db_path.display()
        )?;
        std::io::stdout().flush()?;
        app.run_until(shutdown_signal()).await?;
        anyhow::Ok(())
    })
}

/// Completes on Ctrl-C (SIGINT) or SIGTERM (what `podman stop` and `docker stop` send).
async fn shutdown_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        if let Ok(mut term) = signal(SignalKind::terminate()) {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
            return;
        }
    }
    let _ = tokio::signal::ctrl_c().await;
}

/// Logs to stderr, filtered by `RUST_LOG` (default `info`).
pub fn init_logging() {
    init_logging_with("info");
}

/// Logs to stderr, filtered by `RUST_LOG` (default `default_filter`).
pub fn init_logging_with(default_filter: &str) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default_filter));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}
