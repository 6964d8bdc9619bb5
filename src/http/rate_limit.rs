//! Per-client rate limiting (`--rate-limit-per-second`, `--rate-limit-burst`):
//! each client may send `burst` requests at once, then one every
//! 1/rate seconds; a request over that is answered 429 with `Retry-After`,
//! before any other work (authentication included, so that guessing tokens
//! is limited too). The probes and `/metrics` are never limited: an
//! orchestrator must always reach them.
//!
//! The limiter is governor's keyed GCRA (the generic cell rate algorithm),
//! one cell per client in a concurrent map; the middleware is ours rather
//! than `tower_governor`'s, whose `Retry-After` truncates the wait to whole
//! seconds (0 for any wait under one, which a client reads as "now") and
//! whose body is not a problem document.

use std::net::{IpAddr, Ipv6Addr, SocketAddr};
use std::num::NonZeroU32;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use axum::extract::{ConnectInfo, Request, State};
use axum::http::{HeaderMap, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use clap::ValueEnum;
use governor::clock::{Clock, DefaultClock};
use governor::{DefaultKeyedRateLimiter, Quota, RateLimiter};

use super::metrics::Metrics;
use super::problem::ApiError;

/// Which address identifies a client.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ClientKey {
    /// The connection's peer address.
    Peer,
    /// The last address of `X-Forwarded-For` (the one the proxy in front
    /// appended), else the peer: only behind exactly one proxy that
    /// appends it, since a client can write the others itself.
    ForwardedFor,
}

/// Checks between two sweeps of the clients that are back to a full
/// burst (whose cells hold nothing a fresh one would not).
const SWEEP_EVERY: u64 = 4096;

/// The limiter of the whole server.
pub struct RateLimit {
    cells: DefaultKeyedRateLimiter<IpAddr>,
    key: ClientKey,
    per_second: f64,
    checked: AtomicU64,
    metrics: Arc<Metrics>,
}

impl std::fmt::Debug for RateLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RateLimit({}/s, {:?})", self.per_second, self.key)
    }
}

impl RateLimit {
    /// `per_second` requests per second per client after a burst of
    /// `burst`; `None` when `per_second` is 0 (no limit). A rate that is
    /// negative, not finite, or over 10⁹ per second is refused.
    pub fn new(
        per_second: f64,
        burst: u32,
        key: ClientKey,
        metrics: Arc<Metrics>,
    ) -> Result<Option<Self>, String> {
        if per_second == 0.0 {
            return Ok(None);
        }
        if !(per_second.is_finite() && per_second > 0.0 && per_second <= 1e9) {
            return Err(format!(
                "--rate-limit-per-second must be 0 (off) or a number of requests per \
                 second in (0, 1e9], not {per_second}"
            ));
        }
        let burst = NonZeroU32::new(burst).ok_or("--rate-limit-burst must be at least 1")?;
        let quota = Quota::with_period(Duration::from_secs_f64(1.0 / per_second))
            .ok_or("--rate-limit-per-second is too large")?
            .allow_burst(burst);
        Ok(Some(Self {
            cells: RateLimiter::keyed(quota),
            key,
            per_second,
            checked: AtomicU64::new(0),
            metrics,
        }))
    }

    /// The client of a request: its address as [`ClientKey`] says, IPv6
    /// addresses by their /64 (what one site is given, so that a client
    /// cannot take a fresh quota per address); `None` without a peer
    /// address (a request not from a socket).
    fn client(&self, headers: &HeaderMap, peer: Option<SocketAddr>) -> Option<IpAddr> {
        let forwarded = match self.key {
            ClientKey::Peer => None,
            ClientKey::ForwardedFor => last_forwarded_for(headers),
        };
        forwarded.or(peer.map(|p| p.ip())).map(prefix)
    }

    /// Takes one request from `client`'s quota, or tells how long until
    /// the next one would be allowed.
    fn check(&self, client: IpAddr) -> Result<(), Duration> {
        if self.checked.fetch_add(1, Ordering::Relaxed) % SWEEP_EVERY == SWEEP_EVERY - 1 {
            self.cells.retain_recent();
            self.cells.shrink_to_fit();
        }
        self.cells
            .check_key(&client)
            .map_err(|not_until| not_until.wait_time_from(DefaultClock::default().now()))
    }

    /// Clients with a cell (for tests of the sweep).
    pub fn clients(&self) -> usize {
        self.cells.len()
    }
}

/// The rightmost address of `X-Forwarded-For` (the last of its lines).
fn last_forwarded_for(headers: &HeaderMap) -> Option<IpAddr> {
    let last = headers.get_all("x-forwarded-for").iter().next_back()?;
    let entry = last.to_str().ok()?.rsplit(',').next()?.trim();
    entry
        .parse::<IpAddr>()
        .ok()
        .or_else(|| entry.parse::<SocketAddr>().ok().map(|s| s.ip()))
}

/// An IPv4 address as itself (also when mapped into IPv6); an IPv6 one
/// as its /64 prefix.
fn prefix(ip: IpAddr) -> IpAddr {
    match ip {
        IpAddr::V4(_) => ip,
        IpAddr::V6(v6) => match v6.to_ipv4_mapped() {
            Some(v4) => IpAddr::V4(v4),
            None => {
                let s = v6.segments();
                IpAddr::V6(Ipv6Addr::new(s[0], s[1], s[2], s[3], 0, 0, 0, 0))
            }
        },
    }
}

/// Paths that are never limited: the probes and the metrics.
pub fn is_exempt(path: &str) -> bool {
    matches!(path, "/health" | "/ready" | "/metrics")
}

/// The wait as `Retry-After` seconds: rounded up, at least 1, so that a
/// client that waits that long is let through.
fn retry_after_secs(wait: Duration) -> u64 {
    wait.as_secs_f64().ceil().max(1.0) as u64
}

/// The middleware: 429 `rate-limited` with `Retry-After` for a request
/// over its client's quota.
pub async fn limit(State(limit): State<Arc<RateLimit>>, req: Request, next: Next) -> Response {
    if is_exempt(req.uri().path()) {
        return next.run(req).await;
    }
    let peer = req
        .extensions()
        .get::<ConnectInfo<SocketAddr>>()
        .map(|c| c.0);
    let Some(client) = limit.client(req.headers(), peer) else {
        return next.run(req).await;
    };
    match limit.check(client) {
        Ok(()) => next.run(req).await,
        Err(wait) => {
            limit.metrics.rate_limited.inc();
            let secs = retry_after_secs(wait);
            let mut e = ApiError::new(
                StatusCode::TOO_MANY_REQUESTS,
                "rate-limited",
                "Too many requests",
                format!(
                    "this client sent more than its quota ({} requests per second after a \
                     burst); retry after {secs} s",
                    limit.per_second
                ),
            );
            e.retry_after = Some(secs);
            e.into_response()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limiter(per_second: f64, burst: u32, key: ClientKey) -> RateLimit {
        RateLimit::new(per_second, burst, key, Arc::new(Metrics::new()))
            .unwrap()
            .unwrap()
    }

    #[test]
    fn a_burst_is_allowed_then_the_wait_is_one_period() {
        let l = limiter(2.0, 3, ClientKey::Peer);
        let a: IpAddr = "192.0.2.1".parse().unwrap();
        for _ in 0..3 {
            assert!(l.check(a).is_ok());
        }
        let wait = l.check(a).unwrap_err();
        // one request every 0.5 s: the next is at most 0.5 s away
        assert!(wait <= Duration::from_millis(500) && wait > Duration::from_millis(400));
        assert_eq!(retry_after_secs(wait), 1);
        // another client has its own quota
        assert!(l.check("192.0.2.2".parse().unwrap()).is_ok());
    }

    #[test]
    fn retry_after_rounds_up_and_is_never_zero() {
        assert_eq!(retry_after_secs(Duration::from_millis(1)), 1);
        assert_eq!(retry_after_secs(Duration::from_millis(1001)), 2);
        assert_eq!(retry_after_secs(Duration::from_secs(3)), 3);
    }

    #[test]
    fn ipv6_clients_are_their_64_prefix_and_mapped_ipv4_is_ipv4() {
        let l = limiter(1.0, 1, ClientKey::Peer);
        let one: SocketAddr = "[2001:db8:1:2:aaaa::1]:5000".parse().unwrap();
        let same_site: SocketAddr = "[2001:db8:1:2:bbbb::9]:6000".parse().unwrap();
        let mapped: SocketAddr = "[::ffff:192.0.2.7]:1".parse().unwrap();
        let h = HeaderMap::new();
        assert_eq!(l.client(&h, Some(one)), l.client(&h, Some(same_site)));
        assert_eq!(
            l.client(&h, Some(mapped)),
            Some("192.0.2.7".parse().unwrap())
        );
    }

    #[test]
    fn forwarded_for_takes_the_address_the_proxy_appended() {
        let mut h = HeaderMap::new();
        h.append(
            "x-forwarded-for",
            "203.0.113.9, 198.51.100.1".parse().unwrap(),
        );
        h.append("x-forwarded-for", "198.51.100.2".parse().unwrap());
        let peer: SocketAddr = "127.0.0.1:9".parse().unwrap();
        let forwarded = limiter(1.0, 1, ClientKey::ForwardedFor);
        assert_eq!(
            forwarded.client(&h, Some(peer)),
            Some("198.51.100.2".parse().unwrap())
        );
        // the peer without the header, or without trust in it
        assert_eq!(
            forwarded.client(&HeaderMap::new(), Some(peer)),
            Some(peer.ip())
        );
        let direct = limiter(1.0, 1, ClientKey::Peer);
        assert_eq!(direct.client(&h, Some(peer)), Some(peer.ip()));
        let mut junk = HeaderMap::new();
        junk.insert("x-forwarded-for", "not an address".parse().unwrap());
        assert_eq!(forwarded.client(&junk, Some(peer)), Some(peer.ip()));
    }

    #[test]
    fn clients_back_to_a_full_burst_are_swept() {
        let l = limiter(1e6, 1, ClientKey::Peer);
        for i in 0..SWEEP_EVERY - 1 {
            let ip = IpAddr::V4(std::net::Ipv4Addr::from(0x0a00_0000 + i as u32));
            l.check(ip).unwrap();
        }
        assert_eq!(l.clients() as u64, SWEEP_EVERY - 1);
        // a microsecond per request: all are long replenished
        std::thread::sleep(Duration::from_millis(5));
        l.check("192.0.2.1".parse().unwrap()).unwrap();
        assert!(l.clients() <= 1, "{} clients kept", l.clients());
    }

    #[test]
    fn bad_settings_are_refused_and_zero_is_off() {
        let m = || Arc::new(Metrics::new());
        assert!(
            RateLimit::new(0.0, 10, ClientKey::Peer, m())
                .unwrap()
                .is_none()
        );
        for bad in [-1.0, f64::NAN, f64::INFINITY, 2e9] {
            assert!(
                RateLimit::new(bad, 10, ClientKey::Peer, m()).is_err(),
                "{bad}"
            );
        }
        assert!(RateLimit::new(5.0, 0, ClientKey::Peer, m()).is_err());
    }
}
