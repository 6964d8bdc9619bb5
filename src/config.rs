//! Command line and environment configuration.

use std::net::SocketAddr;
use std::time::Duration;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::http::rate_limit::ClientKey;
use crate::solver::linalg::lapack::Choice;

/// Default request body limit: 16 MiB.
pub const DEFAULT_MAX_BODY_BYTES: usize = 16 * 1024 * 1024;
/// Default Arrow IPC request body limit: 256 MiB (10⁶ samples of float64
/// are 8 MB; FRFs of many outputs take more).
pub const DEFAULT_MAX_ARROW_BODY_BYTES: usize = 256 << 20;
/// Default largest time grid (samples per series).
pub const DEFAULT_MAX_SAMPLES: usize = 1_000_000;
/// Default largest frequency grid.
pub const DEFAULT_MAX_FREQUENCIES: usize = 1_000_000;
/// Default largest model (degrees of freedom).
pub const DEFAULT_MAX_DOFS: usize = 2000;
/// Default largest lumped model for the sparse modal path.
pub const DEFAULT_MAX_SPARSE_DOFS: usize = 200_000;
/// Default most springs of a lumped model.
pub const DEFAULT_MAX_SPRINGS: usize = 1_000_000;
/// Default compute deadline in seconds.
pub const DEFAULT_DEADLINE_SECS: f64 = 10.0;
/// Default number of computations that may wait for a worker.
pub const DEFAULT_QUEUE: usize = 64;
/// Default memory budget of one computation (its worker process): 4 GiB.
pub const DEFAULT_MEMORY_BUDGET_BYTES: u64 = 4 << 30;
/// Default largest answer body: 128 MiB.
pub const DEFAULT_MAX_ANSWER_BYTES: usize = 128 << 20;
/// Default cap on open client connections.
pub const DEFAULT_MAX_CONNECTIONS: usize = 1024;
/// Default time a client has to send a request's headers, in seconds.
pub const DEFAULT_HEADER_TIMEOUT_SECS: f64 = 10.0;
/// Default time a client has to send a request's whole body, in seconds.
pub const DEFAULT_BODY_TIMEOUT_SECS: f64 = 30.0;
/// Default time a connection may stay silent (idle keep-alive, a stalled
/// read or write), in seconds.
pub const DEFAULT_IDLE_TIMEOUT_SECS: f64 = 60.0;
/// Default burst of the per-client rate limit (requests at once).
pub const DEFAULT_RATE_LIMIT_BURST: u32 = 20;
/// Default time in-flight requests get after SIGTERM, in seconds.
pub const DEFAULT_SHUTDOWN_GRACE_SECS: f64 = 30.0;

/// vibration-service: an HTTP service for vibration computations.
#[derive(Debug, Parser)]
#[command(version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub serve: ServeConfig,
}

/// Subcommands; without one the service starts.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Start the HTTP server (the default).
    Serve,
    /// Print the OpenAPI document to standard output.
    Openapi,
    /// Exit 0 when the service at --bind answers GET /health with 200.
    Healthcheck,
    /// Internal: a compute worker, started by the server itself (requests
    /// on standard input, answers on standard output).
    #[command(hide = true)]
    Worker,
}

/// Log output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object per line.
    Json,
}

/// Settings of the running server. Every flag has an environment variable.
#[derive(Debug, Clone, Args)]
pub struct ServeConfig {
    /// Address and port to listen on.
    #[arg(
        long,
        env = "VIBRATION_BIND",
        default_value = "127.0.0.1:8080",
        global = true
    )]
    pub bind: SocketAddr,
    /// Largest accepted request body in bytes.
    #[arg(long, env = "VIBRATION_MAX_BODY_BYTES", default_value_t = DEFAULT_MAX_BODY_BYTES)]
    pub max_body_bytes: usize,
    /// Largest accepted Arrow IPC request body in bytes (the endpoints
    /// that take measured records).
    #[arg(long, env = "VIBRATION_MAX_ARROW_BODY_BYTES", default_value_t = DEFAULT_MAX_ARROW_BODY_BYTES)]
    pub max_arrow_body_bytes: usize,
    /// Largest time grid (samples) a request may ask for.
    #[arg(long, env = "VIBRATION_MAX_SAMPLES", default_value_t = DEFAULT_MAX_SAMPLES)]
    pub max_samples: usize,
    /// Largest frequency grid (points) a request may ask for.
    #[arg(long, env = "VIBRATION_MAX_FREQUENCIES", default_value_t = DEFAULT_MAX_FREQUENCIES)]
    pub max_frequencies: usize,
    /// Largest model (degrees of freedom) a request may send.
    #[arg(long, env = "VIBRATION_MAX_DOFS", default_value_t = DEFAULT_MAX_DOFS)]
    pub max_dofs: usize,
    /// Largest lumped model for the k lowest modes (sparse path).
    #[arg(long, env = "VIBRATION_MAX_SPARSE_DOFS", default_value_t = DEFAULT_MAX_SPARSE_DOFS)]
    pub max_sparse_dofs: usize,
    /// Most springs (and dashpots) of a lumped model.
    #[arg(long, env = "VIBRATION_MAX_SPRINGS", default_value_t = DEFAULT_MAX_SPRINGS)]
    pub max_springs: usize,
    /// Seconds a computation may run before it is abandoned with 503.
    #[arg(long, env = "VIBRATION_DEADLINE_SECS", default_value_t = DEFAULT_DEADLINE_SECS)]
    pub deadline_secs: f64,
    /// Computations run at once (default: the number of CPUs).
    #[arg(long, env = "VIBRATION_WORKERS")]
    pub workers: Option<usize>,
    /// Computations that may wait for a worker before requests get 503.
    #[arg(long, env = "VIBRATION_QUEUE", default_value_t = DEFAULT_QUEUE)]
    pub queue: usize,
    /// Memory one computation may use, in bytes: the data limit
    /// (setrlimit RLIMIT_DATA) of each worker process. A computation that
    /// needs more ends with a 422 `memory-budget-exceeded`.
    #[arg(long, env = "VIBRATION_MEMORY_BUDGET_BYTES", default_value_t = DEFAULT_MEMORY_BUDGET_BYTES)]
    pub memory_budget_bytes: u64,
    /// Largest answer body in bytes; a larger answer is a 422
    /// `answer-too-large` instead.
    #[arg(long, env = "VIBRATION_MAX_ANSWER_BYTES", default_value_t = DEFAULT_MAX_ANSWER_BYTES)]
    pub max_answer_bytes: usize,
    /// Open client connections at most; more are closed at once.
    #[arg(long, env = "VIBRATION_MAX_CONNECTIONS", default_value_t = DEFAULT_MAX_CONNECTIONS)]
    pub max_connections: usize,
    /// Seconds a client has to send a request's headers.
    #[arg(long, env = "VIBRATION_HEADER_TIMEOUT_SECS", default_value_t = DEFAULT_HEADER_TIMEOUT_SECS)]
    pub header_timeout_secs: f64,
    /// Seconds a client has to send a request's whole body (408 after).
    #[arg(long, env = "VIBRATION_BODY_TIMEOUT_SECS", default_value_t = DEFAULT_BODY_TIMEOUT_SECS)]
    pub body_timeout_secs: f64,
    /// Seconds a connection may stay silent (idle keep-alive, a stalled
    /// read, or a client that stops reading its answer) before it is closed.
    #[arg(long, env = "VIBRATION_IDLE_TIMEOUT_SECS", default_value_t = DEFAULT_IDLE_TIMEOUT_SECS)]
    pub idle_timeout_secs: f64,
    /// Seconds in-flight requests get after SIGTERM before the server
    /// closes every connection and exits.
    #[arg(long, env = "VIBRATION_SHUTDOWN_GRACE_SECS", default_value_t = DEFAULT_SHUTDOWN_GRACE_SECS)]
    pub shutdown_grace_secs: f64,
    /// Seconds after SIGTERM during which the server still accepts and
    /// answers while `/ready` says `draining`, so that load balancers take
    /// it out of rotation before its listener closes; then the shutdown
    /// grace begins. 0 (the default) closes the listener at once.
    #[arg(long, env = "VIBRATION_DRAIN_SECS", default_value_t = 0.0)]
    pub drain_secs: f64,
    /// The executable started as a compute worker (default: this one).
    #[arg(long, env = "VIBRATION_WORKER_EXE", hide = true)]
    pub worker_exe: Option<std::path::PathBuf>,
    /// Allowed CORS origins, comma separated; `*` (the default) allows any,
    /// and is refused with authentication on; an empty value allows none.
    #[arg(
        long,
        env = "VIBRATION_CORS_ORIGINS",
        default_value = "*",
        value_delimiter = ','
    )]
    pub cors_origins: Vec<String>,
    /// Serve `/metrics` on this address alone (open, for the orchestrator's
    /// network), and answer 404 for it on --bind.
    #[arg(long, env = "VIBRATION_METRICS_BIND")]
    pub metrics_bind: Option<SocketAddr>,
    /// Bearer tokens that authenticate requests, comma separated. With any
    /// (here or in --auth-tokens-file), every request but /health, /ready
    /// and the documentation needs `Authorization: Bearer <token>` with one
    /// of them, and --cors-origins must list its origins (no `*`). Several
    /// are accepted at once, for rotation.
    #[arg(
        long,
        env = "VIBRATION_AUTH_TOKENS",
        value_delimiter = ',',
        hide_env_values = true
    )]
    pub auth_tokens: Vec<String>,
    /// A file of bearer tokens, one per line (blank lines and `#` comments
    /// skipped), read at start-up; added to --auth-tokens.
    #[arg(long, env = "VIBRATION_AUTH_TOKENS_FILE")]
    pub auth_tokens_file: Option<std::path::PathBuf>,
    /// Requests per second each client may send after a burst of
    /// --rate-limit-burst; more are answered 429 with `Retry-After`. 0 (the
    /// default) sets no limit. /health, /ready and /metrics are never
    /// limited.
    #[arg(long, env = "VIBRATION_RATE_LIMIT_PER_SECOND", default_value_t = 0.0)]
    pub rate_limit_per_second: f64,
    /// Requests a client may send at once before --rate-limit-per-second
    /// paces it.
    #[arg(long, env = "VIBRATION_RATE_LIMIT_BURST", default_value_t = DEFAULT_RATE_LIMIT_BURST)]
    pub rate_limit_burst: u32,
    /// What identifies a client for the rate limit: `peer` (the connection's
    /// address; IPv6 by /64) or `forwarded-for` (the last X-Forwarded-For
    /// address, else the peer: only behind exactly one proxy that appends it).
    #[arg(long, env = "VIBRATION_RATE_LIMIT_CLIENT", value_enum, default_value_t = ClientKey::Peer)]
    pub rate_limit_client: ClientKey,
    /// LAPACK for the dense symmetric eigenproblems from n = 300: `auto`
    /// (OpenBLAS's libopenblas.so.0 when installed), `off` (faer only), or
    /// the path of a shared library exporting dsygvd_ and dsyevd_.
    #[arg(long, env = "VIBRATION_LAPACK", default_value = "auto")]
    pub lapack: Choice,
    /// Log format.
    #[arg(long, env = "VIBRATION_LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
    /// Log filter (tracing-subscriber EnvFilter syntax).
    #[arg(long, env = "VIBRATION_LOG", default_value = "info")]
    pub log: String,
}

impl Default for ServeConfig {
    fn default() -> Self {
        Cli::parse_from(["vibration-service"]).serve
    }
}

impl ServeConfig {
    /// Worker count: the configured one or the number of CPUs.
    pub fn worker_count(&self) -> usize {
        self.workers
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()))
            .max(1)
    }

    /// The compute deadline as a duration (at least 1 ms).
    pub fn deadline(&self) -> Duration {
        seconds(self.deadline_secs)
    }

    /// BLAS threads per worker process, so that workers × threads ≤ CPUs.
    pub fn threads_per_worker(&self) -> usize {
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        (cpus / self.worker_count()).max(1)
    }
}

/// A configured number of seconds as a duration (at least 1 ms; a value
/// that is not a finite number counts as a day).
pub fn seconds(secs: f64) -> Duration {
    Duration::try_from_secs_f64(secs.max(0.001)).unwrap_or(Duration::from_secs(86_400))
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    /// The README's configuration table has a row for every flag that
    /// `--help` shows, with its environment variable.
    #[test]
    fn the_readme_lists_every_flag_with_its_variable() {
        let readme = include_str!("../README.md");
        let cli = super::Cli::command();
        let (mut missing, mut checked) = (Vec::new(), 0);
        for arg in cli.get_arguments().filter(|a| !a.is_hide_set()) {
            let (Some(long), Some(env)) = (arg.get_long(), arg.get_env()) else {
                continue;
            };
            checked += 1;
            let row = format!("| `--{long}` | `{}` |", env.to_string_lossy());
            if !readme.contains(&row) {
                missing.push(row);
            }
        }
        assert!(checked > 25, "only {checked} flags seen");
        assert!(
            missing.is_empty(),
            "README rows missing:\n{}",
            missing.join("\n")
        );
    }
}
