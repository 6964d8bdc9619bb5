//! Fuzzing the request parsers and the solvers behind them through the
//! server: bodies generated from each operation's request schema, with
//! extreme numbers (±1e308, 5e-324, −0, the bounds and just past them) and
//! random mutations into arbitrary JSON. Bounded in time (`FUZZ_SECS`,
//! default 20) and seeded (`FUZZ_SEED`, printed on failure). No answer may
//! be a 5xx other than the deadline's 503, the connection must never break,
//! and a 200 answer may hold `null` only where its schema allows it.

use std::time::{Duration, Instant};

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::{Map, Value, json};

use crate::helpers::spawn_with;

const EXTREMES: [f64; 14] = [
    0.0,
    -0.0,
    1e308,
    -1e308,
    5e-324,
    1e-308,
    1e12,
    -1e12,
    1.000001e12,
    1e-15,
    1e9,
    1.0,
    -1.0,
    0.5,
];

struct Gen<'a> {
    rng: StdRng,
    schemas: &'a Value,
}

impl Gen<'_> {
    fn number(&mut self, schema: &Value) -> f64 {
        let (lo, hi) = (schema["minimum"].as_f64(), schema["maximum"].as_f64());
        match self.rng.random_range(0..4) {
            0 => EXTREMES[self.rng.random_range(0..EXTREMES.len())],
            1 => lo.or(hi).unwrap_or(1.0),
            2 => match (lo, hi) {
                (Some(lo), Some(hi)) => self.rng.random_range(lo.min(hi)..=hi.max(lo)),
                _ => self.rng.random_range(-10.0..10.0),
            },
            _ => self.rng.random_range(0.0..3.0),
        }
    }

    fn arbitrary(&mut self, depth: usize) -> Value {
        match self.rng.random_range(0..if depth > 2 { 5 } else { 7 }) {
            0 => Value::Null,
            1 => json!(self.rng.random_bool(0.5)),
            2 => json!(EXTREMES[self.rng.random_range(0..EXTREMES.len())]),
            3 => json!(self.rng.random_range(-3i64..100_000)),
            4 => json!(["", "x", "hz", "force", "rad_s"][self.rng.random_range(0..5)]),
            5 => Value::Array(
                (0..self.rng.random_range(0..4))
                    .map(|_| self.arbitrary(depth + 1))
                    .collect(),
            ),
            _ => {
                let mut m = Map::new();
                for k in ["hz", "kind", "mass", "values", "start"] {
                    if self.rng.random_bool(0.3) {
                        m.insert(k.into(), self.arbitrary(depth + 1));
                    }
                }
                Value::Object(m)
            }
        }
    }

    /// A value for `schema`; now and then an arbitrary one instead.
    fn value(&mut self, schema: &Value, depth: usize) -> Value {
        if depth > 8 || self.rng.random_bool(0.04) {
            return self.arbitrary(depth);
        }
        let s = resolve(schema, self.schemas).clone();
        for key in ["oneOf", "anyOf"] {
            if let Some(alts) = s[key].as_array() {
                let pick = alts[self.rng.random_range(0..alts.len())].clone();
                return self.value(&pick, depth + 1);
            }
        }
        if let Some(all) = s["allOf"].as_array() {
            let mut out = Map::new();
            for part in all.clone() {
                if let Value::Object(m) = self.value(&part, depth + 1) {
                    out.extend(m);
                }
            }
            return Value::Object(out);
        }
        if let Some(options) = s["enum"].as_array() {
            return options[self.rng.random_range(0..options.len())].clone();
        }
        let types: Vec<&str> = match &s["type"] {
            Value::String(t) => vec![t.as_str()],
            Value::Array(ts) => ts.iter().filter_map(Value::as_str).collect(),
            _ if s.get("properties").is_some() => vec!["object"],
            _ => vec!["number"],
        };
        match types[self.rng.random_range(0..types.len())] {
            "null" => Value::Null,
            "boolean" => json!(self.rng.random_bool(0.5)),
            "string" => json!(["hz", "rad_s", "force", "x"][self.rng.random_range(0..4)]),
            "integer" => {
                let hi = s["maximum"].as_f64().unwrap_or(100.0).min(3000.0) as i64;
                json!(self.rng.random_range(-1..=hi.max(1)))
            }
            "array" => {
                let n = self.rng.random_range(0..6);
                (0..n).map(|_| self.value(&s["items"], depth + 1)).collect()
            }
            "object" => {
                let required: Vec<String> = s["required"]
                    .as_array()
                    .map(|r| {
                        r.iter()
                            .filter_map(|v| v.as_str().map(String::from))
                            .collect()
                    })
                    .unwrap_or_default();
                let mut out = Map::new();
                if let Some(props) = s["properties"].as_object() {
                    for (k, p) in props {
                        if required.contains(k) || self.rng.random_bool(0.5) {
                            out.insert(k.clone(), self.value(p, depth + 1));
                        }
                    }
                }
                Value::Object(out)
            }
            _ => json!(self.number(&s)),
        }
    }
}

/// Whether `schema` allows `null`.
fn nullable(schema: &Value, schemas: &Value) -> bool {
    let s = resolve(schema, schemas);
    match &s["type"] {
        Value::String(t) if t == "null" => return true,
        Value::Array(ts) if ts.iter().any(|t| t == "null") => return true,
        _ => {}
    }
    ["oneOf", "anyOf"].iter().any(|k| {
        s[*k]
            .as_array()
            .is_some_and(|alts| alts.iter().any(|a| nullable(a, schemas)))
    })
}

fn resolve<'a>(schema: &'a Value, schemas: &'a Value) -> &'a Value {
    let mut s = schema;
    for _ in 0..16 {
        match s["$ref"]
            .as_str()
            .and_then(|r| r.strip_prefix("#/components/schemas/"))
        {
            Some(name) => s = &schemas[name],
            None => break,
        }
    }
    s
}

/// The pointer of a `null` in `value` where `schema` does not allow one.
fn misplaced_null(value: &Value, schema: &Value, schemas: &Value, at: &str) -> Option<String> {
    let s = resolve(schema, schemas);
    if value.is_null() {
        return (!nullable(s, schemas) && s != &Value::Null).then(|| at.to_owned());
    }
    let alts: Vec<&Value> = match s["oneOf"].as_array().or_else(|| s["anyOf"].as_array()) {
        // a null must be misplaced under every alternative
        Some(alts) => alts.iter().collect(),
        None => vec![s],
    };
    let mut found = None;
    for alt in alts {
        let alt = resolve(alt, schemas);
        let here = match value {
            Value::Array(items) => items
                .iter()
                .enumerate()
                .find_map(|(i, v)| misplaced_null(v, &alt["items"], schemas, &format!("{at}/{i}"))),
            Value::Object(map) => map.iter().find_map(|(k, v)| {
                let p = &alt["properties"][k];
                (!p.is_null())
                    .then(|| misplaced_null(v, p, schemas, &format!("{at}/{k}")))
                    .flatten()
            }),
            _ => None,
        };
        match here {
            None => return None,
            Some(p) => found = Some(p),
        }
    }
    found
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn generated_and_mutated_requests_never_break_the_service() {
    let secs: f64 = std::env::var("FUZZ_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20.0);
    let seed: u64 = std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH);
            now.map_or(1, |d| d.as_nanos() as u64)
        });
    let app = spawn_with(|c| {
        c.deadline_secs = 1.0;
        c.memory_budget_bytes = 512 << 20;
    })
    .await;
    let doc = serde_json::to_value(vibration_service::api::openapi()).unwrap();
    let schemas = &doc["components"]["schemas"];
    let operations: Vec<(String, Value, Value)> = doc["paths"]
        .as_object()
        .unwrap()
        .iter()
        .filter_map(|(path, item)| {
            let post = item.get("post")?;
            let request = post["requestBody"]["content"]["application/json"]["schema"].clone();
            let answer = post["responses"]["200"]["content"]["application/json"]["schema"].clone();
            Some((path.clone(), request, answer))
        })
        .collect();
    assert!(
        operations.len() >= 17,
        "{} POST operations",
        operations.len()
    );
    let mut generator = Gen {
        rng: StdRng::seed_from_u64(seed),
        schemas,
    };
    let until = Instant::now() + Duration::from_secs_f64(secs);
    let (mut sent, mut ok) = (0, 0);
    while Instant::now() < until {
        let (path, request, answer) = &operations[generator.rng.random_range(0..operations.len())];
        let body = generator.value(request, 0);
        let a = app.post(path, &body).await;
        sent += 1;
        let status = a.status.as_u16();
        assert!(
            matches!(status, 200 | 400 | 413 | 415 | 422 | 503),
            "FUZZ_SEED={seed}: unexpected status\n{a}"
        );
        if status == 503 {
            assert_eq!(
                a.json()["type"],
                "urn:vibration-service:problem:deadline-exceeded",
                "FUZZ_SEED={seed}\n{a}"
            );
        }
        if status == 200 {
            ok += 1;
            if let Some(at) = misplaced_null(&a.json(), answer, schemas, "") {
                panic!("FUZZ_SEED={seed}: null at {at}, where the schema wants a value\n{a}");
            }
        }
    }
    eprintln!("fuzz: {sent} requests ({ok} answered 200) in {secs} s, FUZZ_SEED={seed}");
    assert!(sent > 50, "only {sent} requests in {secs} s");
}

#[test]
fn a_null_is_caught_where_a_number_belongs_and_let_be_where_documented() {
    let doc = serde_json::to_value(vibration_service::api::openapi()).unwrap();
    let schemas = &doc["components"]["schemas"];
    let answer = json!({"$ref": "#/components/schemas/PropertiesResponse"});
    let documented = json!({"damping_ratio": 0.1, "mass": null, "peak": null});
    assert_eq!(misplaced_null(&documented, &answer, schemas, ""), None);
    let wrong = json!({"damping_ratio": null, "mass": null});
    assert_eq!(
        misplaced_null(&wrong, &answer, schemas, "").as_deref(),
        Some("/damping_ratio")
    );
    let nested = json!({"natural_frequency": {"rad_s": null, "hz": 1.0}});
    assert_eq!(
        misplaced_null(&nested, &answer, schemas, "").as_deref(),
        Some("/natural_frequency/rad_s")
    );
}
