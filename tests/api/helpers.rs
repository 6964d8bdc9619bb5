//! `spawn_app()` and request helpers. A failed expectation prints the
//! request and the whole response, so a CI log is enough to debug it.
//! `TEST_LOG=1` (or a log filter: `TEST_LOG=debug`) also shows the log of
//! the server and its workers on stderr; without it they are silent.

use std::net::SocketAddr;

use reqwest::StatusCode;
use reqwest::header::HeaderMap;
use serde_json::Value;
use vibration_service::config::{LogFormat, ServeConfig};
use vibration_service::startup::Application;
use vibration_service::telemetry;

/// A running server and a client for it.
pub struct TestApp {
    pub addr: SocketAddr,
    /// The --metrics-bind listener's address, if configured.
    pub metrics_addr: Option<SocketAddr>,
    pub client: reqwest::Client,
}

/// An answer, kept whole for error messages.
pub struct Answer {
    pub what: String,
    pub status: StatusCode,
    pub headers: HeaderMap,
    pub text: String,
    /// The body as sent (for binary answers: Arrow, gzip).
    pub bytes: Vec<u8>,
}

impl Answer {
    /// The body as JSON (panics with the whole answer if it is not).
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.text).unwrap_or_else(|e| panic!("{e}: body is not JSON\n{self}"))
    }

    /// Asserts the status, printing everything on failure; returns the JSON body.
    pub fn expect(&self, status: u16) -> Value {
        assert_eq!(self.status.as_u16(), status, "unexpected status\n{self}");
        if self.text.is_empty() {
            Value::Null
        } else {
            self.json()
        }
    }

    /// Asserts a problem answer of `status` whose `errors` contain `pointer`.
    pub fn expect_problem(&self, status: u16, pointer: Option<&str>) -> Value {
        let body = self.expect(status);
        let ct = self.header("content-type");
        assert_eq!(
            ct, "application/problem+json",
            "problem content type\n{self}"
        );
        for key in ["type", "title", "status", "detail", "errors"] {
            assert!(body.get(key).is_some(), "problem without `{key}`\n{self}");
        }
        assert_eq!(body["status"], status, "{self}");
        if let Some(p) = pointer {
            let pointers: Vec<&str> = body["errors"]
                .as_array()
                .unwrap()
                .iter()
                .filter_map(|e| e["pointer"].as_str())
                .collect();
            assert!(
                pointers.contains(&p),
                "expected pointer {p}, got {pointers:?}\n{self}"
            );
        }
        body
    }

    pub fn header(&self, name: &str) -> String {
        self.headers
            .get(name)
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_owned()
    }
}

impl std::fmt::Display for Answer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let what: String = self.what.chars().take(2000).collect();
        let cut = if self.what.len() > what.len() {
            " …(cut)"
        } else {
            ""
        };
        writeln!(f, "--- request: {what}{cut}")?;
        writeln!(f, "--- status: {}", self.status)?;
        for (k, v) in &self.headers {
            writeln!(f, "{k}: {}", v.to_str().unwrap_or("?"))?;
        }
        let shown: String = self.text.chars().take(4000).collect();
        writeln!(f, "--- body ({} bytes):\n{shown}", self.text.len())
    }
}

/// Starts the server with the default configuration on 127.0.0.1:0.
pub async fn spawn_app() -> TestApp {
    spawn_with(|_| {}).await
}

/// The log filter of the spawned servers: `TEST_LOG`'s (`1` or empty:
/// `info`), whose log the first server sets up for the whole test binary;
/// `off` without it.
fn test_log() -> String {
    let Ok(filter) = std::env::var("TEST_LOG") else {
        return "off".into();
    };
    let filter = match filter.as_str() {
        "" | "1" | "true" => "info".to_owned(),
        other => other.to_owned(),
    };
    telemetry::init(LogFormat::Text, &filter);
    filter
}

/// Starts the server after `tweak` has changed the configuration.
pub async fn spawn_with(tweak: impl FnOnce(&mut ServeConfig)) -> TestApp {
    let mut config = ServeConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        worker_exe: Some(env!("CARGO_BIN_EXE_vibration-service").into()),
        log: test_log(),
        ..Default::default()
    };
    tweak(&mut config);
    let app = Application::build(&config).await.expect("bind");
    let addr = app.local_addr().unwrap();
    let metrics_addr = app.metrics_addr();
    tokio::spawn(app.run_until_stopped());
    TestApp {
        addr,
        metrics_addr,
        client: reqwest::Client::new(),
    }
}

impl TestApp {
    pub fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.addr)
    }

    async fn answer(what: String, res: reqwest::Response) -> Answer {
        let status = res.status();
        let headers = res.headers().clone();
        let bytes = res.bytes().await.map(|b| b.to_vec()).unwrap_or_default();
        let text = String::from_utf8_lossy(&bytes).into_owned();
        Answer {
            what,
            status,
            headers,
            text,
            bytes,
        }
    }

    /// POST a JSON body.
    pub async fn post(&self, path: &str, body: &Value) -> Answer {
        self.post_with(path, body, &[]).await
    }

    /// POST a JSON body with extra headers.
    pub async fn post_with(&self, path: &str, body: &Value, headers: &[(&str, &str)]) -> Answer {
        let mut req = self.client.post(self.url(path)).json(body);
        for (k, v) in headers {
            req = req.header(*k, *v);
        }
        let res = req.send().await.expect("request failed");
        Self::answer(format!("POST {path} {headers:?}\n{body}"), res).await
    }

    /// POST raw bytes with a content type.
    pub async fn post_raw(&self, path: &str, content_type: &str, body: Vec<u8>) -> Answer {
        let shown = String::from_utf8_lossy(&body[..body.len().min(300)]).into_owned();
        let res = self
            .client
            .post(self.url(path))
            .header("content-type", content_type)
            .body(body)
            .send()
            .await
            .expect("request failed");
        Self::answer(format!("POST {path} ({content_type})\n{shown}"), res).await
    }

    /// GET a path.
    pub async fn get(&self, path: &str) -> Answer {
        let res = self
            .client
            .get(self.url(path))
            .send()
            .await
            .expect("request failed");
        Self::answer(format!("GET {path}"), res).await
    }

    /// Any method.
    pub async fn request(
        &self,
        method: reqwest::Method,
        path: &str,
        headers: &[(&str, &str)],
    ) -> Answer {
        let mut req = self.client.request(method.clone(), self.url(path));
        for (k, v) in headers {
            req = req.header(*k, *v);
        }
        let res = req.send().await.expect("request failed");
        Self::answer(format!("{method} {path} {headers:?}"), res).await
    }
}

/// A JSON array of numbers as a Vec.
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("not a number: {x}")))
        .collect()
}

/// Asserts |a − b| ≤ tol·max(1, |b|), naming `what`.
#[track_caller]
pub fn close(what: &str, a: f64, b: f64, tol: f64) {
    assert!(
        (a - b).abs() <= tol * b.abs().max(1.0),
        "{what}: got {a}, expected {b} (tolerance {tol})"
    );
}

/// Classical RK4 integration of ẍ = f(t, x, ẋ) from (x0, v0) at t = 0 to
/// `t_end` with `steps` steps: the independent reference of the time tests.
pub fn rk4(
    f: impl Fn(f64, f64, f64) -> f64,
    x0: f64,
    v0: f64,
    t_end: f64,
    steps: usize,
) -> (f64, f64) {
    let h = t_end / steps as f64;
    let (mut x, mut v) = (x0, v0);
    for i in 0..steps {
        let t = i as f64 * h;
        let (k1x, k1v) = (v, f(t, x, v));
        let (k2x, k2v) = (
            v + 0.5 * h * k1v,
            f(t + 0.5 * h, x + 0.5 * h * k1x, v + 0.5 * h * k1v),
        );
        let (k3x, k3v) = (
            v + 0.5 * h * k2v,
            f(t + 0.5 * h, x + 0.5 * h * k2x, v + 0.5 * h * k2v),
        );
        let (k4x, k4v) = (v + h * k3v, f(t + h, x + h * k3x, v + h * k3v));
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    (x, v)
}
