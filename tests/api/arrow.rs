//! Arrow IPC answers and request bodies: each columnar answer read with
//! arrow-rs holds the same numbers as the JSON answer to the same request
//! (its independent truth here), with the units and the rest of the answer
//! in the metadata; Arrow request bodies give the answers of their JSON
//! twins, and bad ones are refused with the column named.

use std::sync::Arc;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, UInt64Type};
use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch};
use arrow_schema::{Field, Schema};
use serde_json::{Value, json};

use crate::helpers::{Answer, TestApp, spawn_app, spawn_with};

const ARROW: &str = "application/vnd.apache.arrow.stream";

/// A read Arrow answer: its columns by name, their units and pointers, and
/// the rest.
struct Columns {
    names: Vec<String>,
    units: Vec<Option<String>>,
    pointers: Vec<Option<String>>,
    batch: RecordBatch,
    rest: Value,
}

impl Columns {
    fn of(answer: &Answer) -> Self {
        assert_eq!(answer.status, 200, "{answer}");
        assert_eq!(answer.header("content-type"), ARROW, "{answer}");
        let reader =
            arrow_ipc::reader::StreamReader::try_new(std::io::Cursor::new(&answer.bytes), None)
                .unwrap_or_else(|e| panic!("{e}: not an Arrow stream\n{answer}"));
        let schema = reader.schema();
        let batches: Vec<RecordBatch> = reader.map(|b| b.unwrap()).collect();
        let batch = arrow_select_concat(&schema, &batches);
        let rest = serde_json::from_str(&schema.metadata()["vibration.answer"]).unwrap();
        Self {
            names: schema.fields().iter().map(|f| f.name().clone()).collect(),
            units: schema
                .fields()
                .iter()
                .map(|f| f.metadata().get("unit").cloned())
                .collect(),
            pointers: schema
                .fields()
                .iter()
                .map(|f| f.metadata().get("pointer").cloned())
                .collect(),
            batch,
            rest,
        }
    }

    fn index(&self, name: &str) -> usize {
        self.names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.names))
    }

    /// A float column as JSON values (null for a null entry).
    fn json(&self, name: &str) -> Value {
        let a = self
            .batch
            .column(self.index(name))
            .as_primitive::<Float64Type>();
        Value::Array(
            (0..a.len())
                .map(|k| {
                    if a.is_null(k) {
                        Value::Null
                    } else {
                        json!(a.value(k))
                    }
                })
                .collect(),
        )
    }

    fn unit(&self, name: &str) -> Option<&str> {
        self.units[self.index(name)].as_deref()
    }

    /// The rest with each column put back at its pointer: the JSON answer.
    fn rebuilt(&self) -> Value {
        let mut out = self.rest.clone();
        for (name, pointer) in self.names.iter().zip(&self.pointers) {
            if let Some(p) = pointer {
                set(&mut out, p, self.json(name));
            }
        }
        out
    }
}

/// Sets the value at a JSON pointer, making objects (or, before an index,
/// arrays) on the way where there is nothing or null.
fn set(at: &mut Value, pointer: &str, value: Value) {
    let tokens: Vec<&str> = pointer.split('/').skip(1).collect();
    let mut at = at;
    for (k, token) in tokens.iter().enumerate() {
        let fresh = match tokens.get(k + 1) {
            Some(t) if t.parse::<usize>().is_ok() => json!([]),
            Some(_) => json!({}),
            None => Value::Null,
        };
        if at.is_null() {
            *at = if token.parse::<usize>().is_ok() {
                json!([])
            } else {
                json!({})
            };
        }
        at = match at {
            Value::Array(items) => {
                let i: usize = token.parse().unwrap();
                if i == items.len() {
                    items.push(fresh);
                }
                &mut items[i]
            }
            Value::Object(map) => map.entry(token.to_string()).or_insert(fresh),
            other => panic!("{pointer}: {other} on the way"),
        };
    }
    *at = value;
}

/// The answer's one batch (the service writes one).
fn arrow_select_concat(schema: &Arc<Schema>, batches: &[RecordBatch]) -> RecordBatch {
    assert!(batches.len() <= 1, "{} batches", batches.len());
    batches
        .first()
        .cloned()
        .unwrap_or_else(|| RecordBatch::new_empty(schema.clone()))
}

fn example(id: &str) -> Value {
    let path = format!("{}/examples/requests/{id}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The JSON and the Arrow answers to one request.
async fn both(app: &TestApp, path: &str, body: &Value) -> (Value, Columns) {
    let json = app.post(path, body).await.expect(200);
    let arrow = app.post_with(path, body, &[("accept", ARROW)]).await;
    let cols = Columns::of(&arrow);
    assert_eq!(
        cols.rebuilt(),
        json,
        "the Arrow answer of {path} rebuilt\n{arrow}"
    );
    (json, cols)
}

#[tokio::test]
async fn sdof_series_are_the_json_series_with_units() {
    let app = spawn_app().await;
    let (json, cols) = both(
        &app,
        "/v1/sdof/free-response",
        &example("sdof_free_response"),
    )
    .await;
    for (name, unit) in [
        ("time_s", "s"),
        ("displacement", "m"),
        ("velocity", "m/s"),
        ("acceleration", "m/s²"),
    ] {
        assert_eq!(cols.json(name), json[name], "{name}");
        assert_eq!(cols.unit(name), Some(unit), "{name}");
        assert_eq!(cols.rest[name], json!([]), "{name} left in the rest");
    }
    assert_eq!(cols.rest["natural_frequency"], json["natural_frequency"]);
    assert_eq!(cols.rest["regime"], json["regime"]);

    let mut forced = example("sdof_forced_response");
    forced["time"] = json!({"start": 0, "end": 1, "samples": 50});
    let (json, cols) = both(&app, "/v1/sdof/forced-response", &forced).await;
    for name in [
        "time_s",
        "displacement",
        "steady_displacement",
        "transient_displacement",
    ] {
        assert_eq!(cols.json(name), json[name], "{name}");
        assert!(cols.rest.get(name).is_none(), "{name} left in the rest");
    }
    assert_eq!(cols.rest["steady_state"], json["steady_state"]);
}

#[tokio::test]
async fn sweeps_keep_their_nulls_and_extrema() {
    let app = spawn_app().await;
    let (json, cols) = both(&app, "/v1/mdof/sweep", &example("mdof_sweep")).await;
    assert_eq!(cols.json("frequency_hz"), json["frequency_hz"]);
    for r in json["responses"].as_array().unwrap() {
        let d = &r["dof"];
        assert_eq!(cols.json(&format!("amplitude_dof{d}")), r["amplitude"]);
        assert_eq!(cols.json(&format!("phase_rad_dof{d}")), r["phase_rad"]);
        assert_eq!(cols.unit(&format!("phase_rad_dof{d}")), Some("rad"));
    }
    assert_eq!(cols.rest["resonances"], json["resonances"]);
    assert_eq!(cols.rest["method"], json["method"]);

    // an undamped SDOF driven at ωn: a null in the column, as in the JSON
    let body = json!({
        "system": {"mass": 1, "stiffness": 1},
        "excitation": {"kind": "force", "amplitude": 1},
        "frequencies": {"unit": "rad_s", "values": [0.5, 1.0, 2.0]},
        "quantity": "velocity"
    });
    let (json, cols) = both(&app, "/v1/sdof/sweep", &body).await;
    assert!(json["amplitude"][1].is_null(), "{json}");
    assert_eq!(cols.json("amplitude"), json["amplitude"]);
    assert_eq!(cols.unit("amplitude"), Some("m/s"));
    assert_eq!(cols.unit("frequency_ratio"), None);
}

#[tokio::test]
async fn mode_shapes_are_columns_over_the_dofs() {
    let app = spawn_app().await;
    let mut body = example("modal");
    body["model"]["springs"][0]["damping"] = json!(0.1);
    let (json, cols) = both(&app, "/v1/modal", &body).await;
    let n = json["dof_count"].as_u64().unwrap() as usize;
    let dof = cols
        .batch
        .column(cols.index("dof"))
        .as_primitive::<UInt64Type>();
    assert_eq!(dof.values().to_vec(), (0..n as u64).collect::<Vec<_>>());
    for m in json["modes"].as_array().unwrap() {
        assert_eq!(cols.json(&format!("shape_mode{}", m["index"])), m["shape"]);
    }
    let damped = json["damped_modes"].as_array().unwrap();
    assert!(!damped.is_empty(), "{json}");
    for m in damped {
        let i = &m["index"];
        assert_eq!(cols.json(&format!("shape_re_damped{i}")), m["shape"]["re"]);
        assert_eq!(cols.json(&format!("shape_im_damped{i}")), m["shape"]["im"]);
    }
    assert_eq!(
        cols.rest["modes"][0]["eigenvalue"],
        json["modes"][0]["eigenvalue"]
    );
    assert!(cols.rest["modes"][0].get("shape").is_none());

    // without shapes: no rows, the modes in the metadata
    body["shapes"] = json!(false);
    let (json, cols) = both(&app, "/v1/modal", &body).await;
    assert_eq!((cols.names.len(), cols.batch.num_rows()), (0, 0));
    assert_eq!(cols.rest, json);
}

#[tokio::test]
async fn mdof_time_series_follow_the_outputs_and_quantities() {
    let app = spawn_app().await;
    let mut body = example("mdof_free_response");
    body["outputs"] = json!([1]);
    body["quantities"] = json!(["velocity"]);
    let (json, cols) = both(&app, "/v1/mdof/free-response", &body).await;
    assert_eq!(cols.names, ["time_s", "velocity_dof1"]);
    assert_eq!(cols.json("velocity_dof1"), json["velocity"][0]);
    assert_eq!(cols.rest["dofs"], json!([1]));

    let mut forced = example("mdof_forced_response");
    forced["time"] = json!({"start": 0, "end": 2, "samples": 20});
    let (json, cols) = both(&app, "/v1/mdof/forced-response", &forced).await;
    for (k, d) in json["dofs"].as_array().unwrap().iter().enumerate() {
        let name = format!("displacement_dof{}", d["dof"]);
        assert_eq!(cols.json(&name), json["displacement_series"][k]);
    }
    assert_eq!(cols.rest["displacement"], json["displacement"]);
}

#[tokio::test]
async fn identification_results_come_as_columns() {
    let app = spawn_app().await;
    let mut frf = example("identify_frf");
    frf["reconstruct"] = json!(true);
    let (json, cols) = both(&app, "/v1/identify/frf", &frf).await;
    assert_eq!(cols.json("frequency"), json["fit"]["frequency"]);
    for (j, r) in json["fit"]["responses"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        assert_eq!(cols.json(&format!("re_response{j}")), r["re"]);
        assert_eq!(cols.json(&format!("im_response{j}")), r["im"]);
    }
    assert_eq!(cols.rest["modes"], json["modes"]);

    let (json, cols) = both(
        &app,
        "/v1/identify/free-decay",
        &example("identify_free_decay"),
    )
    .await;
    let peaks = json["peaks"].as_array().unwrap();
    let times: Vec<Value> = peaks.iter().map(|p| p["time_s"].clone()).collect();
    assert_eq!(cols.json("peak_time_s"), Value::Array(times));
    assert_eq!(cols.rest["damping_ratio"], json["damping_ratio"]);
}

#[tokio::test]
async fn csv_comes_from_the_same_columns_and_406_lists_arrow() {
    let app = spawn_app().await;
    let csv = app
        .post_with("/v1/modal", &example("modal"), &[("accept", "text/csv")])
        .await;
    assert_eq!(csv.status, 200, "{csv}");
    assert!(
        csv.text.starts_with("dof,shape_mode1,shape_mode2\r\n0,"),
        "{csv}"
    );
    let refused = app
        .post_with("/v1/modal", &example("modal"), &[("accept", "image/png")])
        .await;
    let problem = refused.expect_problem(406, None);
    let detail = problem["detail"].as_str().unwrap();
    assert!(
        detail.contains(ARROW) && detail.contains("image/svg+xml"),
        "{detail}"
    );
}

/// An Arrow request body: the columns at their pointers, the rest as JSON.
fn arrow_body(columns: Vec<(&str, ArrayRef)>, rest: &Value) -> Vec<u8> {
    let fields: Vec<Field> = columns
        .iter()
        .map(|(n, a)| Field::new(*n, a.data_type().clone(), true))
        .collect();
    let metadata =
        std::collections::HashMap::from([("vibration.request".to_owned(), rest.to_string())]);
    let schema = Arc::new(Schema::new_with_metadata(fields, metadata));
    let batch =
        RecordBatch::try_new(schema.clone(), columns.into_iter().map(|c| c.1).collect()).unwrap();
    let mut w = arrow_ipc::writer::StreamWriter::try_new(Vec::new(), &schema).unwrap();
    w.write(&batch).unwrap();
    w.finish().unwrap();
    w.into_inner().unwrap()
}

fn floats(v: &Value) -> ArrayRef {
    let xs: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    Arc::new(Float64Array::from(xs))
}

#[tokio::test]
async fn arrow_request_bodies_answer_like_their_json_twins() {
    let app = spawn_app().await;
    let json_body = example("signal_features");
    let mut rest = json_body.clone();
    let values = rest["signal"]
        .as_object_mut()
        .unwrap()
        .remove("values")
        .unwrap();
    let bytes = arrow_body(vec![("/signal/values", floats(&values))], &rest);
    let from_arrow = app
        .post_raw("/v1/signal/features", ARROW, bytes)
        .await
        .expect(200);
    let from_json = app
        .post("/v1/signal/features", &json_body)
        .await
        .expect(200);
    assert_eq!(from_arrow, from_json);

    // FRFs, one column per part of each response
    let frf = example("identify_frf");
    let mut rest = frf.clone();
    let responses = rest["frf"]
        .as_object_mut()
        .unwrap()
        .remove("responses")
        .unwrap();
    let frequency = rest["frf"]
        .as_object_mut()
        .unwrap()
        .remove("frequency")
        .unwrap();
    let mut columns = vec![("/frf/frequency".to_owned(), floats(&frequency))];
    for (j, r) in responses.as_array().unwrap().iter().enumerate() {
        columns.push((format!("/frf/responses/{j}/re"), floats(&r["re"])));
        columns.push((format!("/frf/responses/{j}/im"), floats(&r["im"])));
    }
    let columns = columns
        .iter()
        .map(|(n, a)| (n.as_str(), a.clone()))
        .collect();
    let answer = app
        .post_raw("/v1/identify/frf", ARROW, arrow_body(columns, &rest))
        .await
        .expect(200);
    assert_eq!(answer, app.post("/v1/identify/frf", &frf).await.expect(200));

    // a record for a spectrum
    let shock = example("spectrum_shock");
    let mut rest = shock.clone();
    let values = rest["record"]
        .as_object_mut()
        .unwrap()
        .remove("values")
        .unwrap();
    let answer = app
        .post_raw(
            "/v1/spectrum/shock",
            ARROW,
            arrow_body(vec![("/record/values", floats(&values))], &rest),
        )
        .await
        .expect(200);
    assert_eq!(
        answer,
        app.post("/v1/spectrum/shock", &shock).await.expect(200)
    );

    // a load record for a time response, on one DOF and on many
    let values: Vec<f64> = (0..500).map(|k| (k as f64 * 0.05).sin()).collect();
    for (path, rest) in [
        (
            "/v1/sdof/response",
            json!({"system": {"mass": 1, "stiffness": 400, "damping": 2},
                   "load": {"kind": "record", "sample_rate": {"hz": 100}}}),
        ),
        (
            "/v1/mdof/response",
            json!({"model": {"masses": [1, 2], "springs": [{"dofs": [0], "stiffness": 400, "damping": 1},
                                                           {"dofs": [0, 1], "stiffness": 200}]},
                   "distribution": [1, 0],
                   "load": {"kind": "record", "sample_rate": {"hz": 100}}}),
        ),
    ] {
        let mut whole = rest.clone();
        whole["load"]["values"] = json!(values);
        let column = floats(&json!(values));
        let answer = app
            .post_raw(
                path,
                ARROW,
                arrow_body(vec![("/load/values", column)], &rest),
            )
            .await
            .expect(200);
        assert_eq!(answer, app.post(path, &whole).await.expect(200), "{path}");
    }
}

#[tokio::test]
async fn spectra_are_columns_over_the_oscillators() {
    let app = spawn_app().await;
    let (json, cols) = both(&app, "/v1/spectrum/response", &example("spectrum_response")).await;
    assert_eq!(cols.names[..2], ["period_s", "frequency_hz"]);
    assert_eq!(
        cols.json("pseudo_acceleration_spectrum1"),
        json["spectra"][1]["pseudo_acceleration"]
    );
    assert_eq!(cols.unit("displacement_spectrum0"), Some("m"));
    let (json, cols) = both(&app, "/v1/spectrum/shock", &example("spectrum_shock")).await;
    assert_eq!(cols.json("maximax"), json["maximax"]);
    assert_eq!(cols.unit("pseudo_velocity"), Some("m/s"));
    let (json, cols) = both(&app, "/v1/random/response", &example("random_response")).await;
    assert_eq!(
        cols.json("acceleration_psd_dof0"),
        json["acceleration_psd"][0]
    );
    assert_eq!(cols.unit("displacement_psd_dof0"), Some("m²/Hz"));
}

#[tokio::test]
async fn bad_arrow_bodies_are_refused_with_what_is_wrong() {
    let app = spawn_with(|c| {
        c.max_arrow_body_bytes = 4096;
        c.max_body_bytes = 3000;
    })
    .await;
    let rest = json!({"signal": {"sample_rate_hz": 100}});
    // a rule of the JSON body, at the column's pointer
    let short = arrow_body(vec![("/signal/values", floats(&json!([1.0])))], &rest);
    app.post_raw("/v1/signal/features", ARROW, short)
        .await
        .expect_problem(422, Some("/signal/values"));
    // a column that is not a pointer, or clashes with the JSON part
    let values = floats(&json!([1.0, 2.0, 3.0, 4.0]));
    for (name, pointer) in [
        ("values", "values"),
        ("/signal/sample_rate_hz", "/signal/sample_rate_hz"),
    ] {
        let body = arrow_body(vec![(name, values.clone())], &rest);
        app.post_raw("/v1/signal/features", ARROW, body)
            .await
            .expect_problem(422, Some(pointer));
    }
    // not a stream; too large (its own limit, named); not offered here
    let junk = app
        .post_raw("/v1/signal/features", ARROW, b"not arrow".to_vec())
        .await;
    junk.expect_problem(400, None);
    let long = floats(&json!(vec![1.0; 1000]));
    let big = app
        .post_raw(
            "/v1/signal/features",
            ARROW,
            arrow_body(vec![("/signal/values", long)], &rest),
        )
        .await;
    let problem = big.expect_problem(413, None);
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("--max-arrow-body-bytes"),
        "{big}"
    );
    let elsewhere = arrow_body(vec![("/signal/values", values)], &rest);
    app.post_raw("/v1/mdof/sweep", ARROW, elsewhere)
        .await
        .expect_problem(415, None);
    // where Arrow is not taken, an Arrow body gets the JSON limit, not its own
    let long = floats(&json!(vec![1.0; 1000]));
    let body = arrow_body(vec![("/signal/values", long)], &rest);
    let big = app.post_raw("/v1/mdof/sweep", ARROW, body).await;
    let problem = big.expect_problem(413, None);
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("--max-body-bytes"),
        "{big}"
    );
}

#[tokio::test]
async fn forces_per_dof_come_as_one_column_each() {
    let app = spawn_app().await;
    let rest = json!({"model": {"masses": [1, 2], "springs": [{"dofs": [0], "stiffness": 400, "damping": 1},
                                                               {"dofs": [0, 1], "stiffness": 200}]},
                      "forces": {"sample_rate": {"hz": 100}, "dofs": [1, 0]}});
    let a: Vec<f64> = (0..50).map(|k| (k as f64 * 0.3).sin()).collect();
    let b: Vec<f64> = (0..50).map(|k| if k < 10 { 1.0 } else { 0.0 }).collect();
    let mut whole = rest.clone();
    whole["forces"]["values"] = json!([a.clone(), b.clone()]);
    let answer = app
        .post_raw(
            "/v1/mdof/response",
            ARROW,
            arrow_body(
                vec![
                    ("/forces/values/0", floats(&json!(a))),
                    ("/forces/values/1", floats(&json!(b))),
                ],
                &rest,
            ),
        )
        .await
        .expect(200);
    assert_eq!(
        answer,
        app.post("/v1/mdof/response", &whole).await.expect(200)
    );
}

/// A large lumped model as columns of lists, each of its own length in one
/// row (600 masses, 601 springs, a null `j` for the ground), gives the
/// answer of its JSON twin, the spring table (itself the list of springs,
/// `modal::a_spring_table_is_its_list_of_springs`).
#[tokio::test]
async fn a_model_comes_as_list_columns_of_its_own_lengths() {
    use arrow_array::ListArray;
    use arrow_array::types::Int64Type;
    let app = spawn_app().await;
    let n = 600;
    let masses: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64 / 7.0).collect();
    let ks: Vec<f64> = (0..=n).map(|i| 1.0 + (i % 3) as f64).collect();
    let model = crate::modal::spring_table(&crate::mdof::chain(&masses, &ks, 0.0));
    let whole = json!({"model": model, "modes": 4});
    let ints = |v: &Value| -> ArrayRef {
        let row: Vec<Option<i64>> = v.as_array().unwrap().iter().map(Value::as_i64).collect();
        Arc::new(ListArray::from_iter_primitive::<Int64Type, _, _>([Some(
            row,
        )]))
    };
    let reals = |v: &Value| -> ArrayRef {
        let row: Vec<Option<f64>> = v.as_array().unwrap().iter().map(Value::as_f64).collect();
        Arc::new(ListArray::from_iter_primitive::<Float64Type, _, _>([Some(
            row,
        )]))
    };
    let springs = &model["springs"];
    let body = arrow_body(
        vec![
            ("/model/masses", reals(&model["masses"])),
            ("/model/springs/i", ints(&springs["i"])),
            ("/model/springs/j", ints(&springs["j"])),
            ("/model/springs/stiffness", reals(&springs["stiffness"])),
        ],
        &json!({"modes": 4, "model": {"springs": {"damping": springs["damping"]}}}),
    );
    let answer = app.post_raw("/v1/modal", ARROW, body).await.expect(200);
    assert_eq!(answer["method"], "sparse shift-invert Lanczos");
    assert_eq!(answer, app.post("/v1/modal", &whole).await.expect(200));
}
