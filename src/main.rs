use clap::Parser;
use vibration_service::config::Cli;
use vibration_service::worker::budget::BudgetAllocator;

/// A worker's refused allocation ends it with a status the server reads.
#[global_allocator]
static ALLOCATOR: BudgetAllocator = BudgetAllocator;

fn main() -> std::process::ExitCode {
    vibration_service::startup::main(Cli::parse())
}
