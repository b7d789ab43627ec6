//! `natmo nav WORLD`: JSON lines in, JSON lines out (the `natmo/nav/{world}` request).

use std::io::{BufRead, Write};
use std::process::ExitCode;

use clap::Args;

use super::{CliError, TuneArgs, load_world, spinner};
use crate::service::AnyService;
use crate::world::AnyWorld;

/// Arguments of `natmo nav`.
#[derive(Args, Debug)]
pub struct NavArgs {
    /// The world file.
    pub world: std::path::PathBuf,
    /// Census and tuning settings.
    #[command(flatten)]
    pub tune: TuneArgs,
}

/// Run `natmo nav`.
pub fn run(a: NavArgs) -> Result<ExitCode, CliError> {
    let world = load_world(&a.world)?;
    let dim = match &world {
        AnyWorld::D2(_) => 2,
        AnyWorld::D3(_) => 3,
    };
    let opts = a.tune.options(dim)?;
    let pb = spinner("tuning");
    let service = AnyService::new(world, opts, &mut |l| pb.set_message(l.to_string()));
    pb.finish_and_clear();
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    for (n, line) in stdin.lock().lines().enumerate() {
        let line = line.map_err(|e| CliError::usage(format!("stdin: {e}")))?;
        if line.trim().is_empty() {
            continue;
        }
        let reply = match serde_json::from_str::<serde_json::Value>(&line) {
            Ok(req) => match service.nav(&req) {
                Ok(v) => v,
                Err(e) => e.to_json(),
            },
            Err(e) => crate::service::ServiceError::bad(format!("line {}: not JSON: {e}", n + 1))
                .to_json(),
        };
        writeln!(out, "{reply}").map_err(|e| CliError::usage(format!("stdout: {e}")))?;
    }
    Ok(ExitCode::SUCCESS)
}
