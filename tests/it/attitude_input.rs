//! Bad input never panics and always gets one line naming the file/satellite and the field:
//! satellite files (non-positive inertia, P not SPD or with repeated eigenvalues, NaN, wrong
//! lengths, …) and `natmo/attitude/{satellite}` requests (R not orthogonal within 1e-6,
//! quaternions of the wrong norm, wrong lengths, …). Good requests get the law's torque.

use std::path::Path;

use natmo::attitude::feedback::{attitude_feedback, attitude_feedback_text};
use natmo::attitude::satellite::{BUNDLED, parse};
use natmo::attitude::{Satellite, resolve};
use natmo::control::{Reference, ReferenceSample, TrackingLaw};
use natmo::so3::*;
use serde_json::{Value, json};

const GOOD: &str = r#"
inertia = [[2.0, 0, 0], [0, 3.0, 0], [0, 0, 4.0]]
potential = [[1, 0, 0], [0, 2, 0], [0, 0, 3]]
damping = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
"#;

fn with(key: &str, value: &str) -> String {
    let mut lines: Vec<String> = GOOD
        .lines()
        .filter(|l| !l.starts_with(&format!("{key} =")))
        .map(str::to_string)
        .collect();
    if !value.is_empty() {
        lines.push(format!("{key} = {value}"));
    }
    lines.join("\n")
}

fn bad_file(text: &str, field: &str, needle: &str) {
    let e = parse(text, "robots/x.satellite.toml", "x").expect_err(text);
    let msg = e.to_string();
    assert!(!msg.contains('\n'), "not one line: {msg}");
    assert!(msg.starts_with("robots/x.satellite.toml: "), "{msg}");
    assert!(
        msg.contains(&format!("{field}: ")),
        "field {field} not named: {msg}"
    );
    assert!(msg.contains(needle), "{needle:?} not in: {msg}");
}

#[test]
fn good_and_bundled_files_load() {
    let s = parse(GOOD, "robots/x.satellite.toml", "x").unwrap();
    assert_eq!(s.name, "x");
    assert_eq!(s.stiffness, 1.0);
    for (stem, text) in BUNDLED {
        let b = parse(text, stem, stem).unwrap();
        assert_eq!(b.name, stem);
        let from_dir = resolve(stem, Path::new("robots")).unwrap();
        assert_eq!(from_dir.inertia, b.inertia);
        let reply = b.to_json();
        for k in ["name", "inertia", "potential", "damping"] {
            assert!(reply.get(k).is_some(), "{k}");
        }
    }
    // A valid P whose warped family has no synergy still loads; only `hybrid` is refused.
    let spread = parse(&with("potential", "[1, 2, 10]"), "f", "f").unwrap();
    assert!(spread.family.is_err());
    let e = spread
        .check_controller(natmo::control::ControllerName::Hybrid)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("hybrid is unavailable") && !e.contains('\n'),
        "{e}"
    );
    assert!(
        spread
            .check_controller(natmo::control::ControllerName::ModifiedTrace)
            .is_ok()
    );
    assert!(s.family.is_ok());
    // Diagonal shorthand.
    let d = parse(&with("inertia", "[2.0, 3.0, 4.0]"), "f", "f").unwrap();
    assert_eq!(d.inertia, s.inertia);
}

#[test]
fn bad_satellite_files_name_the_field() {
    bad_file(
        &with("inertia", "[[-1, 0, 0], [0, 1, 0], [0, 0, 1]]"),
        "inertia",
        "positive definite",
    );
    bad_file(
        &with("inertia", "[[0, 0, 0], [0, 1, 0], [0, 0, 1]]"),
        "inertia",
        "positive definite",
    );
    bad_file(
        &with("inertia", "[[1, 0], [0, 1, 0], [0, 0, 1]]"),
        "inertia",
        "row 0: expected 3 numbers, got 2",
    );
    bad_file(
        &with("inertia", "[[1, 0, 0], [0, 1, 0]]"),
        "inertia",
        "expected 3 rows",
    );
    bad_file(
        &with("inertia", "[[nan, 0, 0], [0, 1, 0], [0, 0, 1]]"),
        "inertia",
        "finite",
    );
    bad_file(
        &with("inertia", "[[inf, 0, 0], [0, 1, 0], [0, 0, 1]]"),
        "inertia",
        "finite",
    );
    bad_file(
        &with("inertia", "[[1, \"a\", 0], [0, 1, 0], [0, 0, 1]]"),
        "inertia",
        "expected a number",
    );
    bad_file(
        &with("inertia", "[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]"),
        "inertia",
        "symmetric",
    );
    bad_file(&with("inertia", ""), "inertia", "missing");
    bad_file(
        &with("potential", "[[1, 0, 0], [0, 1, 0], [0, 0, 2]]"),
        "potential",
        "not a Morse function",
    );
    bad_file(
        &with("potential", "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]"),
        "potential",
        "not a Morse function",
    );
    bad_file(
        &with("potential", "[[1, 0, 0], [0, -2, 0], [0, 0, 3]]"),
        "potential",
        "positive definite",
    );
    bad_file(
        &with("potential", "[[1, 1, 0], [0, 2, 0], [0, 0, 3]]"),
        "potential",
        "symmetric",
    );
    bad_file(&with("potential", "[1, 2]"), "potential", "expected 3 rows");
    bad_file(
        &with("damping", "[[1, 0, 0], [0, 0, 0], [0, 0, 1]]"),
        "damping",
        "positive definite",
    );
    bad_file(&with("stiffness", "-1.0"), "stiffness", "> 0");
    bad_file(&with("stiffness", "nan"), "stiffness", "> 0");
    bad_file(&with("warp", "50.0"), "warp", "diffeomorphism");
    bad_file(&with("name", "\"\""), "name", "non-empty");
    bad_file(&with("inertai", "[1, 2, 3]"), "inertai", "unknown key");
    let e = parse("inertia = [[1, 0", "robots/x.satellite.toml", "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("not valid TOML") && !e.contains('\n'), "{e}");
    let e = resolve("no_such_satellite", Path::new("robots"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no satellite \"no_such_satellite\""), "{e}");
    let e = resolve("/nonexistent/x.satellite.toml", Path::new("robots"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("cannot read"), "{e}");
}

fn sat() -> Satellite {
    resolve("mst2011", Path::new("robots")).unwrap()
}

fn law(s: &Satellite) -> TrackingLaw {
    TrackingLaw {
        inertia: s.inertia,
        damping: s.damping,
        stiffness: s.stiffness,
        potential: s.potential.clone(),
    }
}

fn vec_of(v: &Value) -> Vec3 {
    let a: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    Vec3::new(a[0], a[1], a[2])
}

#[test]
fn feedback_requests_get_the_laws_torque() {
    let s = sat();
    let r = exp(&Vec3::new(0.4, -1.1, 2.0));
    let omega = Vec3::new(0.1, 0.2, -0.3);
    let reply = attitude_feedback(&s, &json!({"R": rows(&r), "omega": [0.1, 0.2, -0.3]})).unwrap();
    let fb = law(&s).feedback(&r, &omega, &Reference::default().sample(0.0));
    assert!((vec_of(&reply["torque"]) - fb.torque).norm() < 1e-12);
    assert!((reply["phi"].as_f64().unwrap() - s.potential.value(&r)).abs() < 1e-12);
    assert!((vec_of(&reply["e"]) - omega).norm() < 1e-15);
    for k in ["torque", "phi", "E", "e", "energy"] {
        assert!(reply.get(k).is_some(), "{k}");
    }
    // The same through a quaternion.
    let q = rotation_to_quat(&r);
    let by_quat = attitude_feedback(&s, &json!({"quat": q, "omega": [0.1, 0.2, -0.3]})).unwrap();
    assert!((vec_of(&by_quat["torque"]) - fb.torque).norm() < 1e-9);
    // A spinning reference at time t, and an explicit sample, agree with the law.
    let r0 = exp(&Vec3::new(0.2, 0.0, -0.5));
    let w = Vec3::new(0.3, 0.1, -0.2);
    let req = json!({"R": rows(&r), "omega": [0.1, 0.2, -0.3], "t": 2.5,
                     "reference": {"kind": "spin", "R0": rows(&r0), "omega": [0.3, 0.1, -0.2]}});
    let spin = Reference::Spin { r0, omega: w };
    let expect = law(&s).feedback(&r, &omega, &spin.sample(2.5));
    let got = attitude_feedback(&s, &req).unwrap();
    assert!((vec_of(&got["torque"]) - expect.torque).norm() < 1e-9);
    let d: ReferenceSample = spin.sample(2.5);
    let req = json!({"R": rows(&r), "omega": [0.1, 0.2, -0.3],
        "reference": {"kind": "sample", "D": rows(&d.attitude), "d": [d.rate.x, d.rate.y, d.rate.z],
                      "d_dot": [0.0, 0.0, 0.0]}});
    let got = attitude_feedback(&s, &req).unwrap();
    assert!((vec_of(&got["torque"]) - expect.torque).norm() < 1e-9);
    let req = json!({"R": rows(&r), "omega": [0.0, 0.0, 0.0], "reference": {"kind": "constant", "R": rows(&r)}});
    let at_goal = attitude_feedback(&s, &req).unwrap();
    assert!(
        vec_of(&at_goal["torque"]).norm() < 1e-12 && at_goal["phi"].as_f64().unwrap().abs() < 1e-12
    );
}

fn bad_request(req: Value, field: &str, needle: &str) {
    let e = attitude_feedback(&sat(), &req).expect_err(&req.to_string());
    assert_eq!(e.field, field, "{e}");
    assert_eq!(e.kind(), "bad_request");
    let msg = e.to_string();
    assert!(
        !msg.contains('\n') && msg.starts_with("satellite \"mst2011\": "),
        "{msg}"
    );
    assert!(msg.contains(needle), "{needle:?} not in {msg}");
}

#[test]
fn bad_feedback_requests_name_the_field() {
    let i = rows(&Mat3::identity());
    let mut skew = i;
    skew[0][1] = 1e-5;
    bad_request(
        json!({"R": skew, "omega": [0, 0, 0]}),
        "R",
        "not a rotation",
    );
    let mut slightly = i;
    slightly[0][1] = 1e-8;
    assert!(attitude_feedback(&sat(), &json!({"R": slightly, "omega": [0, 0, 0]})).is_ok());
    bad_request(
        json!({"R": [[-1, 0, 0], [0, 1, 0], [0, 0, 1]], "omega": [0, 0, 0]}),
        "R",
        "reflection",
    );
    bad_request(
        json!({"R": [[1, 0, 0], [0, 1, 0]], "omega": [0, 0, 0]}),
        "R",
        "expected 3 rows",
    );
    bad_request(
        json!({"R": [[1, 0], [0, 1, 0], [0, 0, 1]], "omega": [0, 0, 0]}),
        "R",
        "row 0",
    );
    bad_request(
        json!({"R": "I", "omega": [0, 0, 0]}),
        "R",
        "expected 3 rows",
    );
    bad_request(
        json!({"quat": [1.0, 0.01, 0, 0], "omega": [0, 0, 0]}),
        "quat",
        "not a unit quaternion",
    );
    bad_request(
        json!({"quat": [1.0, 0, 0], "omega": [0, 0, 0]}),
        "quat",
        "expected 4 numbers",
    );
    bad_request(
        json!({"quat": [1, 0, 0, 0], "R": i, "omega": [0, 0, 0]}),
        "R",
        "not both",
    );
    bad_request(json!({"omega": [0, 0, 0]}), "R", "missing");
    bad_request(json!({"R": i}), "omega", "missing");
    bad_request(
        json!({"R": i, "omega": [0, 0]}),
        "omega",
        "expected 3 numbers, got 2",
    );
    bad_request(json!({"R": i, "omega": [0, "x", 0]}), "omega", "entry 1");
    bad_request(
        json!({"R": i, "omega": [0, 0, 0], "t": "soon"}),
        "t",
        "expected a number",
    );
    bad_request(
        json!({"R": i, "omega": [0, 0, 0], "reference": 3}),
        "reference",
        "object",
    );
    bad_request(
        json!({"R": i, "omega": [0, 0, 0], "reference": {"kind": "wobble"}}),
        "reference.kind",
        "unknown kind",
    );
    bad_request(
        json!({"R": i, "omega": [0, 0, 0], "reference": {}}),
        "reference.kind",
        "missing",
    );
    bad_request(
        json!({"R": i, "omega": [0, 0, 0], "reference": {"kind": "spin"}}),
        "reference.omega",
        "missing",
    );
    bad_request(
        json!({"R": i, "omega": [0, 0, 0], "reference": {"kind": "sample", "D": skew, "d": [0, 0, 0], "d_dot": [0, 0, 0]}}),
        "reference.D",
        "not a rotation",
    );
    bad_request(
        json!({"R": i, "omega": [0, 0, 0], "reference": {"kind": "constant", "quat": [2, 0, 0, 0]}}),
        "reference.quat",
        "not a unit quaternion",
    );
    bad_request(json!([1, 2, 3]), "request", "JSON object");
    let e = attitude_feedback_text(&sat(), "{\"R\": [[1e400, 0, 0]]}").unwrap_err();
    assert_eq!(e.field, "request");
    let e = attitude_feedback_text(&sat(), "not json").unwrap_err();
    assert!(e.to_string().contains("not valid JSON"));
}
