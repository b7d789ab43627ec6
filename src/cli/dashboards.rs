//! `natmo dashboards --out DIR`: one Rerun blueprint per kind of scene, as `.rbl` files
//! (the blueprint alone, for the kind's application `natmo-{kind}`) with a JSON description
//! of each (`rerun natmo-demo.rrd dashboards/demo.rbl`).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::CliError;
use natmo::viz::rr::dashboards::{KINDS, save};

/// Arguments of `natmo dashboards`.
#[derive(Args, Debug)]
pub struct DashboardsArgs {
    /// Folder to write the `.rbl` files into (created if missing).
    #[arg(long, default_value = "dashboards")]
    pub out: PathBuf,
}

/// Run `natmo dashboards`.
pub fn run(a: DashboardsArgs) -> Result<ExitCode, CliError> {
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::usage(format!("--out {}: {e}", a.out.display())))?;
    for kind in KINDS {
        save(kind, &a.out).map_err(|e| CliError::usage(e.to_string()))?;
        note!(
            "natmo: wrote {}/{kind}.rbl and {kind}.json",
            a.out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
