//! `natmo check WORLD`: validate, fit, tune and certify.

use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use serde_json::Value;

use super::{CliError, TuneArgs, load_world, spinner};
use natmo::certify;
use natmo::world::{AnyWorld, World};

/// Arguments of `natmo check`.
#[derive(Args, Debug)]
pub struct CheckArgs {
    /// The world file.
    pub world: std::path::PathBuf,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Census, proof and tuning settings. The tuned function is proved a navigation
    /// function with interval arithmetic by default (docs/theory.md, "The proved
    /// certificate"): `certificate` is "proved" when the proof is complete, a proved spurious
    /// minimum makes the world uncertified, and where the proof does not reach (or runs out
    /// of its budget) the sampled census certifies.
    #[command(flatten)]
    pub tune: TuneArgs,
    /// Rerun output: the world, φ and the critical points.
    #[command(flatten)]
    pub rerun: super::RerunArgs,
}

/// Run `natmo check`.
pub fn run(a: CheckArgs) -> Result<ExitCode, CliError> {
    let world = load_world(&a.world)?;
    let (report, certified) = match world {
        AnyWorld::D2(w) => check_world(&w, &a)?,
        AnyWorld::D3(w) => check_world(&w, &a)?,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report).expect("json"));
    } else {
        print!("{}", human(&report));
    }
    Ok(if certified {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn check_world<const D: usize>(w: &World<D>, a: &CheckArgs) -> Result<(Value, bool), CliError> {
    let opts = a.tune.options(D)?;
    let t0 = Instant::now();
    let pb = spinner(&format!("tuning {}", w.name));
    let tuned = certify::tune(w, &opts, &mut |line| {
        pb.set_message(line.to_string());
        tracing::info!("{}: {line}", w.name);
    });
    pb.finish_and_clear();
    let kind = natmo::viz::rr::dashboards::world_kind(!w.is_sphere_world(), D);
    if let Some(rec) = a.rerun.open(kind)? {
        natmo::viz::rr::world::log_world(&rec, "", w, &tuned, &Default::default());
        super::close_recording(Some(rec));
    }
    let report = natmo::certify::CheckReport::new(w, &tuned, t0.elapsed().as_secs_f64());
    let certified = report.certified;
    let report = serde_json::to_value(report)
        .map_err(|e| CliError::usage(format!("cannot encode the report: {e}")))?;
    Ok((report, certified))
}

fn num(v: &Value) -> String {
    match v.as_f64() {
        Some(0.0) => "0".into(),
        Some(f) if f.abs() >= 1e4 || f.abs() < 1e-3 => format!("{f:.3e}"),
        Some(f) => format!("{f:.4}"),
        None => "-".into(),
    }
}

fn point(v: &Value) -> String {
    let parts: Vec<String> = v
        .as_array()
        .map(|a| {
            a.iter()
                .map(|x| format!("{:.3}", x.as_f64().unwrap_or(f64::NAN)))
                .collect()
        })
        .unwrap_or_default();
    format!("({})", parts.join(", "))
}

/// A readable rendering of the report.
pub fn human(r: &Value) -> String {
    let mut s = String::new();
    let certified = r["certified"].as_bool().unwrap_or(false);
    let obstacles = r["obstacles"].as_array().cloned().unwrap_or_default();
    s += &format!(
        "world {} ({}-D, {} obstacles): {}\n",
        r["world"].as_str().unwrap_or("?"),
        r["dim"],
        obstacles.len(),
        match (certified, r["certificate"].as_str()) {
            (true, Some("proved")) => "certified navigation function (proved)",
            (true, _) => "certified navigation function (sampled)",
            (false, _) => "NOT certified",
        }
    );
    s += &format!(
        "  form {}, k = {}, lambda = {}, gains kp = {}, kd = {}\n",
        r["form"].as_str().unwrap_or("?"),
        num(&r["k"]),
        num(&r["lambda"]),
        num(&r["kp"]),
        num(&r["kd"])
    );
    match r["transform"].as_str() {
        Some("compact") => {
            let eps: Vec<f64> = r["collars"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|v| v.as_f64())
                .filter(|e| *e > 0.0)
                .collect();
            s += &format!(
                "  transform compact: switches on disjoint collars, widths {}..{} in beta\n",
                num(&serde_json::json!(
                    eps.iter().copied().fold(f64::INFINITY, f64::min)
                )),
                num(&serde_json::json!(eps.iter().copied().fold(0.0, f64::max)))
            );
        }
        Some("analytic") => {
            s += &format!(
                "  transform analytic: the paper's h_lambda, lambda = {}\n",
                num(&r["lambda"])
            );
        }
        Some("normalized") => {
            s += &format!(
                "  transform normalized: the paper's h_lambda on beta/(1 + beta), lambda = {}\n",
                num(&r["lambda"])
            );
        }
        _ => {}
    }
    s += &format!(
        "  {:<16} {:<10} {:<24} {:>9} {:>10} {:>9}\n",
        "boundary", "shape", "centre", "rho", "fit error", "margin"
    );
    for b in std::iter::once(&r["workspace"]).chain(obstacles.iter()) {
        s += &format!(
            "  {:<16} {:<10} {:<24} {:>9} {:>10} {:>9}\n",
            b["name"].as_str().unwrap_or("?"),
            b["shape"].as_str().unwrap_or("?"),
            point(&b["center"]),
            num(&b["rho"]),
            num(&b["fit_error"]),
            num(&b["margin"])
        );
    }
    let cps = r["critical_points"].as_array().cloned().unwrap_or_default();
    let dim = r["dim"].as_u64().unwrap_or(2) as usize;
    let mut counts = vec![0; dim + 1];
    for p in &cps {
        if let Some(i) = p["index"].as_u64().filter(|i| (*i as usize) <= dim) {
            counts[i as usize] += 1;
        }
    }
    if let Some(m) = r["model_census"].as_object() {
        s += &format!(
            "  model sphere world census: {} starts, {} converged; critical points by index {}\n",
            m["starts"], m["converged"], m["counts_by_index"]
        );
    }
    s += &format!(
        "  census{}: {} starts ({} seeded), {} converged, {} rejected, {} unresolved; critical points by index {:?}; Morse sum {} (chi = {})\n",
        if r["model_census"].is_object() {
            " of phi o h"
        } else {
            ""
        },
        r["census"]["starts"],
        r["census"]["seeds"],
        r["census"]["converged"],
        r["census"]["rejected"],
        r["census"]["unresolved"],
        counts,
        r["morse_sum"],
        r["euler_characteristic"]
    );
    if let Some(d) = r["diffeomorphism"].as_object() {
        s += &format!(
            "  h on {} samples: {} folds, {} escaped, min det {}{}, boundary error {}\n",
            d["samples"],
            d["folds"],
            d["escaped"],
            num(&d["min_det"]),
            match d.get("det_bound").and_then(|b| b.as_f64()) {
                Some(b) => format!(
                    " (proved bound {}, {} below it)",
                    num(&serde_json::json!(b)),
                    d["below_bound"]
                ),
                None => String::new(),
            },
            num(&d["boundary_error"])
        );
    }
    if let Some(p) = r["proof"].as_object() {
        s += &proof_lines(p);
    }
    s += &format!("  {:>5}  {:>12}  q\n", "index", "phi");
    for p in cps.iter().take(40) {
        s += &format!(
            "  {:>5}  {:>12}  {}{}\n",
            p["index"],
            num(&p["phi"]),
            point(&p["q"]),
            if p["destination"].as_bool() == Some(true) {
                "  (destination)"
            } else {
                ""
            }
        );
    }
    if cps.len() > 40 {
        s += &format!("  ... {} more\n", cps.len() - 40);
    }
    for v in r["violations"].as_array().cloned().unwrap_or_default() {
        let v = v.as_str().unwrap_or("?");
        // The proof's own lines are printed with the proof above.
        if !v.starts_with("proof: ") {
            s += &format!("  violation: {v}\n");
        }
    }
    s += &format!(
        "  done in {:.2} s\n",
        r["elapsed_s"].as_f64().unwrap_or(0.0)
    );
    s
}

/// The proof's lines of the readable report.
fn proof_lines(p: &serde_json::Map<String, Value>) -> String {
    let cps = p["critical_points"].as_array().cloned().unwrap_or_default();
    let dim = p["dim"].as_u64().unwrap_or(2) as usize;
    let mut counts = vec![0; dim + 1];
    for c in &cps {
        if let Some(i) = c["index"].as_u64() {
            counts[(i as usize).min(dim)] += 1;
        }
    }
    let verdict = if p["violations"].as_array().is_some_and(|v| v.is_empty()) {
        if p["unproved"].as_array().is_none_or(|u| u.is_empty()) {
            "proved"
        } else {
            "model sphere world proved"
        }
    } else {
        "NOT proved"
    };
    let c = &p["closed_by"];
    let mut s = format!(
        "  proof (interval arithmetic): {verdict}; {} boxes in {:.2} s ({:.0}/s), depth {}; closed \
         outside {}, radial {}, collar {}, gradient {}, Krawczyk no zero {} / one zero {}\n",
        p["boxes"],
        p["elapsed_s"].as_f64().unwrap_or(0.0),
        p["boxes_per_s"].as_f64().unwrap_or(0.0),
        p["max_depth"],
        c["outside"],
        c["radial"],
        c["collar"],
        c["gradient"],
        c["krawczyk_empty"],
        c["krawczyk_unique"]
    );
    s += &format!(
        "  proved critical points by index {:?}; Morse sum {} (chi = {})\n",
        counts, p["morse_sum"], p["euler_characteristic"]
    );
    if let Some(m) = p.get("map").and_then(|m| m.as_object()) {
        s += &format!(
            "  proof of the map h: {}; det Dh >= {}, {} direction boxes, {} collar boxes in {:.2} s\n",
            if m["violations"].as_array().is_some_and(|v| v.is_empty()) {
                "a diffeomorphism"
            } else {
                "NOT proved"
            },
            num(&m["det_bound"]),
            m["direction_boxes"],
            m["collar_boxes"],
            m["elapsed_s"].as_f64().unwrap_or(0.0)
        );
    }
    for v in p["violations"].as_array().into_iter().flatten() {
        s += &format!("  proof: {}\n", v.as_str().unwrap_or("?"));
    }
    for v in p["unproved"].as_array().into_iter().flatten() {
        s += &format!("  not proved: {}\n", v.as_str().unwrap_or("?"));
    }
    s
}
