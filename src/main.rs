//! The `natmo` binary: the command line (see `natmo --help`, the README and
//! `docs/interface.md`). The library never depends on it.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
