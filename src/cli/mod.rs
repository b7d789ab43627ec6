//! The command line (docs/interface.md "Commands"). One file per subcommand.

/// `eprintln!` for an informational line on stderr (what was written, where it serves, a
/// choice made for the user): silent under `-q`. Warnings and errors use `eprintln!`.
macro_rules! note {
    ($($arg:tt)*) => {
        if !$crate::cli::quiet() {
            eprintln!($($arg)*);
        }
    };
}

mod arena;
mod attitude;
mod bench;
mod bench_bus;
mod bench_rrt;
mod bench_soak;
mod check;
mod cspace;
mod dashboards;
mod demo;
mod nav;
mod plot;
mod robot;
mod serve;
mod sim;

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicI8, Ordering};

use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand};

/// Navigation functions from natural motion control: certified, served, compared.
#[derive(Parser, Debug)]
#[command(name = "natmo", version, about, long_about = None)]
pub struct Cli {
    /// More detail on stderr: -v logs at info level (each world certified, each cache
    /// hit), -vv at debug, -vvv at trace (NATMO_LOG, when set, chooses instead).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    /// Less on stderr: no progress bars and no informational lines, only warnings and
    /// errors (and the readiness line of `serve` and `router`, which scripts wait for).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run the bundled scenarios against the service over Zenoh and print their summary.
    Demo(demo::DemoArgs),
    /// Serve the worlds, arms and satellites of the folders over Zenoh.
    Serve(serve::ServeArgs),
    /// Ask a running service: print the reply to KEY as JSON (exit 2 on an error reply).
    Query(serve::QueryArgs),
    /// A Zenoh router for several `natmo serve` instances and their clients.
    Router(serve::RouterArgs),
    /// Write one Rerun blueprint per kind of scene as `.rbl` files.
    Dashboards(dashboards::DashboardsArgs),
    /// Compare planners on the same problems: report.md and results.csv.
    Arena(arena::ArenaArgs),
    /// Validate a world, fit its obstacles, tune k (and lambda) and certify the result.
    Check(check::CheckArgs),
    /// Evaluate a world's navigation function on JSON lines from stdin.
    Nav(nav::NavArgs),
    /// Simulate the natural-motion closed loop of a point robot in a world.
    Sim(sim::SimArgs),
    /// Performance measurements that print JSON.
    Bench(bench::BenchArgs),
    /// Draw a planar world, its navigation function and trajectories as SVG.
    Plot(plot::PlotArgs),
    /// Satellite attitude on SO(3): census and published comparisons.
    Attitude(attitude::AttitudeArgs),
    /// A URDF arm: link frames, Jacobian, gravity torques and the joint-space census.
    Robot(robot::RobotArgs),
    /// Simulate a URDF arm under the natural-motion law toward a workspace target.
    ArmSim(robot::ArmSimArgs),
    /// A two- or three-joint arm among workspace obstacles: fit the C-space star world,
    /// certify it and drive the arm to a goal configuration.
    Cspace(cspace::CSpaceArgs),
    /// Print a shell completion script for natmo (bash, zsh, fish, powershell, elvish) on
    /// stdout.
    Completions(CompletionsArgs),
}

/// Arguments of `natmo completions`.
#[derive(Args, Debug)]
pub struct CompletionsArgs {
    /// The shell: bash (`natmo completions bash > ~/.local/share/bash-completion/completions/natmo`),
    /// zsh (into a folder of `$fpath` as `_natmo`), fish
    /// (`~/.config/fish/completions/natmo.fish`), powershell or elvish.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// Census and tuning flags shared by the commands that tune a world.
#[derive(Args, Debug, Clone)]
pub struct TuneArgs {
    /// Random starts of the critical-point census (default: 3000 in 2-D, 6000 in 3-D).
    #[arg(long, value_parser = at_least_one, allow_negative_numbers = true)]
    pub census_starts: Option<usize>,
    /// Seed of the census sampler.
    #[arg(long, default_value_t = 1)]
    pub census_seed: u64,
    /// Natural frequency of the tuned gains at the destination, rad/s (default: chosen so
    /// that the slowest of 16 trial runs from random starts reaches the goal in about 30 s).
    #[arg(long)]
    pub omega: Option<f64>,
    /// Certify by the sampled critical-point census alone, without the interval proof (by
    /// default natmo proves wherever the proof reaches within its budget and falls back to
    /// the census where it does not).
    #[arg(long, conflicts_with = "prove")]
    pub sampled: bool,
    /// Give the interval proof the long budget (--proof-time-limit, 600 s by default,
    /// instead of 20 s): for worlds whose proof takes minutes. Proofs run by default; this
    /// flag only lengthens them.
    #[arg(long)]
    pub prove: bool,
    /// The budget of the interval proofs of one world's tuning, s (default: 20, or 600 with
    /// --prove); a proof that runs out leaves the certificate "sampled".
    #[arg(long, value_name = "S")]
    pub proof_time_limit: Option<f64>,
}

impl TuneArgs {
    /// Tuning options for a world of dimension `dim`.
    pub fn options(&self, dim: usize) -> Result<natmo::certify::TuningOptions, CliError> {
        if let Some(w) = self.omega.filter(|w| !(w.is_finite() && *w > 0.0)) {
            return Err(CliError::usage(format!(
                "--omega {w}: must be a finite number > 0"
            )));
        }
        let mut o = natmo::certify::TuningOptions::default();
        o.census.starts = self
            .census_starts
            .unwrap_or(if dim == 2 { 3000 } else { 6000 });
        if o.census.starts == 0 {
            return Err(CliError::usage("--census-starts: must be at least 1"));
        }
        o.census.seed = self.census_seed;
        o.omega = self.omega;
        if let Some(t) = self
            .proof_time_limit
            .filter(|t| !(t.is_finite() && *t > 0.0))
        {
            return Err(CliError::usage(format!(
                "--proof-time-limit {t}: must be a finite number of seconds > 0"
            )));
        }
        o.proof = if self.sampled {
            None
        } else {
            let long = natmo::certify::prove::ProofOptions::default().time_limit_s;
            Some(natmo::certify::prove::ProofOptions {
                time_limit_s: self.proof_time_limit.unwrap_or(if self.prove {
                    long
                } else {
                    natmo::certify::DEFAULT_PROOF_BUDGET_S
                }),
                ..Default::default()
            })
        };
        Ok(o)
    }

    /// The proof policy these flags ask a service for: `Off` under `--sampled`, else
    /// `Prove` (refuse what a proof refutes).
    pub fn proof_policy(&self) -> natmo::certify::prove::ProofPolicy {
        if self.sampled {
            natmo::certify::prove::ProofPolicy::Off
        } else {
            natmo::certify::prove::ProofPolicy::Prove
        }
    }
}

/// A failure with its exit code (1: property does not hold, 2: bad input).
#[derive(Debug)]
pub struct CliError {
    /// Exit code.
    pub code: u8,
    /// One line.
    pub message: String,
}

impl CliError {
    /// Bad input (exit 2): a message, or a library error's one-line `Display`.
    pub fn usage(message: impl std::fmt::Display) -> Self {
        CliError {
            code: 2,
            message: message.to_string(),
        }
    }
}

impl From<natmo::world::WorldError> for CliError {
    fn from(e: natmo::world::WorldError) -> Self {
        CliError::usage(e.to_string())
    }
}

/// The world files (`*.toml`) in a folder, sorted; an unreadable folder is bad input.
pub fn world_files(dir: &std::path::Path) -> Result<Vec<PathBuf>, CliError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| {
            CliError::usage(format!(
                "{}: cannot read the worlds folder: {e}",
                dir.display()
            ))
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml") && p.is_file())
        .collect();
    files.sort();
    Ok(files)
}

/// The world files that `--worlds` paths name, in the paths' order: a file is itself, a
/// folder its `*.toml` files in sorted order (see [`world_files`]). A path that is neither
/// is bad input, named in one line under `flag`.
pub fn world_paths(paths: &[PathBuf], flag: &str) -> Result<Vec<PathBuf>, CliError> {
    let mut out = Vec::new();
    for p in paths {
        let neither = |why: String| {
            CliError::usage(format!(
                "{flag} {}: neither a world file nor a folder of world files{why}",
                p.display()
            ))
        };
        match std::fs::metadata(p) {
            Ok(m) if m.is_dir() => out.extend(world_files(p)?),
            Ok(m) if m.is_file() => out.push(p.clone()),
            Ok(_) => return Err(neither(String::new())),
            Err(e) => return Err(neither(format!(" ({e})"))),
        }
    }
    Ok(out)
}

/// Load a world file, mapping its error to exit code 2.
pub fn load_world(path: &std::path::Path) -> Result<natmo::world::AnyWorld, CliError> {
    Ok(natmo::world::load(path)?)
}

/// -1 under `-q`, else the number of `-v`.
static VERBOSITY: AtomicI8 = AtomicI8::new(0);

/// Whether `-q` was given: no progress bars, no informational lines (see `note!`).
pub fn quiet() -> bool {
    VERBOSITY.load(Ordering::Relaxed) < 0
}

/// Where progress bars draw: stderr (indicatif hides them when it is not a terminal), or
/// nowhere under `-q`.
pub fn progress_target() -> indicatif::ProgressDrawTarget {
    if quiet() {
        indicatif::ProgressDrawTarget::hidden()
    } else {
        indicatif::ProgressDrawTarget::stderr()
    }
}

/// A progress bar of `len` steps on [`progress_target`], drawn by `template` (indicatif's
/// template syntax).
pub fn progress_bar(len: usize, template: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::with_draw_target(Some(len as u64), progress_target());
    if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
        pb.set_style(style);
    }
    pb
}

/// A spinner on stderr for long work (hidden when stderr is not a terminal, and under `-q`).
pub fn spinner(msg: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new_spinner();
    pb.set_draw_target(progress_target());
    pb.set_message(msg.to_string());
    pb.enable_steady_tick(std::time::Duration::from_millis(120));
    pb
}

/// The command line as parsed: [`Cli`] with every numeric flag read by [`number_arg`]'s
/// parsers, and the help that lists what natmo has (arena's planners and laws).
pub fn command() -> clap::Command {
    numbers(Cli::command()).mut_subcommand("arena", |c| {
        c.mut_arg("planners", |a| a.help(arena::planners_help()))
    })
}

fn numbers(cmd: clap::Command) -> clap::Command {
    cmd.mut_args(number_arg).mut_subcommands(numbers)
}

/// A numeric flag takes a negative number as its value (by default clap reads
/// `--census-starts -5` as an unknown flag `-5`), and the parser says the range: unsigned
/// integers are whole numbers ≥ 0, floating-point flags numbers ≥ 0 (not NaN); a flag whose
/// range is narrower says so when it is checked. An argument that sets
/// `allow_negative_numbers` or `allow_hyphen_values` itself keeps its own parser.
fn number_arg(a: clap::Arg) -> clap::Arg {
    use std::any::TypeId;
    if !a.get_action().takes_values()
        || a.is_allow_negative_numbers_set()
        || a.is_allow_hyphen_values_set()
    {
        return a;
    }
    let t = a.get_value_parser().type_id();
    let a = if t == TypeId::of::<usize>() {
        a.value_parser(whole::<usize>)
    } else if t == TypeId::of::<u64>() {
        a.value_parser(whole::<u64>)
    } else if t == TypeId::of::<u32>() {
        a.value_parser(whole::<u32>)
    } else if t == TypeId::of::<u16>() {
        a.value_parser(whole::<u16>)
    } else if t == TypeId::of::<u8>() {
        a.value_parser(whole::<u8>)
    } else if t == TypeId::of::<f64>() {
        a.value_parser(non_negative)
    } else if [
        TypeId::of::<i64>(),
        TypeId::of::<i32>(),
        TypeId::of::<isize>(),
    ]
    .iter()
    .any(|i| t == *i)
    {
        a
    } else {
        return a;
    };
    a.allow_negative_numbers(true)
}

/// A whole number ≥ 0 that fits `T`.
fn whole<T: TryFrom<u64>>(s: &str) -> Result<T, String> {
    let t = s.trim();
    match t.parse::<u64>() {
        Ok(v) => T::try_from(v).map_err(|_| "too large for this flag".to_string()),
        Err(_)
            if t.parse::<f64>()
                .is_ok_and(|v| v.is_finite() && v.fract() == 0.0 && v > 0.0) =>
        {
            Err("too large for this flag".to_string())
        }
        Err(_) => Err("must be a whole number ≥ 0".to_string()),
    }
}

/// A whole number ≥ 1 (a count that must not be zero: `--starts`, `--census-starts`).
pub fn at_least_one(s: &str) -> Result<usize, String> {
    const WANT: &str = "must be a whole number > 0";
    match whole::<usize>(s) {
        Ok(0) => Err(WANT.to_string()),
        Ok(v) => Ok(v),
        Err(e) if e.starts_with("too large") => Err(e),
        Err(_) => Err(WANT.to_string()),
    }
}

/// A number ≥ 0 (infinity included; NaN is not).
fn non_negative(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v >= 0.0 => Ok(v),
        _ => Err("must be a number ≥ 0".to_string()),
    }
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let argv: Vec<String> = std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    let parsed = command()
        .try_get_matches_from(&argv)
        .and_then(|mut m| Cli::from_arg_matches_mut(&mut m));
    let cli = match parsed {
        Ok(c) => c,
        Err(e) => return parse_error(e, &argv),
    };
    VERBOSITY.store(
        if cli.quiet {
            -1
        } else {
            cli.verbose.min(3) as i8
        },
        Ordering::Relaxed,
    );
    init_tracing(cli.verbose);
    let result = match cli.command {
        Command::Demo(a) => demo::run(a),
        Command::Serve(a) => serve::run(a),
        Command::Query(a) => serve::run_query(a),
        Command::Router(a) => serve::run_router(a),
        Command::Dashboards(a) => dashboards::run(a),
        Command::Arena(a) => arena::run(a),
        Command::Check(a) => check::run(a),
        Command::Nav(a) => nav::run(a),
        Command::Sim(a) => sim::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Plot(a) => plot::run(a),
        Command::Attitude(a) => attitude::run(a),
        Command::Robot(a) => robot::run(a),
        Command::ArmSim(a) => robot::run_sim(a),
        Command::Cspace(a) => cspace::run(a),
        Command::Completions(a) => completions(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", in_user_spelling(&e.message, &argv));
            ExitCode::from(e.code)
        }
    }
}

/// `natmo completions SHELL`: the script for the command line as parsed ([`command`]).
fn completions(a: CompletionsArgs) -> Result<ExitCode, CliError> {
    let mut out = Vec::new();
    clap_complete::generate(a.shell, &mut command(), "natmo", &mut out);
    use std::io::Write;
    std::io::stdout()
        .write_all(&out)
        .map_err(|e| CliError::usage(format!("cannot write the completions: {e}")))?;
    Ok(ExitCode::SUCCESS)
}

/// `(--name, --alias)` for every flag on `argv` spelled by one of its aliases (an old
/// spelling: `--remote` for `--connect`), in the subcommands `argv` names.
fn aliases_used(argv: &[String]) -> Vec<(String, String)> {
    let root = command();
    let mut chain = vec![&root];
    for tok in argv.iter().skip(1) {
        if let Some(sub) = chain.last().and_then(|c| c.find_subcommand(tok)) {
            chain.push(sub);
        }
    }
    let mut used = Vec::new();
    for cmd in chain {
        for arg in cmd.get_arguments() {
            let (Some(long), Some(aliases)) = (arg.get_long(), arg.get_all_aliases()) else {
                continue;
            };
            for alias in aliases {
                let spelled = format!("--{alias}");
                let eq = format!("{spelled}=");
                if argv.iter().any(|t| *t == spelled || t.starts_with(&eq)) {
                    used.push((format!("--{long}"), spelled));
                }
            }
        }
    }
    used
}

/// `message` with every flag the user spelled by an alias named as the user spelled it, so
/// that a one-line error names the flag on the user's command line.
fn in_user_spelling(message: &str, argv: &[String]) -> String {
    let mut m = message.to_string();
    for (name, alias) in aliases_used(argv) {
        m = replace_flag(&m, &name, &alias);
    }
    m
}

/// `text` with the flag `from` (a whole flag: not a part of a longer one) replaced by `to`.
fn replace_flag(text: &str, from: &str, to: &str) -> String {
    let part = |c: char| c.is_alphanumeric() || c == '-' || c == '_';
    let mut out = String::with_capacity(text.len());
    let mut last = 0;
    for (i, _) in text.match_indices(from) {
        let before = text[..i].chars().next_back();
        let after = text[i + from.len()..].chars().next();
        if before.is_some_and(part) || after.is_some_and(part) {
            continue;
        }
        out.push_str(&text[last..i]);
        out.push_str(to);
        last = i + from.len();
    }
    out.push_str(&text[last..]);
    out
}

/// A command-line parse error as one line naming the flag (exit 2); `--help` and `--version`
/// print as clap renders them (exit 0).
fn parse_error(e: clap::Error, argv: &[String]) -> ExitCode {
    use clap::error::ErrorKind as K;
    if matches!(
        e.kind(),
        K::DisplayHelp | K::DisplayVersion | K::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let code = e.exit_code();
        let _ = e.print();
        return ExitCode::from(code.clamp(0, 255) as u8);
    }
    eprintln!("error: {}", in_user_spelling(&one_line(&e), argv));
    ExitCode::from(2)
}

/// The first line of clap's rendering without its `error: ` prefix, clap's tips (a similar
/// flag or subcommand as "did you mean '--json'?"), and the subcommand's help pointer taken
/// from the usage line.
fn one_line(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let tips: Vec<String> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("tip:"))
        .map(|t| {
            let t = t.trim();
            match t
                .split_once(" exists: ")
                .or_else(|| t.split_once(" exist: "))
            {
                Some((_, names)) => format!("did you mean {}?", names.replace(", ", " or ")),
                None => t.to_string(),
            }
        })
        .collect();
    let mut lines = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("tip:"));
    let mut first = lines
        .next()
        .unwrap_or("invalid command line")
        .trim_start_matches("error:")
        .trim()
        .to_string();
    if first.ends_with(':') {
        // "the following required arguments were not provided:" and the list below it.
        let rest: Vec<&str> = lines.collect();
        first = format!("{} {}", first, rest.join(", "));
    }
    let usage = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("Usage:"))
        .map(str::trim);
    let cmd: Vec<&str> = usage
        .map(|u| {
            u.split_whitespace()
                .take_while(|w| !w.starts_with(['[', '<', '-']))
                .collect()
        })
        .unwrap_or_default();
    for t in tips {
        first = format!("{first} ({t})");
    }
    if cmd.is_empty() {
        first
    } else {
        format!("{first} (see `{} --help`)", cmd.join(" "))
    }
}

/// The log on stderr: warnings and errors by default, more with each `-v` (`-q` leaves the
/// log as it is: it silences progress and informational lines, never a warning); NATMO_LOG
/// (an `EnvFilter` directive) chooses instead when it is set.
fn init_tracing(verbose: u8) {
    let level = match verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_env("NATMO_LOG").unwrap_or_else(|_| {
        // Zenoh's own log stays quiet (errors reach the user as natmo's one line);
        // NATMO_LOG=zenoh=info shows it.
        tracing_subscriber::EnvFilter::new(format!("{level},zenoh=off"))
    });
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

/// Where to log for the Rerun viewer (`--rerun`).
#[derive(Args, Debug, Clone, Default)]
pub struct RerunArgs {
    /// Log to the Rerun viewer: `save=FILE` (an .rrd recording), `connect` or `connect=URL` (a
    /// running viewer, default rerun+http://127.0.0.1:9876/proxy), `spawn` (start `rerun`;
    /// `pip install rerun-sdk==0.36.3` gives it) or `off`.
    #[arg(long, value_name = "SINK", value_parser = parse_sink)]
    pub rerun: Option<SinkArg>,
}

/// A `--rerun` value: a sink, or `off`.
#[derive(Clone, Debug)]
pub struct SinkArg(pub Option<natmo::viz::rr::Sink>);

fn parse_sink(s: &str) -> Result<SinkArg, String> {
    if s == "off" {
        return Ok(SinkArg(None));
    }
    s.parse()
        .map(|k| SinkArg(Some(k)))
        .map_err(|e: natmo::viz::rr::VizError| e.to_string())
}

impl RerunArgs {
    /// The recording, if asked for (`default` when the flag is absent), laid out by the
    /// dashboard of `kind`.
    pub fn open_or(
        &self,
        kind: &str,
        default: Option<natmo::viz::rr::Sink>,
        blueprint: Option<rerun::blueprint::Blueprint>,
    ) -> Result<Option<natmo::viz::rr::RecordingStream>, CliError> {
        let sink = match &self.rerun {
            Some(s) => s.0.clone(),
            None => default,
        };
        let Some(sink) = sink else {
            return Ok(None);
        };
        let bp = blueprint.or_else(|| natmo::viz::rr::dashboards::blueprint(kind));
        natmo::viz::rr::open(&format!("natmo-{kind}"), &sink, bp)
            .map(Some)
            .map_err(|e| CliError::usage(e.to_string()))
    }

    /// [`RerunArgs::open_or`] with no default (off unless asked for).
    pub fn open(&self, kind: &str) -> Result<Option<natmo::viz::rr::RecordingStream>, CliError> {
        self.open_or(kind, None, None)
    }
}

/// Flush a recording before exiting (a file sink writes its footer).
pub fn close_recording(rec: Option<natmo::viz::rr::RecordingStream>) {
    if let Some(r) = rec {
        if let Err(e) = r.flush_blocking() {
            eprintln!("natmo: rerun: {e}");
        }
        r.disconnect();
    }
}

/// A world path argument.
#[derive(Args, Debug, Clone)]
pub struct WorldArg {
    /// The world file (TOML, see the README).
    pub world: PathBuf,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::error::ErrorKind;
    use std::any::TypeId;

    /// Every `--flag` of an unsigned or floating-point type, with the subcommand path to it
    /// and whether it reads negative numbers itself (`allow_negative_numbers` in its own
    /// attribute: its command checks the range).
    fn numeric_flags(
        cmd: &clap::Command,
        path: &[String],
        out: &mut Vec<(Vec<String>, String, bool)>,
    ) {
        for a in cmd.get_arguments() {
            let t = a.get_value_parser().type_id();
            let numeric = [
                TypeId::of::<usize>(),
                TypeId::of::<u64>(),
                TypeId::of::<u32>(),
                TypeId::of::<u16>(),
                TypeId::of::<u8>(),
                TypeId::of::<f64>(),
            ]
            .iter()
            .any(|i| t == *i);
            if numeric
                && a.get_action().takes_values()
                && let Some(long) = a.get_long()
            {
                out.push((
                    path.to_vec(),
                    long.to_string(),
                    a.is_allow_negative_numbers_set(),
                ));
            }
        }
        for s in cmd.get_subcommands() {
            let mut p = path.to_vec();
            p.push(s.get_name().to_string());
            numeric_flags(s, &p, out);
        }
    }

    fn error_of(argv: &[&str]) -> clap::Error {
        command()
            .try_get_matches_from(argv)
            .expect_err(&format!("{argv:?} parsed"))
    }

    #[test]
    fn every_numeric_flag_refuses_a_negative_number_by_its_range() {
        // The flags as declared, before `number_arg`.
        let mut flags = Vec::new();
        numeric_flags(&Cli::command(), &[], &mut flags);
        // Not a vacuous loop: natmo has dozens of numeric flags.
        assert!(flags.len() > 40, "{flags:?}");
        let mut own = Vec::new();
        for (path, long, reads_negatives) in &flags {
            let flag = format!("--{long}");
            let mut argv: Vec<&str> = vec!["natmo"];
            argv.extend(path.iter().map(String::as_str));
            argv.extend([flag.as_str(), "-5"]);
            let e = match command().try_get_matches_from(&argv) {
                Err(e) => e,
                Ok(_) => {
                    // Only a flag that reads negative numbers itself gets one through: its
                    // command checks the range (tests/it/cli.rs runs them).
                    assert!(*reads_negatives, "{argv:?} parsed");
                    own.push(argv.join(" "));
                    continue;
                }
            };
            assert_eq!(e.kind(), ErrorKind::ValueValidation, "{argv:?}: {e}");
            let line = one_line(&e);
            assert!(
                line.contains(&flag) && (line.contains("≥ 0") || line.contains("> 0")),
                "{argv:?}: {line}"
            );
            assert!(!line.contains('\n'), "{argv:?}: {line}");
        }
        eprintln!("checked by their commands: {own:?}");
    }

    #[test]
    fn numbers_in_range_parse_and_zero_counts_do_not() {
        let m = command()
            .try_get_matches_from(["natmo", "sim", "w.toml", "--starts", "3", "--kp", "0.5"])
            .unwrap();
        let Command::Sim(a) = Cli::from_arg_matches(&m).unwrap().command else {
            panic!("not sim")
        };
        assert_eq!((a.starts, a.kp), (3, Some(0.5)));
        for argv in [
            ["natmo", "sim", "w.toml", "--starts", "0"],
            ["natmo", "check", "w.toml", "--census-starts", "0"],
        ] {
            let line = one_line(&error_of(&argv));
            assert!(line.contains("must be a whole number > 0"), "{line}");
        }
        let line = one_line(&error_of(&["natmo", "sim", "w.toml", "--kp", "nan"]));
        assert!(line.contains("--kp") && line.contains("≥ 0"), "{line}");
        let line = one_line(&error_of(&["natmo", "sim", "w.toml", "--seed", "1.5"]));
        assert!(line.contains("whole number"), "{line}");
    }

    #[test]
    fn the_one_line_keeps_clap_s_suggestion() {
        let line = one_line(&error_of(&["natmo", "check", "w.toml", "--jsn"]));
        assert_eq!(
            line,
            "unexpected argument '--jsn' found (did you mean '--json'?) (see `natmo check --help`)"
        );
        let line = one_line(&error_of(&["natmo", "chek"]));
        assert!(line.contains("(did you mean 'check'?)"), "{line}");
    }
}
