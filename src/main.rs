use clap::Parser;
use vibration_service::config::Cli;

fn main() -> std::process::ExitCode {
    vibration_service::startup::main(Cli::parse())
}
