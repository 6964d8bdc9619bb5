//! Start-up and shutdown of the server, and the subcommands.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use tokio::net::TcpListener;

use crate::api::common::Limits;
use crate::config::{Cli, Command, LogFormat, ServeConfig, seconds};
use crate::http::auth::Tokens;
use crate::http::compute::Front;
use crate::http::metrics::Metrics;
use crate::http::rate_limit::RateLimit;
use crate::server::{self, ConnectionLimits};
use crate::solver::linalg::lapack;
use crate::worker::WorkerPool;
use crate::worker::pool::Spawn;
use crate::worker::protocol::WorkerSettings;
use crate::{api, telemetry};

/// A bound, not yet running server, with its workers started.
pub struct Application {
    listener: TcpListener,
    /// The --metrics-bind listener and its application.
    metrics: Option<(TcpListener, axum::Router)>,
    app: api::App,
    draining: Arc<AtomicBool>,
    limits: ConnectionLimits,
}

impl Application {
    /// Binds `config.bind` (port 0 picks a free port), starts the worker
    /// processes and builds the app.
    pub async fn build(config: &ServeConfig) -> std::io::Result<Self> {
        let tokens = Tokens::load(&config.auth_tokens, config.auth_tokens_file.as_deref())?;
        if tokens.is_some() && config.cors_origins.iter().any(|o| o.trim() == "*") {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "with authentication on, --cors-origins must list the allowed origins \
                 (no `*`); an empty value allows none",
            ));
        }
        let listener = TcpListener::bind(config.bind).await?;
        let metrics = Arc::new(Metrics::new());
        let rate_limit = RateLimit::new(
            config.rate_limit_per_second,
            config.rate_limit_burst,
            config.rate_limit_client,
            metrics.clone(),
        )
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
        let metrics_listener = match config.metrics_bind {
            Some(addr) => Some((
                TcpListener::bind(addr).await?,
                api::metrics_router(metrics.clone()),
            )),
            None => None,
        };
        let pool = WorkerPool::start(
            worker_spawn(config)?,
            config.worker_count(),
            config.queue,
            config.deadline(),
            metrics.clone(),
        )
        .await?;
        let draining = Arc::new(AtomicBool::new(false));
        let front = Front {
            pool,
            draining: draining.clone(),
            max_body_bytes: config.max_body_bytes,
            max_arrow_body_bytes: config.max_arrow_body_bytes,
            arrow_paths: api::arrow_body_paths().into(),
            body_timeout: seconds(config.body_timeout_secs),
            in_process: api::in_process,
        };
        Ok(Self {
            listener,
            metrics: metrics_listener,
            app: api::app(
                config,
                front,
                metrics,
                tokens.map(Arc::new),
                rate_limit.map(Arc::new),
            ),
            draining,
            limits: ConnectionLimits {
                max_connections: config.max_connections,
                header_timeout: seconds(config.header_timeout_secs),
                // never shorter than a computation: the server does not
                // read the socket while a worker computes
                idle_timeout: seconds(config.idle_timeout_secs)
                    .max(config.deadline() + Duration::from_secs(5)),
                drain: if config.drain_secs > 0.0 {
                    seconds(config.drain_secs)
                } else {
                    Duration::ZERO
                },
                shutdown_grace: seconds(config.shutdown_grace_secs),
            },
        })
    }

    /// The address actually bound.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.listener.local_addr()
    }

    /// The --metrics-bind address actually bound, if any.
    pub fn metrics_addr(&self) -> Option<SocketAddr> {
        self.metrics.as_ref().and_then(|(l, _)| l.local_addr().ok())
    }

    /// Serves until SIGINT or SIGTERM, then lets in-flight requests finish
    /// within the shutdown grace period.
    /// The metrics listener, if any, is served until the main one stops.
    pub async fn run_until_stopped(self) -> std::io::Result<()> {
        let metrics = self
            .metrics
            .map(|(listener, router)| tokio::spawn(axum::serve(listener, router).into_future()));
        let served = server::serve(
            self.listener,
            self.app,
            self.limits,
            self.draining,
            shutdown_signal(),
        )
        .await;
        if let Some(task) = metrics {
            task.abort();
        }
        served
    }
}

/// How the server starts its workers.
fn worker_spawn(config: &ServeConfig) -> std::io::Result<Spawn> {
    let exe = match &config.worker_exe {
        Some(exe) => exe.clone(),
        None => std::env::current_exe()?,
    };
    Ok(Spawn {
        exe,
        settings: WorkerSettings {
            limits: Limits::of(config),
            // the server holds each kind of body to its own limit
            max_body_bytes: config.max_body_bytes.max(config.max_arrow_body_bytes),
            max_answer_bytes: config.max_answer_bytes,
            memory_budget_bytes: config.memory_budget_bytes,
            lapack: config.lapack.to_string(),
            log_json: config.log_format == LogFormat::Json,
            log: config.log.clone(),
        },
        threads: config.threads_per_worker(),
    })
}

/// Resolves on SIGINT or SIGTERM. The handlers are registered when this
/// is called, not when the future is first polled: the server calls it
/// before it serves, so a signal sent once `/health` answers always
/// reaches the graceful shutdown (a lazy registration had lost one to the
/// default action, which ends the process at once, on a loaded machine).
#[cfg(unix)]
fn shutdown_signal() -> impl std::future::Future<Output = ()> {
    use tokio::signal::unix::{SignalKind, signal};
    let term = signal(SignalKind::terminate()).ok();
    let int = signal(SignalKind::interrupt()).ok();
    async move {
        let wait = |s: Option<tokio::signal::unix::Signal>| async move {
            match s {
                Some(mut s) => {
                    s.recv().await;
                }
                None => std::future::pending::<()>().await,
            }
        };
        tokio::select! {
            () = wait(term) => {},
            () = wait(int) => {},
        }
    }
}

#[cfg(not(unix))]
fn shutdown_signal() -> impl std::future::Future<Output = ()> {
    async {
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// `GET /health` on `addr` (0.0.0.0 becomes 127.0.0.1) with a plain TCP
/// client, so the container image needs no curl.
pub fn healthcheck(addr: SocketAddr) -> bool {
    let mut addr = addr;
    if addr.ip().is_unspecified() {
        addr.set_ip(std::net::Ipv4Addr::LOCALHOST.into());
    }
    let attempt = || -> std::io::Result<bool> {
        let mut s = TcpStream::connect_timeout(&addr, Duration::from_secs(2))?;
        s.set_read_timeout(Some(Duration::from_secs(3)))?;
        s.write_all(b"GET /health HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n")?;
        let mut buf = [0u8; 12];
        s.read_exact(&mut buf)?;
        Ok(buf.starts_with(b"HTTP/1.1 200"))
    };
    attempt().unwrap_or(false)
}

/// Entry point of the binary.
pub fn main(cli: Cli) -> ExitCode {
    match cli.command {
        Some(Command::Openapi) => {
            print!("{}", api::openapi_json());
            ExitCode::SUCCESS
        }
        Some(Command::Healthcheck) => {
            if healthcheck(cli.serve.bind) {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
        Some(Command::Worker) => crate::worker::child::run(),
        Some(Command::Serve) | None => serve(cli.serve),
    }
}

fn serve(config: ServeConfig) -> ExitCode {
    telemetry::init(config.log_format, &config.log);
    match lapack::init(&config.lapack) {
        Ok(Some(name)) => tracing::info!(
            lapack = name,
            from_order = lapack::LAPACK_FROM,
            "dense symmetric eigenproblems use LAPACK"
        ),
        Ok(None) => tracing::info!("no LAPACK loaded: faer does every decomposition"),
        Err(e) => {
            tracing::error!(error = %e, "cannot load the configured LAPACK");
            return ExitCode::FAILURE;
        }
    }
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    runtime.block_on(async {
        let app = match Application::build(&config).await {
            Ok(app) => app,
            Err(e) => {
                tracing::error!(bind = %config.bind, error = %e, "cannot start");
                return ExitCode::FAILURE;
            }
        };
        if let Ok(addr) = app.local_addr() {
            tracing::info!(%addr, workers = config.worker_count(), "vibration-service listening");
        }
        match app.run_until_stopped().await {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                tracing::error!(error = %e, "server failed");
                ExitCode::FAILURE
            }
        }
    })
}
