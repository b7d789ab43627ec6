//! The `natmo` binary: see `natmo --help` and the README.
fn main() -> std::process::ExitCode {
    natmo::cli::main()
}
