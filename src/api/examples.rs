//! The examples of the OpenAPI document: one request file per POST
//! operation, `examples/requests/<operationId>.json`, and the service's
//! answer to it, `examples/responses/<operationId>.json`. The README's curl
//! commands post the same files; a test sends each to the server, checks
//! both against their schemas and the answer against the response file.

macro_rules! examples {
    ($($id:literal),* $(,)?) => {
        /// (operationId, JSON body) of every request example.
        pub const REQUESTS: &[(&str, &str)] = &[
            $(($id, include_str!(concat!("../../examples/requests/", $id, ".json"))),)*
        ];
        /// (operationId, JSON body) of every response example.
        pub const RESPONSES: &[(&str, &str)] = &[
            $(($id, include_str!(concat!("../../examples/responses/", $id, ".json"))),)*
        ];
    };
}

examples!(
    "design_absorber",
    "design_suspension",
    "dof_count",
    "harmonic",
    "identify_free_decay",
    "identify_frf",
    "identify_frf_estimate",
    "identify_half_power",
    "identify_operational",
    "mdof_forced_response",
    "mdof_free_response",
    "mdof_response",
    "mdof_sweep",
    "modal",
    "modal_mac",
    "random_response",
    "sdof_forced_response",
    "sdof_free_response",
    "sdof_linearize",
    "sdof_properties",
    "sdof_response",
    "sdof_sweep",
    "signal_features",
    "spectrum_response",
    "spectrum_shock",
);

/// The request example of an operation, parsed.
pub fn request(operation_id: &str) -> Option<serde_json::Value> {
    find(REQUESTS, operation_id)
}

/// The response example (status 200) of an operation, parsed.
pub fn response(operation_id: &str) -> Option<serde_json::Value> {
    find(RESPONSES, operation_id)
}

fn find(table: &[(&str, &str)], operation_id: &str) -> Option<serde_json::Value> {
    table
        .iter()
        .find(|(id, _)| *id == operation_id)
        .and_then(|(_, text)| serde_json::from_str(text).ok())
}
