//! The `heavyhaul` command: a thin shell over the library (see `heavyhaul --help`).

mod bench;
mod cli;
mod progress;
mod report;

fn main() -> std::process::ExitCode {
    cli::main()
}
