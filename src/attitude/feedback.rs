//! The `natmo/attitude/{satellite}` request as a pure function, for the bus to call:
//! `{"R" or "quat", "omega", "t"?, "reference"?}` → `{"torque", "phi", "E", "e", "energy"}`.
//!
//! - `R`: 3×3 rows, orthogonal within 1e-6 with positive determinant (the nearest rotation is
//!   used); or `quat` `[w, x, y, z]` of norm 1 within 1e-6. Body to world.
//! - `omega`: body angular velocity, rad/s. `t`: time, s (default 0).
//! - `reference`: `{"kind": "constant", "R"}` (or `"quat"`), `{"kind": "spin", "R0", "omega"}`
//!   (`D(t) = R0·exp(t J(omega))`), `{"kind": "sample", "D", "d", "d_dot"}`, or the extension
//!   `{"kind": "sinusoid", "R0"?, "u", "amp_u", "freq_u", "v", "amp_v", "freq_v"}` (see
//!   [`Sinusoid`]); default constant identity.
//! - Reply: `torque` (N·m, body) is the paper's law, which makes the error obey the closed
//!   loop (2) exactly; `phi = φ_T(E)`; `E = Dᵀ R`; `e = omega − Eᵀ d`;
//!   `energy = ½ eᵀ M e + k_p φ_T(E)` (J).

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};

use super::parse::{self, NumTree};
use super::satellite::Satellite;
use crate::control::{Reference, ReferenceSample, Sinusoid, TrackingLaw};
use crate::so3::{Mat3, quat_checked, quat_to_rotation, rotation_from_rows, rows};

/// A `natmo/attitude/{satellite}` request, for clients that build it in Rust. Exactly one of
/// `R` and `quat` is given. `reference` is one of the objects of
/// this module's (`{"kind": "constant" | "spin" | "sample" | "sinusoid", ...}`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttitudeRequest {
    /// The attitude, rows (body to world).
    #[serde(rename = "R", default, skip_serializing_if = "Option::is_none")]
    pub r: Option<[[f64; 3]; 3]>,
    /// The attitude as a unit quaternion `[w, x, y, z]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quat: Option<[f64; 4]>,
    /// Body angular velocity, rad/s.
    pub omega: [f64; 3],
    /// Time, s (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
    /// The reference (default: constant identity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<Value>,
}

/// A `natmo/attitude/{satellite}` reply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttitudeReply {
    /// Body torque, N·m.
    pub torque: [f64; 3],
    /// `φ_T(E)`.
    pub phi: f64,
    /// The attitude error `E = DᵀR`, rows.
    #[serde(rename = "E")]
    pub e_mat: [[f64; 3]; 3],
    /// The rate error `e = ω − Eᵀd`, rad/s.
    pub e: [f64; 3],
    /// `½ eᵀMe + k_p φ_T(E)`, J.
    pub energy: f64,
}

/// Orthogonality (and quaternion norm) tolerance of requests.
pub const ROTATION_TOLERANCE: f64 = 1e-6;

/// A bad request: `satellite "<name>": <field>: <reason>`; its kind on the bus is
/// `bad_request`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("satellite \"{satellite}\": {field}: {reason}")]
pub struct FeedbackError {
    /// The satellite.
    pub satellite: String,
    /// The request field (`R`, `reference.omega`, …).
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl FeedbackError {
    /// The bus error kind.
    pub fn kind(&self) -> &'static str {
        "bad_request"
    }
}

fn rotation(
    obj: &Map<String, Value>,
    key: &str,
    qkey: &str,
) -> Result<Option<Mat3>, (String, String)> {
    match (obj.get(key), obj.get(qkey)) {
        (Some(_), Some(_)) => Err((key.into(), format!("give either {key} or {qkey}, not both"))),
        (Some(v), None) => {
            let r = parse::rows3(v).map_err(|e| (key.to_string(), e.to_string()))?;
            rotation_from_rows(&r, ROTATION_TOLERANCE)
                .map(Some)
                .map_err(|e| (key.to_string(), e.to_string()))
        }
        (None, Some(v)) => {
            let q = parse::array::<Value, 4>(v).map_err(|e| (qkey.to_string(), e.to_string()))?;
            let q = quat_checked(&q, ROTATION_TOLERANCE)
                .map_err(|e| (qkey.to_string(), e.to_string()))?;
            Ok(Some(quat_to_rotation(&q)))
        }
        (None, None) => Ok(None),
    }
}

fn reference(v: &Value) -> Result<Reference, (String, String)> {
    let f = |k: &str| format!("reference.{k}");
    let obj = v.as_object().ok_or_else(|| {
        (
            "reference".to_string(),
            format!("expected an object, got {}", v.show()),
        )
    })?;
    let kind = obj.get("kind").and_then(Value::as_str).ok_or_else(|| {
        (
            f("kind"),
            "missing: one of constant, spin, sample, sinusoid".into(),
        )
    })?;
    let need = |k: &str| -> Result<&Value, (String, String)> {
        obj.get(k).ok_or_else(|| (f(k), "missing".into()))
    };
    let vec = |k: &str| parse::vec3(need(k)?).map_err(|e| (f(k), e.to_string()));
    let num = |k: &str| parse::number(need(k)?).map_err(|e| (f(k), e.to_string()));
    let rot = |k: &str, q: &str| -> Result<Option<Mat3>, (String, String)> {
        rotation(obj, k, q).map_err(|(field, e)| (f(&field), e))
    };
    match kind {
        "constant" => Ok(Reference::Constant(
            rot("R", "quat")?.unwrap_or_else(Mat3::identity),
        )),
        "spin" => Ok(Reference::Spin {
            r0: rot("R0", "quat0")?.unwrap_or_else(Mat3::identity),
            omega: vec("omega")?,
        }),
        "sample" => {
            let d = rot("D", "quat")?.ok_or_else(|| (f("D"), "missing".to_string()))?;
            Ok(Reference::Sample(ReferenceSample {
                attitude: d,
                rate: vec("d")?,
                rate_dot: vec("d_dot")?,
            }))
        }
        "sinusoid" => {
            let unit = |k: &str| {
                let a = vec(k)?;
                let n = a.norm();
                if n > 1e-9 {
                    Ok(a / n)
                } else {
                    Err((f(k), "must be a non-zero axis".to_string()))
                }
            };
            Ok(Reference::Sinusoid(Sinusoid {
                r0: rot("R0", "quat0")?.unwrap_or_else(Mat3::identity),
                u: unit("u")?,
                amp_u: num("amp_u")?,
                freq_u: num("freq_u")?,
                v: unit("v")?,
                amp_v: num("amp_v")?,
                freq_v: num("freq_v")?,
            }))
        }
        other => Err((
            f("kind"),
            format!("unknown kind \"{other}\" (expected constant, spin, sample or sinusoid)"),
        )),
    }
}

/// Answer one `natmo/attitude/{satellite}` request (see the module docs).
pub fn attitude_feedback(sat: &Satellite, request: &Value) -> Result<Value, FeedbackError> {
    let bad = |(field, reason): (String, String)| FeedbackError {
        satellite: sat.name.clone(),
        field,
        reason,
    };
    let obj = request.as_object().ok_or_else(|| {
        bad((
            "request".into(),
            format!("expected a JSON object, got {}", request.show()),
        ))
    })?;
    const KEYS: [&str; 5] = ["R", "quat", "omega", "t", "reference"];
    if let Some(k) = obj.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(bad((
            k.clone(),
            format!("unknown field (expected one of {})", KEYS.join(", ")),
        )));
    }
    let r = rotation(obj, "R", "quat").map_err(bad)?.ok_or_else(|| {
        bad((
            "R".into(),
            "missing (give R as 3 rows or quat as [w, x, y, z])".into(),
        ))
    })?;
    let omega = obj
        .get("omega")
        .ok_or_else(|| bad(("omega".into(), "missing (3 numbers, rad/s)".into())))?;
    let omega = parse::vec3(omega).map_err(|e| bad(("omega".into(), e.to_string())))?;
    let t = match obj.get("t") {
        None | Some(Value::Null) => 0.0,
        Some(v) => parse::number(v).map_err(|e| bad(("t".into(), e.to_string())))?,
    };
    let reference = match obj.get("reference") {
        None | Some(Value::Null) => Reference::default(),
        Some(v) => reference(v).map_err(bad)?,
    };
    let law = TrackingLaw {
        inertia: sat.inertia,
        damping: sat.damping,
        stiffness: sat.stiffness,
        potential: sat.potential.clone(),
    };
    let fb = law.feedback(&r, &omega, &reference.sample(t));
    let energy = law.energy(&fb.e_mat, &fb.e);
    // Finite inputs can overflow together (a rate of 1e308): refuse, naming them.
    if !(fb.torque.iter().all(|x| x.is_finite()) && fb.phi.is_finite() && energy.is_finite()) {
        return Err(bad((
            "omega".into(),
            format!(
                "the torque or the energy overflows at omega = [{}, {}, {}], t = {t} (a rate, or the reference's, too large)",
                omega.x, omega.y, omega.z
            ),
        )));
    }
    Ok(json!({
        "torque": [fb.torque.x, fb.torque.y, fb.torque.z],
        "phi": fb.phi,
        "E": rows(&fb.e_mat),
        "e": [fb.e.x, fb.e.y, fb.e.z],
        "energy": energy,
    }))
}

/// [`attitude_feedback`] on a JSON text (the bus payload).
pub fn attitude_feedback_text(sat: &Satellite, text: &str) -> Result<Value, FeedbackError> {
    let v: Value = serde_json::from_str(text).map_err(|e| FeedbackError {
        satellite: sat.name.clone(),
        field: "request".into(),
        reason: format!("not valid JSON: {e}"),
    })?;
    attitude_feedback(sat, &v)
}
