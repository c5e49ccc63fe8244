//! The `heavyhaul` command: a thin shell over the library (see `heavyhaul --help`).

fn main() -> std::process::ExitCode {
    heavyhaul::cli::main()
}
