//! `natmo robot` and `natmo arm-sim`: JSON shapes, exit codes and one-line errors.

use std::path::Path;

use crate::common::natmo;

#[test]
fn robot_json_has_the_contract_fields() {
    let v = natmo(["robot", "robots/rr.urdf", "--q", "0.3,-0.5", "--json"]).json();
    for k in ["joints", "links", "ee", "jacobian", "gravity"] {
        assert!(v.get(k).is_some(), "{k}");
    }
    assert_eq!(v["jacobian"].as_array().unwrap().len(), 6);
    assert!(v["joints"][0]["lower"].is_null());
    let v = natmo([
        "robot",
        "robots/rr.urdf",
        "--target",
        "0.9,0.7,0",
        "--census",
        "--json",
    ])
    .json();
    assert_eq!(v["critical_points"].as_array().unwrap().len(), 6);
    for k in ["tau", "phi", "grad", "ee"] {
        assert!(v["arm"].get(k).is_some(), "{k}");
    }
}

#[test]
fn ur5_meshes_resolve_through_package_path() {
    let erd = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/urdf/example-robot-data");
    let urdf = erd.join("robots/ur_description/urdf/ur5_robot.urdf");
    let pp = format!("example-robot-data={}", erd.display());
    natmo(["robot", urdf.to_str().unwrap(), "--ee", "tool0"])
        .args(["--package-path", &pp, "--json"])
        .run()
        .expect(0);
    natmo(["robot", "robots/ur5.urdf", "--json"])
        .run()
        .expect(0);
}

#[test]
fn urdfs_with_several_leaves_print_fk_without_ee_and_name_the_link() {
    for (urdf, want) in [
        ("tests/data/urdf/natmo/ur3_like.urdf", "ee_link"),
        (
            "tests/data/urdf/natmo/kinova_like.urdf",
            "j2n6s300_link_finger_tip_1",
        ),
    ] {
        let r = natmo(["robot", urdf, "--json"]).run();
        let (v, err) = (r.json(), &r.stderr);
        assert_eq!(v["ee"], want, "{urdf}");
        assert!(
            v["links"].as_object().unwrap().len() > 8,
            "{urdf}: FK of every link"
        );
        assert!(
            err.contains(&format!("end effector \"{want}\"")),
            "{urdf}: the choice is said on stderr: {err}"
        );
        // --ee still overrides.
        let r = natmo(["robot", urdf, "--ee", "tool0", "--json"]).run();
        if urdf.contains("ur3") {
            assert_eq!(r.json()["ee"], "tool0");
        } else {
            r.expect(2); // no such link
        }
    }
}

#[test]
fn a_census_with_an_unreachable_target_exits_1_and_names_the_limits() {
    let v = natmo([
        "robot",
        "tests/data/urdf/natmo/rr_limited.urdf",
        "--target",
        "-0.9,0.7,0",
        "--census",
        "--json",
    ])
    .run()
    .expect(1)
    .stdout_json();
    assert_eq!(v["census"]["reachable_within_limits"], false);
    assert!(
        !v["census"]["boundary_minimum"]["limits"]
            .as_array()
            .unwrap()
            .is_empty()
    );
}

#[test]
fn arm_sim_reaches() {
    let v = natmo(["arm-sim", "robots/rr.urdf", "--json", "--no-trajectory"]).json();
    assert_eq!(v["runs"][0]["reached"], true);
}

const BAD: &[(&str, &str)] = &[
    (
        "<robot name=\"x\"><link name=\"a\"></robot",
        "malformed URDF",
    ),
    (
        r#"<robot name="x"><link name="a"/><joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#,
        "joint \"j\": child link \"b\" is not defined",
    ),
    (
        r#"<robot name="x"><link name="a"/><link name="b"/><link name="c"/><joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#,
        "roots",
    ),
    (
        r#"<robot name="x"><link name="r"/><link name="a"/><link name="b"/><joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint><joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#,
        "cycle",
    ),
    (
        r#"<robot name="x"><link name="a"/><link name="b"><inertial><mass value="-1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
        "link \"b\": inertial: mass -1 must be > 0",
    ),
    (
        r#"<robot name="x"><link name="a"/><link name="b"><inertial><mass value="1e308"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
        "link \"b\": inertial: mass is too large (|1e308| > 1e9)",
    ),
    (
        r#"<robot name="x"><link name="a"/><link name="b"/><joint name="j" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1e300" upper="1" effort="1" velocity="1"/></joint></robot>"#,
        "joint \"j\": limit lower is too large (|-1e300| > 1e9); omit the bound",
    ),
    (
        r#"<robot name="x"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="-1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
        "negative principal moment",
    ),
    (
        r#"<robot name="x"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="NaN 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
        "joint \"j\": origin xyz",
    ),
    (
        r#"<robot name="x"><link name="a"><collision><geometry><box size="1 1 1"/></geometry></collision></link></robot>"#,
        "no movable joint",
    ),
    (
        r#"<robot name="x"><link name="a"/><link name="b"/><joint name="j" type="floating"><parent link="a"/><child link="b"/></joint></robot>"#,
        "type floating is not supported",
    ),
    (
        r#"<robot name="x"><link name="a"><collision><geometry><mesh filename="package://nowhere/m.stl"/></geometry></collision></link><link name="b"/><joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>"#,
        "mesh \"package://nowhere/m.stl\" not found",
    ),
];

#[test]
fn bad_urdfs_exit_2_with_one_line_naming_the_element() {
    let dir = std::env::temp_dir().join(format!("natmo-robot-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (i, (text, want)) in BAD.iter().enumerate() {
        let p = dir.join(format!("bad{i}.urdf"));
        std::fs::write(&p, text).unwrap();
        let line = natmo(["robot"]).arg(&p).error(2);
        assert!(line.contains(want), "case {i}: {line}");
        assert!(!line.contains("panicked"));
    }
    natmo(["robot", "robots/rr.urdf", "--q", "1,nan"]).error(2);
    natmo(["robot", "robots/rr.urdf", "--q", "1"]).error(2);
    natmo(["robot", "robots/rr.urdf", "--ee", "nope"]).error(2);
}

const IIWA: &str =
    "tests/data/urdf/drake_models/iiwa_description/urdf/iiwa14_spheres_collision.urdf";

/// A URDF without an `.arm.toml` (drake's iiwa14, as a new user would try it) gets default
/// gains from its inertia along the motion, printed in one line, and arrives within the
/// default 10 s.
#[test]
fn an_arm_without_arm_toml_gets_gains_that_settle_within_the_default_time() {
    assert!(
        !Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(IIWA.replace(".urdf", ".arm.toml"))
            .exists()
    );
    for target in ["0.5,0.2,0.6", "0.4,-0.3,0.5", "0.2,0.5,0.2"] {
        let r = natmo([
            "arm-sim",
            IIWA,
            "--target",
            target,
            "--json",
            "--no-trajectory",
        ])
        .run();
        let (v, err) = (r.json(), &r.stderr);
        let run = &v["runs"][0];
        assert_eq!(run["reached"], true, "{target}: {run}");
        assert!(run["time_s"].as_f64().unwrap() < 10.0, "{target}: {run}");
        // The choice, one line on stderr and in the JSON, with the gains used.
        let notes: Vec<&str> = err
            .lines()
            .filter(|l| l.contains("default gains"))
            .collect();
        assert_eq!(notes.len(), 1, "{err}");
        let (kp, kd) = (v["kp"].as_f64().unwrap(), v["kd"].as_f64().unwrap());
        assert!(
            notes[0].contains(&format!("kp = {kp:.4}, kd = {kd:.4}")),
            "{}",
            notes[0]
        );
        assert!(notes[0].ends_with(v["gains_note"].as_str().unwrap()));
        assert!(
            notes[0].contains("damping ratio at 1.00 or more"),
            "{}",
            notes[0]
        );
    }
    // Given gains, no choice is made or printed.
    let r = natmo([
        "arm-sim",
        IIWA,
        "--target",
        "0.5,0.2,0.6",
        "--json",
        "--no-trajectory",
    ])
    .args(["--kp", "500", "--kd", "4"])
    .run();
    let v = r.json();
    assert!(!r.stderr.contains("default gains"), "{}", r.stderr);
    assert_eq!(
        (v["kp"].as_f64(), v["kd"].as_f64()),
        (Some(500.0), Some(4.0))
    );
    assert!(v.get("gains_note").is_none());
}

/// The bundled arms keep their `.arm.toml` gains: no default is chosen for them.
#[test]
fn bundled_arms_keep_their_arm_toml_gains() {
    for (name, kp, kd) in [
        ("rr", 20.0, 6.0),
        ("planar3", 30.0, 4.0),
        ("scara", 1000.0, 20.0),
        ("ur5", 800.0, 30.0),
        ("panda", 400.0, 10.0),
    ] {
        let urdf = format!("robots/{name}.urdf");
        let r = natmo(["arm-sim", &urdf, "--json", "--no-trajectory"]).run();
        let v = r.json();
        assert!(!r.stderr.contains("default gains"), "{name}: {}", r.stderr);
        assert_eq!(
            (v["kp"].as_f64(), v["kd"].as_f64()),
            (Some(kp), Some(kd)),
            "{name}"
        );
        assert_eq!(v["runs"][0]["reached"], true, "{name}");
    }
}
