//! The reader on datasets as pyuff 2.5 writes them (the two below are its
//! output, byte for byte: a complex FRF on an even abscissa, a real force
//! record on an uneven one), and the layouts' placements and refusals.

use super::*;
use serde_json::json;

/// An accelerance FRF, response node 2 direction 3, reference node 1
/// direction 3, at 10, 10.5 and 11 Hz.
const FRF: &str = "    -1
    58                                                                          
frf                                                                             
NONE                                                                            
NONE                                                                            
NONE                                                                            
NONE                                                                            
    4         0    0         0       NONE         2   3       NONE         1   3
         6         3         1  1.00000e+01  5.00000e-01  0.00000e+00
        18    0    0    0 NONE                 NONE                
        12    0    0    0 NONE                 NONE                
        13    0    0    0 NONE                 NONE                
         0    0    0    0 NONE                 NONE                
   1.00000000000e+00   2.00000000000e+00 -3.50000000000e-100  -4.00000000000e+00
   5.00000000000e+07   2.50000000000e-01
    -1
";

/// An excitation force record at uneven instants.
const FORCE: &str = "    -1
    58                                                                          
force                                                                           
NONE                                                                            
NONE                                                                            
NONE                                                                            
NONE                                                                            
    1         0    0         0       NONE         3   1       NONE         0   0
         4         5         0  0.00000e+00  0.00000e+00  0.00000e+00
        17    0    0    0 NONE                 NONE                
        13    0    0    0 NONE                 NONE                
         0    0    0    0 NONE                 NONE                
         0    0    0    0 NONE                 NONE                
  0.00000e+00   5.00000000000e-01  1.00000e-01  -1.25000000000e+00
  2.50000e-01   2.00000000000e+00  3.00000e-01   3.00000000000e+00
  5.00000e-01  -4.00000000000e+00
    -1
";

/// A real response record, even at 0.5 s, of `ordinate` type.
fn record(ordinate: u32, values: &[f64]) -> String {
    let data: Vec<String> = values.iter().map(|v| format!("{v:20.11e}")).collect();
    format!(
        "    -1\n    58\nr\nNONE\nNONE\nNONE\nNONE\n\
         {:5}{:10}{:5}{:10} {:>10}{:10}{:4} {:>10}{:10}{:4}\n\
         {:10}{:10}{:10}{:13.5e}{:13.5e}{:13.5e}\n\
         {:10}    0    0    0 NONE NONE\n{:10}    0    0    0 NONE NONE\n\
         {:10}    0    0    0 NONE NONE\n{:10}    0    0    0 NONE NONE\n{}\n    -1\n",
        1,
        0,
        0,
        0,
        "NONE",
        4,
        2,
        "NONE",
        0,
        0,
        4,
        values.len(),
        1,
        0.0,
        0.5,
        0.0,
        17,
        ordinate,
        0,
        0,
        data.join("")
    )
}

fn text_of(error: ApiError) -> String {
    format!("{error:?}")
}

#[test]
fn pyuffs_datasets_are_read_field_by_field() {
    let (body, functions) = read(format!("{FRF}{FORCE}").as_bytes()).unwrap();
    assert_eq!(body, json!({}));
    assert_eq!(
        functions[0],
        Function {
            line: 2,
            kind: 4,
            response: (2, 3),
            reference: (1, 3),
            ordinate: 12,
            abscissa: Abscissa::Even {
                start: 10.0,
                step: 0.5
            },
            values: Values::Complex(vec![1.0, -3.5e-100, 5e7], vec![2.0, -4.0, 0.25]),
        }
    );
    assert_eq!(
        functions[1],
        Function {
            line: 18,
            kind: 1,
            response: (3, 1),
            reference: (0, 0),
            ordinate: 13,
            abscissa: Abscissa::Uneven(vec![0.0, 0.1, 0.25, 0.3, 0.5]),
            values: Values::Real(vec![0.5, -1.25, 2.0, 3.0, -4.0]),
        }
    );
}

#[test]
fn touching_fortran_fields_are_split_at_their_signs() {
    let mut out = Vec::new();
    numbers(" 1.5e+00-2.0E-100-3.25D+01 4. -5.", 1, &mut out).unwrap();
    assert_eq!(out, vec![1.5, -2.0e-100, -32.5, 4.0, -5.0]);
    for bad in ["1.0e+00x", "nan", "1e999", "--1"] {
        assert!(numbers(bad, 7, &mut Vec::new()).is_err(), "{bad}");
    }
}

#[test]
fn frfs_take_the_shape_of_identify_frf() {
    let two = format!(
        "# request: {{\"modes\": 1}}\n{FRF}{}",
        FRF.replace("2   3", "5   1")
    );
    let body = decode_request(two.as_bytes(), Layout::Frf { at: "/frf" }).unwrap();
    let response = json!({"re": [1.0, -3.5e-100, 5e7], "im": [2.0, -4.0, 0.25]});
    assert_eq!(
        body,
        json!({"modes": 1, "frf": {"unit": "hz", "quantity": "acceleration",
               "frequency": [10.0, 10.5, 11.0], "responses": [response, response]}})
    );
}

#[test]
fn records_split_forces_from_responses_with_their_rate_and_quantity() {
    let file = format!("{}{}", record(13, &[1.0, 2.0]), record(12, &[3.0, 4.0]));
    let layout = Layout::Records {
        inputs: Some("/inputs"),
        outputs: "/outputs",
        quantity: Some("quantity"),
    };
    let body = decode_request(file.as_bytes(), layout).unwrap();
    assert_eq!(
        body,
        json!({"inputs": [[1.0, 2.0]], "outputs": [[3.0, 4.0]],
               "sample_rate": {"hz": 2.0}, "quantity": "acceleration"})
    );
    let given = format!(
        "# request: {{\"quantity\": \"velocity\", \"sample_rate\": {{\"hz\": 4}}}}\n{file}"
    );
    let body = decode_request(given.as_bytes(), layout).unwrap();
    assert_eq!(body["quantity"], "velocity");
    assert_eq!(body["sample_rate"], json!({"hz": 4}));
    let uneven = decode_request(FORCE.as_bytes(), layout).unwrap();
    assert_eq!(uneven["time_s"], json!([0.0, 0.1, 0.25, 0.3, 0.5]));
}

#[test]
fn a_single_record_takes_its_rate_or_its_instants() {
    let layout = Layout::Record {
        at: "/signal",
        values: "displacement",
    };
    let body = decode_request(record(12, &[1.0, 2.0]).as_bytes(), layout).unwrap();
    assert_eq!(
        body,
        json!({"signal": {"displacement": [1.0, 2.0], "sample_rate_hz": 2.0}})
    );
    let uneven = decode_request(FORCE.as_bytes(), layout).unwrap();
    assert_eq!(
        uneven["signal"]["time_s"],
        json!([0.0, 0.1, 0.25, 0.3, 0.5])
    );
    let given = format!(
        "# request: {{\"signal\": {{\"time_s\": [0, 1]}}}}\n{}",
        record(12, &[1.0, 2.0])
    );
    let body = decode_request(given.as_bytes(), layout).unwrap();
    assert_eq!(
        body,
        json!({"signal": {"displacement": [1.0, 2.0], "time_s": [0, 1]}})
    );
    let two = format!("{}{}", record(12, &[1.0]), record(12, &[2.0]));
    let error = text_of(decode_request(two.as_bytes(), layout).unwrap_err());
    assert!(error.contains("one time record; the file has 2"), "{error}");
}

#[test]
fn datasets_that_do_not_fit_the_layout_are_named_by_line() {
    let records = Layout::Records {
        inputs: None,
        outputs: "/outputs",
        quantity: None,
    };
    let cases = [
        (record(13, &[1.0]), records, "a force record"),
        (FRF.to_owned(), records, "function type 4"),
        (
            FORCE.to_owned(),
            Layout::Frf { at: "/frf" },
            "function type 1",
        ),
        (
            format!("{}{}", record(8, &[1.0]), record(12, &[1.0])),
            records,
            "it measures acceleration",
        ),
        (
            format!("{FRF}{}", FRF.replace("1   3\n", "1   2\n")),
            Layout::Frf { at: "/frf" },
            "one excitation point",
        ),
        (
            format!("{FRF}{}", FRF.replace("5.00000e-01", "2.50000e-01")),
            Layout::Frf { at: "/frf" },
            "abscissa differs",
        ),
        (
            record(12, &[1.0]).replace("5.00000e-1", "0.00000e0"),
            records,
            "must be positive",
        ),
    ];
    for (file, layout, expected) in cases {
        let error = text_of(decode_request(file.as_bytes(), layout).unwrap_err());
        assert!(
            error.contains(expected) && error.contains("line "),
            "{expected}: {error}"
        );
    }
}

#[test]
fn unreadable_files_are_400s_with_their_line() {
    let layout = Layout::Frf { at: "/frf" };
    let cases = [
        ("".to_owned(), "no dataset 58"),
        (
            "    -1\n   151\nheader\n    -1\n".to_owned(),
            "no dataset 58",
        ),
        (FRF.replace("    58   ", "    58b  "), "binary"),
        (FRF.trim_end().trim_end_matches("-1").to_owned(), "closing"),
        (
            FRF.replace("   5.00000000000e+07   2.50000000000e-01\n", ""),
            "declares 3 points",
        ),
        (
            FRF.replace("         6         3", "         7         3"),
            "ordinate data type 7",
        ),
        (format!("stray\n{FRF}"), "outside any dataset"),
        (
            "    -1\n    58\nonly\n    -1\n".to_owned(),
            "its header alone",
        ),
        (
            FRF.replace("    4         0", "    x         0"),
            "not an integer",
        ),
    ];
    for (file, expected) in cases {
        let error = decode_request(file.as_bytes(), layout).unwrap_err();
        let text = text_of(error);
        assert!(text.contains(expected), "{expected}: {text}");
    }
    let skipped = format!("    -1\n   151\nheader\n    -1\n{FRF}");
    assert!(decode_request(skipped.as_bytes(), layout).is_ok());
}
