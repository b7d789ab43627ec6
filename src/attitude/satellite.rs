//! Satellite files `robots/*.satellite.toml` (docs/interface.md): the inertia `M`, the potential
//! matrix `P` of the modified trace and the damping `K₂`, validated with one-line errors that
//! name the file, the satellite and the field.
//!
//! ```toml
//! name = "mst2011"                 # optional; defaults to the file stem (before .satellite)
//! inertia = [[2.6726, 0, 0], [0, 5.3452, 0], [0, 0, 8.0178]]   # M, kg·m², body frame
//! potential = [[1, 0, 0], [0, 2, 0], [0, 0, 3]]                 # P: SPD, distinct eigenvalues
//! damping = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]                   # K₂, N·m·s/rad, SPD
//! stiffness = 1.0                  # extension, optional: k_p in N·m (default 1)
//! warp = 1.2                       # extension, optional: warp gain of the `hybrid` family
//!                                  # (default: 0.8 of its limit 1/max|dφ_T|)
//! ```
//!
//! Each matrix is 3 rows of 3 numbers, or (an extension) 3 numbers for a diagonal matrix.

use std::fmt;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::{AttitudeError, parse};
use crate::control::synergistic::{FamilyError, SynergisticFamily, default_warp};
use crate::control::{Controller, ControllerName};
use crate::nav::so3::{ModifiedTrace, check_spd};
use crate::sim::rigid_body::RigidBody;
use crate::so3::{Mat3, rows};

/// The satellite files bundled with natmo (used when `robots/` does not have them).
pub const BUNDLED: [(&str, &str); 2] = [
    (
        "mst2011",
        include_str!("../../robots/mst2011.satellite.toml"),
    ),
    (
        "lee2010",
        include_str!("../../robots/lee2010.satellite.toml"),
    ),
];

/// A satellite file that cannot be used: `<file>: satellite "<name>": <field>: <reason>`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct SatelliteError {
    /// The file (or `<bundled>`).
    pub file: String,
    /// The satellite's name, when known.
    pub name: Option<String>,
    /// The field (`inertia`, `potential[1][2]`, …); empty for file-level errors.
    pub field: String,
    /// What is wrong, on one line.
    pub reason: String,
}

impl fmt::Display for SatelliteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use crate::text::escape_controls as esc;
        write!(f, "{}: ", esc(&self.file))?;
        if let Some(n) = &self.name {
            write!(f, "satellite \"{}\": ", esc(n))?;
        }
        if !self.field.is_empty() {
            write!(f, "{}: ", esc(&self.field))?;
        }
        let one_line: Vec<&str> = self.reason.lines().map(str::trim).collect();
        write!(f, "{}", esc(&one_line.join(" ")))
    }
}

/// A validated satellite.
#[derive(Clone, Debug)]
pub struct Satellite {
    /// The name on the bus.
    pub name: String,
    /// Where it was read from (`None` for bundled text).
    pub file: Option<PathBuf>,
    /// `M`, kg·m², body frame.
    pub inertia: Mat3,
    /// `P` of the modified trace.
    pub potential_matrix: Mat3,
    /// `K₂`, N·m·s/rad.
    pub damping: Mat3,
    /// `k_p`, N·m.
    pub stiffness: f64,
    /// Warp gain of the synergistic family.
    pub warp: f64,
    /// `φ_T` of `P`.
    pub potential: ModifiedTrace,
    /// The synergistic family of `φ_T`, or why this P admits none at the default warp (the
    /// family warps about P's eigenvectors; it needs roughly `π₃ < π₂ + 2π₁`).
    pub family: Result<SynergisticFamily, FamilyError>,
    /// The plant.
    pub body: RigidBody,
}

impl Satellite {
    /// A controller of this satellite's gains.
    pub fn controller(&self, name: ControllerName) -> Controller {
        Controller::new(
            name,
            &self.inertia,
            &self.damping,
            self.stiffness,
            &self.potential,
            self.family.as_ref().ok(),
        )
    }

    /// `Err` with a one-line reason when the `hybrid` controller is unavailable (no
    /// synergistic family); [`Satellite::controller`] would then run the plain modified trace
    /// under that name, so callers refuse or leave it out.
    pub fn check_controller(&self, name: ControllerName) -> Result<(), AttitudeError> {
        match (&self.family, name) {
            (Err(e), ControllerName::Hybrid) => Err(AttitudeError::HybridUnavailable {
                satellite: self.name.clone(),
                family: e.clone(),
            }),
            _ => Ok(()),
        }
    }

    /// The `natmo/satellite/{satellite}` reply.
    pub fn to_json(&self) -> Value {
        json!({
            "name": self.name,
            "inertia": rows(&self.inertia),
            "potential": rows(&self.potential_matrix),
            "damping": rows(&self.damping),
            "stiffness": self.stiffness,
            "warp": self.warp,
        })
    }

    /// The modified-trace closed loop (2) linearised at the identity, in the state
    /// `(θ, e)` with `E = exp(J(θ))`: `[[0, I], [−k_p M⁻¹H(I), −M⁻¹K₂]]`, `H(I)` the
    /// Hessian of `φ_T` there (`(tr P·I − P)/c`).
    fn linearised(&self) -> nalgebra::Matrix6<f64> {
        let minv = self.body.inertia_inv();
        let stiff = -(minv * self.potential.hessian(&Mat3::identity())) * self.stiffness;
        let damp = -(minv * self.damping);
        let mut a = nalgebra::Matrix6::<f64>::zeros();
        for i in 0..3 {
            a[(i, i + 3)] = 1.0;
            for j in 0..3 {
                a[(i + 3, j)] = stiff[(i, j)];
                a[(i + 3, j + 3)] = damp[(i, j)];
            }
        }
        a
    }

    /// The fastest rate (1/s) of the modified-trace closed loop linearised at the identity:
    /// the spectral radius of its matrix. Sets the integration step.
    pub fn fastest_rate(&self) -> f64 {
        let a = self.linearised();
        let radius = eigenvalues(&a)
            .unwrap_or_default()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, crate::linalg::nan_max);
        if radius.is_finite() && radius > 0.0 {
            radius
        } else {
            // Fall back on the norm bound.
            a.norm()
        }
    }

    /// The decay rate (1/s) of the slowest mode of the linearised closed loop: the smallest
    /// `−Re s` over its eigenvalues `s` (all in the open left half-plane, since `M`, `K₂`
    /// and `H(I)` are positive definite). Its reciprocal is the loop's time constant.
    pub fn slowest_rate(&self) -> f64 {
        let Some(ev) = eigenvalues(&self.linearised()) else {
            return f64::NAN;
        };
        let r = ev
            .iter()
            .map(|z| -z.re)
            .fold(f64::INFINITY, crate::linalg::nan_min);
        if r.is_finite() && r > 0.0 {
            r
        } else {
            f64::NAN
        }
    }

    /// The default census horizon, s: [`HORIZON_TIME_CONSTANTS`] time constants of the
    /// slowest mode at the identity ([`Satellite::slowest_rate`]), at least
    /// [`MIN_HORIZON_S`], rounded up to a whole second. Ten would bring a start at the
    /// identity's doorstep within 1°; a Haar-random start may first linger near a half turn
    /// (a saddle of `φ_T`) for several more, which the other ten cover.
    pub fn census_horizon(&self) -> f64 {
        let r = self.slowest_rate();
        if !r.is_finite() {
            return MIN_HORIZON_S;
        }
        (HORIZON_TIME_CONSTANTS / r).ceil().max(MIN_HORIZON_S)
    }
}

/// The eigenvalues of the linearised loop, or `None` if the QR iteration has not converged
/// within [`EIGEN_MAX_ITERATIONS`]. nalgebra's `complex_eigenvalues` iterates without a
/// bound: on one fuzzed satellite file it spun for over a minute before the run was
/// stopped. The input was not kept; a loop matrix with an infinity in it (a stiffness that
/// overflows over a small inertia) is the likely case, and is refused before the iteration.
fn eigenvalues(a: &nalgebra::Matrix6<f64>) -> Option<Vec<nalgebra::Complex<f64>>> {
    if !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    nalgebra::linalg::Schur::try_new(*a, f64::EPSILON, EIGEN_MAX_ITERATIONS)
        .map(|s| s.complex_eigenvalues().iter().copied().collect())
}

/// The bound on the QR iterations of [`eigenvalues`]: a well-scaled 6×6 needs a few dozen.
const EIGEN_MAX_ITERATIONS: usize = 10_000;

/// Time constants of the slowest mode in the default census horizon.
pub const HORIZON_TIME_CONSTANTS: f64 = 20.0;

/// The shortest default census horizon, s.
pub const MIN_HORIZON_S: f64 = 20.0;

/// Parse and validate satellite TOML text. `file` labels errors; `stem` is the default name.
pub fn parse(text: &str, file: &str, stem: &str) -> Result<Satellite, SatelliteError> {
    let err = |name: Option<&str>, field: &str, reason: String| SatelliteError {
        file: file.to_string(),
        name: name.map(str::to_string),
        field: field.to_string(),
        reason,
    };
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| err(None, "", format!("not valid TOML: {}", e.message())))?;
    let obj = table;
    const KEYS: [&str; 6] = [
        "name",
        "inertia",
        "potential",
        "damping",
        "stiffness",
        "warp",
    ];
    if let Some(k) = obj.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(err(
            None,
            k,
            format!("unknown key (expected one of {})", KEYS.join(", ")),
        ));
    }
    let name = match obj.get("name") {
        None => stem.to_string(),
        Some(toml::Value::String(s)) if !s.trim().is_empty() => s.clone(),
        Some(v) => {
            return Err(err(
                None,
                "name",
                format!("expected a non-empty string, got {v}"),
            ));
        }
    };
    let n = Some(name.as_str());
    let get = |field: &str| -> Result<Mat3, SatelliteError> {
        let v = obj
            .get(field)
            .ok_or_else(|| err(n, field, "missing (3 rows of 3 numbers)".into()))?;
        parse::matrix(v).map_err(|r| err(n, field, r.to_string()))
    };
    let inertia = get("inertia")?;
    let potential_matrix = get("potential")?;
    let damping = get("damping")?;
    check_spd(&inertia).map_err(|e| {
        err(
            n,
            "inertia",
            format!("{e} (a rigid body's inertia is symmetric with positive principal moments)"),
        )
    })?;
    check_spd(&damping).map_err(|e| err(n, "damping", e.to_string()))?;
    let potential =
        ModifiedTrace::new(&potential_matrix).map_err(|e| err(n, "potential", e.to_string()))?;
    let scalar = |field: &str, default: f64| -> Result<f64, SatelliteError> {
        match obj.get(field) {
            None => Ok(default),
            Some(v) => match parse::number(v) {
                Ok(f) if f > 0.0 => Ok(f),
                _ => Err(err(
                    n,
                    field,
                    format!("must be a finite number > 0, got {v}"),
                )),
            },
        }
    };
    let stiffness = scalar("stiffness", 1.0)?;
    let warp = scalar("warp", default_warp(&potential))?;
    // An explicit warp must work; the default one may not (then `hybrid` is unavailable).
    let family = match SynergisticFamily::new(&potential, warp) {
        Ok(f) => Ok(f),
        Err(e) if obj.contains_key("warp") => return Err(err(n, "warp", e.to_string())),
        Err(e) => Err(e),
    };
    let body =
        RigidBody::new(&inertia).ok_or_else(|| err(n, "inertia", "must be invertible".into()))?;
    let sat = Satellite {
        name,
        file: None,
        inertia,
        potential_matrix,
        damping,
        stiffness,
        warp,
        potential,
        family,
        body,
    };
    // Finite inputs can still overflow together (a stiffness of 1e308 over a small inertia):
    // the closed loop's rates must be numbers.
    let (fast, slow) = (sat.fastest_rate(), sat.slowest_rate());
    if !(fast.is_finite() && slow.is_finite()) {
        return Err(err(
            Some(sat.name.as_str()),
            "stiffness",
            format!(
                "with this inertia, damping and stiffness the closed loop's rates are not finite \
                 (fastest {fast}, slowest {slow}): bring the values closer to each other"
            ),
        ));
    }
    Ok(sat)
}

/// Load a satellite file.
pub fn load(path: &Path) -> Result<Satellite, SatelliteError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SatelliteError {
        file: file.clone(),
        name: None,
        field: String::new(),
        reason: format!("cannot read: {e}"),
    })?;
    let base = path
        .file_name()
        .and_then(|s| s.to_str())
        .unwrap_or("satellite");
    let stem = base
        .strip_suffix(".satellite.toml")
        .or_else(|| base.strip_suffix(".toml"))
        .unwrap_or(base);
    let mut s = parse(&text, &file, stem)?;
    s.file = Some(path.to_path_buf());
    Ok(s)
}

/// A satellite by name (`robots_dir/<name>.satellite.toml`, else the bundled file of that
/// name) or by path (anything with a `/` or ending in `.toml`).
pub fn resolve(name_or_path: &str, robots_dir: &Path) -> Result<Satellite, SatelliteError> {
    let looks_like_path = name_or_path.contains('/') || name_or_path.ends_with(".toml");
    if looks_like_path {
        return load(Path::new(name_or_path));
    }
    let candidate = robots_dir.join(format!("{name_or_path}.satellite.toml"));
    if candidate.is_file() {
        return load(&candidate);
    }
    if let Some((stem, text)) = BUNDLED.iter().find(|(s, _)| *s == name_or_path) {
        return parse(text, &format!("<bundled {stem}.satellite.toml>"), stem);
    }
    Err(SatelliteError {
        file: candidate.display().to_string(),
        name: None,
        field: String::new(),
        reason: format!(
            "no satellite \"{name_or_path}\" (not in {} and not bundled: {})",
            robots_dir.display(),
            BUNDLED.map(|b| b.0).join(", ")
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_are_bounded_work_and_refuse_infinities() {
        let mut a = nalgebra::Matrix6::<f64>::zeros();
        for i in 0..6 {
            a[(i, i)] = -(i as f64) - 1.0;
        }
        let mut re: Vec<f64> = eigenvalues(&a).unwrap().iter().map(|z| z.re).collect();
        re.sort_by(f64::total_cmp);
        assert_eq!(re, vec![-6.0, -5.0, -4.0, -3.0, -2.0, -1.0]);
        a[(3, 0)] = f64::INFINITY;
        assert!(eigenvalues(&a).is_none());
        a[(3, 0)] = f64::NAN;
        assert!(eigenvalues(&a).is_none());
    }
}
