//! The request examples of the OpenAPI document: one file per POST
//! operation, `examples/requests/<operationId>.json`. The README's curl
//! commands post the same files, and a test sends each to the server.

macro_rules! examples {
    ($($id:literal),* $(,)?) => {
        /// (operationId, JSON body) of every request example.
        pub const REQUESTS: &[(&str, &str)] = &[
            $(($id, include_str!(concat!("../../examples/requests/", $id, ".json"))),)*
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
    "identify_half_power",
    "mdof_forced_response",
    "mdof_free_response",
    "mdof_sweep",
    "modal",
    "sdof_forced_response",
    "sdof_free_response",
    "sdof_linearize",
    "sdof_properties",
    "sdof_sweep",
    "signal_features",
);

/// The request example of an operation, parsed.
pub fn request(operation_id: &str) -> Option<serde_json::Value> {
    REQUESTS
        .iter()
        .find(|(id, _)| *id == operation_id)
        .and_then(|(_, text)| serde_json::from_str(text).ok())
}
