//! `natmo plot WORLD`: an SVG picture of a planar world, its navigation function, the
//! critical points and trajectories from random starts.

use std::process::ExitCode;

use clap::Args;

use super::sim::{random_starts, run_all};
use super::{CliError, TuneArgs, load_world, spinner};
use natmo::sim::SimOptions;
use natmo::viz::svg::{Picture, world_svg};
use natmo::world::AnyWorld;

/// Arguments of `natmo plot`.
#[derive(Args, Debug)]
pub struct PlotArgs {
    /// The world file (planar).
    pub world: std::path::PathBuf,
    /// Output SVG file (default: `<world name>.svg`).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Trajectories from this many random starts.
    #[arg(long, default_value_t = 12)]
    pub starts: usize,
    /// Seed of the starts.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Grid points per side for the level sets.
    #[arg(long, default_value_t = 320)]
    pub grid: usize,
    /// Census and tuning settings.
    #[command(flatten)]
    pub tune: TuneArgs,
}

/// Run `natmo plot`.
pub fn run(a: PlotArgs) -> Result<ExitCode, CliError> {
    let w = match load_world(&a.world)? {
        AnyWorld::D2(w) => w,
        AnyWorld::D3(w) => {
            return Err(CliError::usage(format!(
                "{}: world \"{}\" is 3-D; natmo plot draws planar worlds",
                a.world.display(),
                w.name
            )));
        }
    };
    if !(10..=4000).contains(&a.grid) {
        return Err(CliError::usage(format!(
            "--grid {}: must be between 10 and 4000",
            a.grid
        )));
    }
    let pb = spinner(&format!("tuning {}", w.name));
    let t = natmo::certify::tune(&w, &a.tune.options(2)?, &mut |l| {
        pb.set_message(l.to_string())
    });
    pb.finish_and_clear();
    let starts = random_starts(&w, &t, a.starts, a.seed, 1e-3);
    let o = SimOptions {
        kp: t.kp,
        kd: t.kd,
        ..SimOptions::default()
    };
    let runs = run_all(&w, &t, &starts, &o);
    let pic = Picture {
        trajectories: runs
            .iter()
            .map(|r| r.trajectory.iter().map(|p| [p[0], p[1]]).collect())
            .collect(),
        grid: a.grid,
        size: 800.0,
    };
    let svg = world_svg(&w, &t, &pic);
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| std::path::PathBuf::from(format!("{}.svg", w.name)));
    std::fs::write(&out, svg)
        .map_err(|e| CliError::usage(format!("{}: cannot write: {e}", out.display())))?;
    note!("natmo: wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}
