//! `natmo nav WORLD`: JSON lines in, JSON lines out (the `natmo/nav/{world}` request).

use std::io::{BufRead, Write};
use std::process::ExitCode;

use clap::Args;

use super::{CliError, TuneArgs, load_world, spinner};
use natmo::service::nav::{AnyService, NavRequest};
use natmo::service::{Limits, ServiceError, from_value, json_payload, one_or_batch};
use natmo::world::AnyWorld;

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
    let service = AnyService::tune(world, opts, &mut |l| pb.set_message(l.to_string()));
    let limits = Limits::default();
    pb.finish_and_clear();
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    for (n, line) in stdin.lock().lines().enumerate() {
        let line = line.map_err(|e| CliError::usage(format!("stdin: {e}")))?;
        if line.trim().is_empty() {
            continue;
        }
        // The same parsing and batches as `natmo/nav/{world}`.
        let reply = json_payload(line.as_bytes(), &limits)
            .and_then(|v| {
                one_or_batch(v, &limits, |item| {
                    let r: NavRequest = from_value(item, "nav request")?;
                    let reply = service.nav(&r, &limits)?;
                    serde_json::to_value(reply).map_err(|e| ServiceError::internal(e.to_string()))
                })
            })
            .unwrap_or_else(|e| {
                ServiceError::new(e.kind, format!("line {}: {}", n + 1, e.error)).to_json()
            });
        writeln!(out, "{reply}").map_err(|e| CliError::usage(format!("stdout: {e}")))?;
    }
    Ok(ExitCode::SUCCESS)
}
