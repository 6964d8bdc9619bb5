//! Integration tests: each test spawns the real server on a random port and
//! calls it over HTTP.

mod helpers;

mod accuracy;
mod arrow;
mod auth;
mod conventions;
mod design;
mod energy;
mod errors;
mod examples;
mod frf_estimate;
mod fuzz;
mod harmonic;
mod identify;
mod mac;
mod mdof;
mod mdof_response;
mod modal;
mod openapi;
mod operational;
mod process;
mod random;
mod rate_limit;
mod reliability;
mod sdof_forced;
mod sdof_free;
mod sdof_response;
mod sdof_sweep;
mod service;
mod spectrum;
mod synthetic;
mod uff;
