//! World files: every bad input gives its named one-line error; star fits contain their
//! obstacles and are tight; fitted β has correct analytic derivatives.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use natmo::geometry::Implicit;
use natmo::scalar::Jet2;
use natmo::world::{AnyWorld, Boundary, World, load, parse};

static COUNTER: AtomicUsize = AtomicUsize::new(0);

fn tmp_dir() -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::SeqCst);
    let d = std::env::temp_dir()
        .join(format!("natmo-world-files-{}", std::process::id()))
        .join(format!("t{n}"));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Write `text` as `<tmp>/<stem>.toml` (plus extra files) and load it.
fn load_text(
    stem: &str,
    text: &str,
    extra: &[(&str, &str)],
) -> (PathBuf, Result<AnyWorld, String>) {
    let d = tmp_dir();
    for (name, body) in extra {
        std::fs::write(d.join(name), body).expect("write extra");
    }
    let p = d.join(format!("{stem}.toml"));
    std::fs::write(&p, text).expect("write world");
    let r = load(&p).map_err(|e| e.to_string());
    (p, r)
}

/// The world must be rejected with a one-line message naming the file and containing every
/// keyword.
fn rejects(text: &str, keywords: &[&str]) -> String {
    rejects_with(text, &[], keywords)
}

fn rejects_with(text: &str, extra: &[(&str, &str)], keywords: &[&str]) -> String {
    let (p, r) = load_text("bad", text, extra);
    let msg = match r {
        Ok(_) => panic!("accepted a bad world:\n{text}"),
        Err(m) => m,
    };
    assert!(!msg.contains('\n'), "multi-line message: {msg}");
    assert!(
        msg.starts_with(&p.display().to_string()),
        "no path in: {msg}"
    );
    for k in keywords {
        assert!(msg.contains(k), "`{k}` missing in: {msg}");
    }
    msg
}

fn world2(text: &str) -> World<2> {
    match load_text("w", text, &[]).1 {
        Ok(AnyWorld::D2(w)) => w,
        Ok(_) => panic!("not 2-D"),
        Err(e) => panic!("rejected: {e}"),
    }
}

fn world3(text: &str, extra: &[(&str, &str)]) -> World<3> {
    match load_text("w", text, extra).1 {
        Ok(AnyWorld::D3(w)) => w,
        Ok(_) => panic!("not 3-D"),
        Err(e) => panic!("rejected: {e}"),
    }
}

const HEAD2: &str = "dim = 2\ndestination = [0.0, -8.0]\n[workspace]\nshape = \"ball\"\ncenter = [0, 0]\nradius = 10\n";
const HEAD3: &str = "dim = 3\ndestination = [0.0, 0.0, -8.0]\n[workspace]\nshape = \"ball\"\ncenter = [0, 0, 0]\nradius = 10\n";

fn with2(obstacles: &str) -> String {
    format!("{HEAD2}{obstacles}")
}

fn with3(obstacles: &str) -> String {
    format!("{HEAD3}{obstacles}")
}

// ---------------------------------------------------------------------------------------
// bad inputs

#[test]
fn missing_and_unreadable_files() {
    let p = tmp_dir().join("nope.toml");
    let e = load(&p).unwrap_err().to_string();
    assert!(
        e.starts_with(&p.display().to_string()) && e.contains("cannot read"),
        "{e}"
    );
    let e = load(&tmp_dir()).unwrap_err().to_string(); // a directory
    assert!(e.contains("cannot read"), "{e}");
}

#[test]
fn syntax_and_keys() {
    rejects("dim = = 2", &["not a valid TOML", "line 1"]);
    rejects(&format!("colour = 1\n{HEAD2}"), &["unknown key `colour`"]);
    rejects(&format!("{HEAD2}colour = 1\n"), &["workspace", "colour"]);
    rejects(
        &with2("[[obstacles]]\nname = \"rock\"\nshape = \"ball\"\ncenter = [3, 0]\nradiuss = 1\n"),
        &["obstacle \"rock\"", "radiuss"],
    );
    rejects(
        &with2("[[obstacles]]\nshape = \"blob\"\ncenter = [3, 0]\n"),
        &["obstacle \"obstacle-0\"", "blob"],
    );
    rejects(
        &with2("[[obstacles]]\ncenter = [3, 0]\nradius = 1\n"),
        &["obstacle \"obstacle-0\"", "shape"],
    );
    rejects(
        &format!("{HEAD2}[tuning]\nk = 6\nmu = 1\n"),
        &["tuning", "mu"],
    );
    rejects(
        "dim = 4\ndestination = [0, 0]\n[workspace]\nshape = \"ball\"\ncenter = [0, 0]\nradius = 1\n",
        &["dim", "2 or 3"],
    );
    rejects("dim = 2\ndestination = [0, 0]\n", &["workspace"]);
    rejects(
        &HEAD2.replace("radius = 10\n", "radius = 10\nname = \"w\"\n"),
        &["workspace", "name"],
    );
    rejects(
        &with2(
            "[[obstacles]]\nname = \"a\"\nshape = \"ball\"\ncenter = [3, 0]\nradius = 1\n[[obstacles]]\nname = \"a\"\nshape = \"ball\"\ncenter = [-3, 0]\nradius = 1\n",
        ),
        &["obstacle \"a\"", "same name"],
    );
}

#[test]
fn vectors_numbers_and_sizes() {
    rejects(
        &with2("[[obstacles]]\nname = \"r\"\nshape = \"ball\"\ncenter = [3, 0, 1]\nradius = 1\n"),
        &["obstacle \"r\"", "center must have 2 numbers"],
    );
    rejects(
        &HEAD2.replace("[0.0, -8.0]", "[0.0]"),
        &["destination", "2 numbers"],
    );
    rejects(
        &with2("[[obstacles]]\nname = \"r\"\nshape = \"ball\"\ncenter = [3, 0]\nradius = nan\n"),
        &["obstacle \"r\"", "radius", "finite"],
    );
    rejects(
        &with2("[[obstacles]]\nname = \"r\"\nshape = \"ball\"\ncenter = [inf, 0]\nradius = 1\n"),
        &["obstacle \"r\"", "center[0]", "finite"],
    );
    rejects(
        &HEAD2.replace("[0.0, -8.0]", "[nan, 0.0]"),
        &["destination", "finite"],
    );
    rejects(
        &with2("[[obstacles]]\nname = \"r\"\nshape = \"ball\"\ncenter = [3, 0]\nradius = -1\n"),
        &["obstacle \"r\"", "radius must be > 0"],
    );
    rejects(
        &HEAD2.replace("radius = 10", "radius = 0"),
        &["workspace", "radius must be > 0"],
    );
    rejects(
        &with2(
            "[[obstacles]]\nname = \"b\"\nshape = \"cuboid\"\ncenter = [3, 0]\nhalf_extents = [1, 0]\n",
        ),
        &["obstacle \"b\"", "half_extents[1] must be > 0"],
    );
    rejects(
        &with2(
            "[[obstacles]]\nname = \"b\"\nshape = \"ellipse\"\ncenter = [3, 0]\nsemi_axes = [1, -2]\n",
        ),
        &["obstacle \"b\"", "semi_axes[1] must be > 0"],
    );
    rejects(
        &format!("{HEAD2}[tuning]\nk = 0.5\n"),
        &["tuning", "k must be >= 1"],
    );
    rejects(
        &format!("{HEAD2}[tuning]\nlambda = -1\n"),
        &["tuning", "lambda must be > 0"],
    );
    rejects(
        &format!("{HEAD2}[tuning]\nlambda = inf\n"),
        &["tuning", "finite"],
    );
    // The whole range the tuner searches is accepted, and no more.
    rejects(
        &format!("{HEAD2}[tuning]\nlambda = 1e41\n"),
        &["tuning", "lambda is too large", "1e40"],
    );
    rejects(
        &format!("{HEAD2}[tuning]\ntransform = \"round\"\n"),
        &[
            "tuning",
            "transform must be \"compact\", \"normalized\" or \"analytic\"",
            "round",
        ],
    );
    rejects(
        &format!("{HEAD2}[tuning]\ntransform = \"compact\"\nlambda = 10.0\n"),
        &[
            "tuning",
            "lambda is a parameter of transform = \"analytic\" or \"normalized\"",
        ],
    );
    rejects(
        &with2(
            "[[obstacles]]\nname = \"b\"\nshape = \"cuboid\"\ncenter = [3, 0]\nhalf_extents = [1, 1]\nrpy = [0, 0, 1]\n",
        ),
        &["obstacle \"b\"", "`angle`"],
    );
    rejects(
        &with3(
            "[[obstacles]]\nname = \"b\"\nshape = \"cuboid\"\ncenter = [3, 0, 0]\nhalf_extents = [1, 1, 1]\nangle = 1\n",
        ),
        &["obstacle \"b\"", "`rpy` or `quat`"],
    );
    rejects(
        &with3(
            "[[obstacles]]\nname = \"b\"\nshape = \"cuboid\"\ncenter = [3, 0, 0]\nhalf_extents = [1, 1, 1]\nquat = [2, 0, 0, 0]\n",
        ),
        &["obstacle \"b\"", "unit quaternion"],
    );
    rejects(
        &with3("[[obstacles]]\nname = \"p\"\nshape = \"polygon\"\nvertices = [[0, 0, 0]]\n"),
        &["obstacle \"p\"", "2-D"],
    );
    rejects(
        &with2("[[obstacles]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"x.obj\"\n"),
        &["obstacle \"m\"", "3-D"],
    );
}

const SQUARE_CW: &str = "vertices = [[2, 2], [2, 4], [4, 4], [4, 2]]\n";

#[test]
fn degenerate_and_non_star_shapes() {
    rejects(
        &with2(
            "[[obstacles]]\nname = \"p\"\nshape = \"polygon\"\nvertices = [[1, 1], [2, 2], [3, 3]]\n",
        ),
        &["obstacle \"p\"", "zero area"],
    );
    rejects(
        &with2(&format!(
            "[[obstacles]]\nname = \"p\"\nshape = \"polygon\"\n{SQUARE_CW}"
        )),
        &["obstacle \"p\"", "counter-clockwise"],
    );
    rejects(
        &with2(
            "[[obstacles]]\nname = \"p\"\nshape = \"polygon\"\nvertices = [[0, 0], [3, 2], [3, 0], [0, 1]]\n",
        ),
        &["obstacle \"p\"", "self-intersecting"],
    );
    // a U: no point sees both arms
    rejects(
        &with2(
            "[[obstacles]]\nname = \"u\"\nshape = \"polygon\"\nvertices = [[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3]]\n",
        ),
        &["obstacle \"u\"", "not star-shaped"],
    );
    // an L about a centre in one arm
    rejects(
        &with2(
            "[[obstacles]]\nname = \"l\"\nshape = \"polygon\"\nvertices = [[0, 0], [3, 0], [3, 1], [1, 1], [1, 3], [0, 3]]\ncenter = [2.5, 0.5]\n",
        ),
        &["obstacle \"l\"", "not star-shaped about its centre"],
    );
    rejects(
        &with2(
            "[[obstacles]]\nname = \"l\"\nshape = \"polygon\"\nvertices = [[0, 0], [3, 0], [3, 1], [1, 1], [1, 3], [0, 3]]\ncenter = [5, 5]\n",
        ),
        &["obstacle \"l\"", "not inside"],
    );
    rejects(
        &with3(
            "[[obstacles]]\nname = \"h\"\nshape = \"polyhedron\"\npoints = [[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]]\n",
        ),
        &["obstacle \"h\"", "collinear"],
    );
    rejects(
        &with3(
            "[[obstacles]]\nname = \"h\"\nshape = \"polyhedron\"\npoints = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]\n",
        ),
        &["obstacle \"h\"", "coplanar"],
    );
}

#[test]
fn mesh_file_errors() {
    let w = with3("[[obstacles]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"missing.obj\"\n");
    let msg = rejects(&w, &["obstacle \"m\"", "not found", "missing.obj"]);
    assert!(
        msg.contains("t") && msg.matches("missing.obj").count() == 1,
        "{msg}"
    );
    // flat: a doubled triangle pair (closed but zero volume)
    let flat = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 3 2 4\nf 1 3 2\nf 3 4 2\n";
    rejects_with(
        &with3("[[obstacles]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"flat.obj\"\n"),
        &[("flat.obj", flat)],
        &["obstacle \"m\"", "flat"],
    );
    // open: an octahedron missing a face
    let (v, f) = octahedron_obj(1.0);
    let open: String = v.clone()
        + &f.lines()
            .skip(1)
            .map(|l| format!("{l}\n"))
            .collect::<String>();
    rejects_with(
        &with3("[[obstacles]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"o.obj\"\n"),
        &[("o.obj", &open)],
        &["obstacle \"m\"", "not closed"],
    );
    // a U prism is not star-shaped
    let u = [
        [0.0, 0.0],
        [3.0, 0.0],
        [3.0, 3.0],
        [2.0, 3.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 3.0],
        [0.0, 3.0],
    ];
    let obj = prism_obj(&u, [1.5, 0.5], -1.0, 1.0);
    rejects_with(
        &with3("[[obstacles]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"u.obj\"\n"),
        &[("u.obj", &obj)],
        &["obstacle \"m\"", "not star-shaped"],
    );
    rejects(
        &with3("[[obstacles]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"x.ply\"\n"),
        &["obstacle \"m\"", ".obj or .stl"],
    );
}

#[test]
fn placement_errors() {
    rejects(
        &with2(
            "[[obstacles]]\nname = \"a\"\nshape = \"ball\"\ncenter = [3, 0]\nradius = 2\n[[obstacles]]\nname = \"b\"\nshape = \"cuboid\"\ncenter = [5.5, 0]\nhalf_extents = [1, 1]\n",
        ),
        &["obstacle \"a\"", "overlaps obstacle \"b\""],
    );
    // one polygon inside another (boundaries do not cross)
    rejects(
        &with2(
            "[[obstacles]]\nname = \"big\"\nshape = \"polygon\"\nvertices = [[-4, -4], [4, -4], [4, 4], [0, 1], [-4, 4]]\n[[obstacles]]\nname = \"small\"\nshape = \"ellipse\"\ncenter = [0, -2]\nsemi_axes = [1, 0.5]\n",
        ),
        &["obstacle \"big\"", "obstacle \"small\""],
    );
    rejects(
        &with2("[[obstacles]]\nname = \"a\"\nshape = \"ball\"\ncenter = [9, 0]\nradius = 2\n"),
        &["obstacle \"a\"", "leaves the workspace"],
    );
    rejects(
        &with2("[[obstacles]]\nname = \"far\"\nshape = \"ball\"\ncenter = [30, 0]\nradius = 2\n"),
        &["obstacle \"far\"", "leaves the workspace"],
    );
    rejects(
        &with2("[[obstacles]]\nname = \"rock\"\nshape = \"ball\"\ncenter = [0, -8]\nradius = 1\n"),
        &["destination", "inside obstacle \"rock\""],
    );
    rejects(
        &HEAD2.replace("[0.0, -8.0]", "[0.0, -12.0]"),
        &["destination", "outside the workspace"],
    );
    rejects(
        &with3(
            "[[obstacles]]\nname = \"a\"\nshape = \"capsule\"\ncenter = [0, 0, 0]\nhalf_height = 2\nradius = 1\n[[obstacles]]\nname = \"b\"\nshape = \"ellipsoid\"\ncenter = [0, 0, 1.5]\nsemi_axes = [1, 1, 1]\nrpy = [1.5707963, 0, 0]\n",
        ),
        &["obstacle \"a\"", "obstacle \"b\""],
    );
}

#[test]
fn fitted_envelopes_that_overlap_are_named() {
    // two squares 0.02 apart: true shapes disjoint, fitted envelopes (several % of the size
    // away from the corners) are not
    let msg = rejects(
        &with2(
            "[[obstacles]]\nname = \"left\"\nshape = \"cuboid\"\ncenter = [-1.01, 0]\nhalf_extents = [1, 1]\n[[obstacles]]\nname = \"right\"\nshape = \"cuboid\"\ncenter = [1.01, 0]\nhalf_extents = [1, 1]\n",
        ),
        &["fitted envelope", "\"left\"", "\"right\"", "more space"],
    );
    assert!(msg.contains("obstacle \"left\""), "{msg}");
    // destination right next to a box: outside the box, inside its envelope
    rejects(
        &with2("[[obstacles]]\nname = \"box\"\nshape = \"cuboid\"\ncenter = [0, -6.5]\nhalf_extents = [1.5, 1.5]\n")
            .replace("[0.0, -8.0]", "[0.0, -8.02]"),
        &["destination", "fitted envelope of obstacle \"box\""],
    );
}

// ---------------------------------------------------------------------------------------
// successful loads, defaults

#[test]
fn defaults_names_and_tuning() {
    let (p, r) = load_text(
        "three_rocks",
        &format!(
            "{}[tuning]\nk = 6\nlambda = 50.0\n",
            with2(
                "[[obstacles]]\nshape = \"ball\"\ncenter = [3, 0]\nradius = 1\n[[obstacles]]\nname = \"e\"\nshape = \"ellipse\"\ncenter = [-3, 0]\nsemi_axes = [2, 1]\nangle = 0.3\n"
            )
        ),
        &[],
    );
    let AnyWorld::D2(w) = r.unwrap() else {
        panic!()
    };
    assert_eq!(w.name, "three_rocks");
    assert_eq!(w.path, p);
    assert_eq!(w.obstacles[0].name, "obstacle-0");
    assert_eq!(w.obstacles[1].name, "e");
    assert_eq!(w.workspace.name, "workspace");
    assert_eq!(w.tuning.k, Some(6.0));
    assert_eq!(w.tuning.lambda, Some(50.0));
    assert!(
        w.obstacles
            .iter()
            .all(|o| o.exact && o.margin == 0.0 && o.fit_error == 0.0)
    );
    assert_eq!(w.obstacles[0].rho, 1.0);
    assert_eq!(w.obstacles[1].rho, 1.0);
    assert_eq!(w.workspace.rho, 10.0);
    assert!(matches!(w.obstacles[1].implicit, Implicit::Quadric { .. }));
    assert_eq!(w.obstacles[1].spec["shape"], "ellipse");
    assert_eq!(w.obstacles[1].spec["semi_axes"][0], 2);
    assert!(!w.is_sphere_world());
    // the named file's own `name` wins; parse() works from text
    let e = parse("name = \"x\"\n", Path::new("y.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("y.toml: ") && e.contains("dim"), "{e}");
    let AnyWorld::D2(w) =
        parse(&format!("name = \"x\"\n{HEAD2}"), Path::new("dir/y.toml")).unwrap()
    else {
        panic!()
    };
    assert_eq!(w.name, "x");
    assert!(w.is_sphere_world());
}

// ---------------------------------------------------------------------------------------
// fit quality

/// The boundary point of a star-shaped true shape along `u` from `c` (bisection on the
/// signed distance).
fn true_boundary<const D: usize>(b: &Boundary<D>, c: &[f64; D], u: &[f64; D]) -> [f64; D] {
    let at = |r: f64| -> [f64; D] { std::array::from_fn(|i| c[i] + r * u[i]) };
    let (mut lo, mut hi) = (0.0, 1.0);
    while b.truth.signed_distance(&at(hi)) < 0.0 {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let m = 0.5 * (lo + hi);
        if b.truth.signed_distance(&at(m)) < 0.0 {
            lo = m;
        } else {
            hi = m;
        }
    }
    at(hi)
}

fn dirs<const D: usize>(n: usize) -> Vec<[f64; D]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|k| {
            let mut u = [0.0; D];
            if D == 2 {
                let t = std::f64::consts::TAU * (k as f64 + 0.123) / n as f64;
                u[0] = t.cos();
                u[1] = t.sin();
            } else {
                let z = 1.0 - 2.0 * (k as f64 + 0.31) / n as f64;
                let r = (1.0 - z * z).max(0.0).sqrt();
                u[0] = r * (golden * k as f64 + 0.2).cos();
                u[1] = r * (golden * k as f64 + 0.2).sin();
                u[2] = z;
            }
            u
        })
        .collect()
}

/// Containment and tightness of an obstacle's fit, along rays and at pseudo-random points.
fn check_obstacle_fit<const D: usize>(b: &Boundary<D>) {
    let c = b.implicit.center();
    assert!(
        b.truth.signed_distance(&c) < 0.0,
        "{}: centre outside",
        b.name
    );
    assert!(
        b.rho > 0.0 && b.rho.is_finite(),
        "{}: rho {}",
        b.name,
        b.rho
    );
    let slack = b.margin + b.fit_error + 1e-3;
    let n = if D == 2 { 3000 } else { 4000 };
    for u in dirs::<D>(n) {
        let p = true_boundary(b, &c, &u);
        let beta = b.implicit.beta(&p);
        assert!(
            beta <= 1e-9,
            "{}: true boundary point {p:?} outside the fit (β = {beta})",
            b.name
        );
        // march outwards until clearly outside by more than the slack
        let mut q = p;
        let mut r = 0.0;
        while b.truth.signed_distance(&q) <= slack {
            r += 0.25 * slack;
            q = std::array::from_fn(|i| p[i] + r * u[i]);
        }
        assert!(
            b.implicit.beta(&q) > 0.0,
            "{}: fit not tight at {q:?}",
            b.name
        );
    }
    // scattered points around the obstacle
    let reach = b.rho + 3.0 * slack + 4.0;
    let mut s = 0x2545F4914F6CDD1Du64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..(if D == 2 { 20000 } else { 8000 }) {
        let q: [f64; D] = std::array::from_fn(|i| c[i] + reach * next());
        let sd = b.truth.signed_distance(&q);
        let beta = b.implicit.beta(&q);
        if sd <= 0.0 {
            assert!(
                beta <= 1e-9,
                "{}: inside point {q:?} outside the fit",
                b.name
            );
        }
        if sd > slack {
            assert!(
                beta > 0.0,
                "{}: point {q:?} at distance {sd} inside the fit",
                b.name
            );
        }
    }
}

#[test]
fn planar_star_fits_contain_and_are_tight() {
    let star: Vec<String> = (0..10)
        .map(|k| {
            let a = std::f64::consts::PI / 2.0 + k as f64 * std::f64::consts::PI / 5.0;
            let r = if k % 2 == 0 { 2.0 } else { 0.9 };
            format!("[{}, {}]", 3.0 + r * a.cos(), 3.0 + r * a.sin())
        })
        .collect();
    let w = world2(&with2(&format!(
        "[[obstacles]]\nname = \"box\"\nshape = \"cuboid\"\ncenter = [-5, 2]\nhalf_extents = [1.5, 0.5]\nangle = 0.5\n\
         [[obstacles]]\nname = \"star\"\nshape = \"polygon\"\nvertices = [{}]\n\
         [[obstacles]]\nname = \"ell\"\nshape = \"ellipse\"\ncenter = [4, -3]\nsemi_axes = [2, 0.7]\nangle = -0.4\n\
         [[obstacles]]\nname = \"plus\"\nshape = \"polygon\"\nvertices = [[-1, -4], [0, -4], [0, -3], [1, -3], [1, -2], [0, -2], [0, -1], [-1, -1], [-1, -2], [-2, -2], [-2, -3], [-1, -3]]\n\
         [[obstacles]]\nname = \"ell-shape\"\nshape = \"polygon\"\nvertices = [[-7, -3], [-4, -3], [-4, -2], [-6, -2], [-6, 0], [-7, 0]]\n\
         [[obstacles]]\nname = \"pill\"\nshape = \"capsule\"\ncenter = [0, 6]\nhalf_height = 1.5\nradius = 0.6\nangle = 1.2\n",
        star.join(", ")
    )));
    assert_eq!(w.obstacles.len(), 6);
    for o in &w.obstacles {
        if o.name == "ell" {
            assert!(o.exact);
            assert!((o.rho - 0.7).abs() < 1e-12);
        } else {
            assert!(!o.exact, "{}", o.name);
            assert!(matches!(o.implicit, Implicit::Radial { .. }));
            assert!(o.margin > 0.0 && o.fit_error > 0.0);
        }
        check_obstacle_fit(o);
    }
    // the star's centre was found by the kernel search: its symmetry centre
    let c = w.obstacles[1].implicit.center();
    assert!(
        (c[0] - 3.0).abs() < 1e-3 && (c[1] - 3.0).abs() < 1e-3,
        "{c:?}"
    );
    // the plus shape's centre is its middle square's centre
    let c = w.obstacles[3].implicit.center();
    assert!(
        (c[0] + 0.5).abs() < 1e-3 && (c[1] + 2.5).abs() < 1e-3,
        "{c:?}"
    );
}

#[test]
fn workspace_fit_stays_inside() {
    let w = world2(
        "dim = 2\ndestination = [0, -3]\n[workspace]\nshape = \"cuboid\"\ncenter = [0, 0]\nhalf_extents = [6, 4]\nangle = 0.2\n\
         [[obstacles]]\nshape = \"ball\"\ncenter = [1, 1]\nradius = 1\n",
    );
    let ws = &w.workspace;
    assert!(!ws.exact && ws.margin > 0.0);
    let c = ws.implicit.center();
    for u in dirs::<2>(4000) {
        let p = true_boundary(ws, &c, &u);
        assert!(
            ws.implicit.beta(&p) >= -1e-9,
            "fitted workspace leaves the true one at {p:?}"
        );
        assert!(ws.implicit.radius(&u) <= ws.rho + 1e-9);
    }
    assert!(ws.rho > 4.0 && ws.rho < 7.3);

    // a non-convex star-shaped polygon workspace, centre found by the kernel search
    let w = world2(
        "dim = 2\ndestination = [0, -3]\n[workspace]\nshape = \"polygon\"\n\
         vertices = [[-6, -6], [6, -6], [6, 6], [0, 2], [-6, 6]]\n\
         [[obstacles]]\nshape = \"ball\"\ncenter = [3, -2]\nradius = 1\n",
    );
    let ws = &w.workspace;
    let c = ws.implicit.center();
    for u in dirs::<2>(4000) {
        let p = true_boundary(ws, &c, &u);
        assert!(
            ws.implicit.beta(&p) >= -1e-9,
            "fitted workspace leaves the true one at {p:?}"
        );
    }
    // obstacles must stay inside a polygon workspace
    rejects(
        "dim = 2\ndestination = [0, -3]\n[workspace]\nshape = \"polygon\"\n\
         vertices = [[-6, -6], [6, -6], [6, 6], [0, 2], [-6, 6]]\n\
         [[obstacles]]\nname = \"notch\"\nshape = \"ball\"\ncenter = [0, 3]\nradius = 0.5\n",
        &["obstacle \"notch\"", "leaves the workspace"],
    );
}

#[test]
fn spatial_workspace_box() {
    let w = world3(
        "dim = 3\ndestination = [0, 0, -2]\n[workspace]\nshape = \"cuboid\"\ncenter = [0, 0, 0]\n\
         half_extents = [5, 4, 3]\nrpy = [0.1, 0.2, 0.3]\n\
         [[obstacles]]\nshape = \"ellipsoid\"\ncenter = [1, 1, 0]\nsemi_axes = [1, 0.5, 0.5]\n",
        &[],
    );
    let ws = &w.workspace;
    assert!(!ws.exact && ws.margin > 0.0 && ws.rho >= 3.0);
    let c = ws.implicit.center();
    for u in dirs::<3>(3000) {
        let p = true_boundary(ws, &c, &u);
        assert!(
            ws.implicit.beta(&p) >= -1e-9,
            "fitted workspace leaves the true one at {p:?}"
        );
    }
}

fn octahedron_obj(r: f64) -> (String, String) {
    let v = format!("v {r} 0 0\nv -{r} 0 0\nv 0 {r} 0\nv 0 -{r} 0\nv 0 0 {r}\nv 0 0 -{r}\n");
    let f = "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n".to_string();
    (v, f)
}

/// An OBJ prism over a star-shaped CCW polygon, fanned from the kernel point `c`.
fn prism_obj(poly: &[[f64; 2]], c: [f64; 2], z0: f64, z1: f64) -> String {
    let n = poly.len();
    let mut s = String::new();
    for p in poly {
        s += &format!("v {} {} {z1}\n", p[0], p[1]);
    }
    for p in poly {
        s += &format!("v {} {} {z0}\n", p[0], p[1]);
    }
    s += &format!("v {} {} {z1}\nv {} {} {z0}\n", c[0], c[1], c[0], c[1]);
    let (ct, cb) = (2 * n + 1, 2 * n + 2);
    for i in 0..n {
        let j = (i + 1) % n;
        let (ti, tj, bi, bj) = (i + 1, j + 1, n + i + 1, n + j + 1);
        s += &format!("f {ct} {ti} {tj}\nf {cb} {bj} {bi}\nf {bi} {bj} {tj}\nf {bi} {tj} {ti}\n");
    }
    s
}

fn stl_octahedron(r: f64, at: [f64; 3]) -> String {
    let v = [
        [r, 0.0, 0.0],
        [-r, 0.0, 0.0],
        [0.0, r, 0.0],
        [0.0, -r, 0.0],
        [0.0, 0.0, r],
        [0.0, 0.0, -r],
    ];
    let f = [
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    let mut s = "solid oct\n".to_string();
    for t in f {
        s += "facet normal 0 0 0\nouter loop\n";
        for i in t {
            s += &format!(
                "vertex {} {} {}\n",
                v[i][0] + at[0],
                v[i][1] + at[1],
                v[i][2] + at[2]
            );
        }
        s += "endloop\nendfacet\n";
    }
    s + "endsolid oct\n"
}

#[test]
fn spatial_star_fits_contain_and_are_tight() {
    let (v, f) = octahedron_obj(1.5);
    let star: Vec<[f64; 2]> = (0..10)
        .map(|k| {
            let a = k as f64 * std::f64::consts::PI / 5.0;
            let r = if k % 2 == 0 { 1.6 } else { 0.8 };
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    let prism = prism_obj(&star, [0.0, 0.0], -0.7, 0.7);
    let t0 = std::time::Instant::now();
    let w = world3(
        &with3(
            "[[obstacles]]\nname = \"box\"\nshape = \"cuboid\"\ncenter = [4, 0, 0]\nhalf_extents = [1, 0.6, 0.4]\nrpy = [0.3, -0.2, 0.7]\n\
             [[obstacles]]\nname = \"egg\"\nshape = \"ellipsoid\"\ncenter = [-4, 0, 0]\nsemi_axes = [1.5, 0.8, 0.5]\nquat = [0.9238795, 0, 0.3826834, 0]\n\
             [[obstacles]]\nname = \"pill\"\nshape = \"capsule\"\ncenter = [0, 4, 0]\nhalf_height = 1\nradius = 0.5\nrpy = [0, 0, 0.8]\n\
             [[obstacles]]\nname = \"oct\"\nshape = \"mesh\"\nfile = \"oct.obj\"\ntranslation = [0, -4, 0]\nrpy = [0.2, 0.1, 0]\n\
             [[obstacles]]\nname = \"starry\"\nshape = \"mesh\"\nfile = \"star.obj\"\nscale = [1, 1, 1.2]\ntranslation = [0, 0, 4]\n\
             [[obstacles]]\nname = \"stl\"\nshape = \"mesh\"\nfile = \"oct.stl\"\nscale = 0.5\n\
             [[obstacles]]\nname = \"hull\"\nshape = \"polyhedron\"\npoints = [[3, 3, 3], [4, 3, 3], [3, 4, 3], [3, 3, 4], [4, 4, 4]]\n",
        ),
        &[
            ("oct.obj", &(v + &f)),
            ("star.obj", &prism),
            ("oct.stl", &stl_octahedron(2.0, [0.0, 0.0, 0.0])),
        ],
    );
    assert_eq!(w.obstacles.len(), 7);
    eprintln!("loaded in {:?}", t0.elapsed());
    for o in &w.obstacles {
        assert_eq!(o.exact, o.name == "egg", "{}", o.name);
        check_obstacle_fit(o);
    }
    let egg = &w.obstacles[1];
    assert!((egg.rho - 0.5).abs() < 1e-12);
    let starry = w.obstacles.iter().find(|o| o.name == "starry").unwrap();
    let c = starry.implicit.center();
    assert!(
        c[0].abs() < 1e-3 && c[1].abs() < 1e-3 && (c[2] - 4.0).abs() < 1e-3,
        "{c:?}"
    );
    // the STL octahedron (radius 2 scaled by 0.5) sits at the origin
    let stl = w.obstacles.iter().find(|o| o.name == "stl").unwrap();
    assert!((stl.truth.signed_distance(&[1.0, 0.0, 0.0])).abs() < 1e-9);
}

// ---------------------------------------------------------------------------------------
// derivatives

fn check_jets<const D: usize>(imp: &Implicit<D>, q: [f64; D]) {
    let jet = imp.beta(&Jet2::<D>::point(&q));
    let h = 1e-5;
    for i in 0..D {
        let mut qp = q;
        let mut qm = q;
        qp[i] += h;
        qm[i] -= h;
        let g = (imp.beta(&qp) - imp.beta(&qm)) / (2.0 * h);
        assert!(
            (jet.grad[i] - g).abs() < 1e-6 * (1.0 + g.abs()),
            "grad[{i}]: {} vs {g}",
            jet.grad[i]
        );
        let jp = imp.beta(&Jet2::<D>::point(&qp));
        let jm = imp.beta(&Jet2::<D>::point(&qm));
        for k in 0..D {
            let hk = (jp.grad[k] - jm.grad[k]) / (2.0 * h);
            assert!(
                (jet.hess[i][k] - hk).abs() < 1e-5 * (1.0 + hk.abs()),
                "hess[{i}][{k}]: {} vs {hk}",
                jet.hess[i][k]
            );
        }
    }
    assert!((jet.re - imp.beta(&q)).abs() < 1e-12 * (1.0 + jet.re.abs()));
}

#[test]
fn fitted_beta_has_exact_derivatives() {
    let w = world2(&with2(
        "[[obstacles]]\nname = \"box\"\nshape = \"cuboid\"\ncenter = [3, 2]\nhalf_extents = [1.5, 0.5]\nangle = 0.5\n",
    ));
    let imp = &w.obstacles[0].implicit;
    assert!(matches!(imp, Implicit::Radial { .. }));
    for q in [[5.0, 3.0], [1.0, 1.0], [3.3, 4.1], [-2.0, 0.5]] {
        check_jets(imp, q);
    }
    let w = world3(
        &with3(
            "[[obstacles]]\nname = \"box\"\nshape = \"cuboid\"\ncenter = [3, 0, 1]\nhalf_extents = [1, 0.6, 0.4]\nrpy = [0.3, -0.2, 0.7]\n",
        ),
        &[],
    );
    let imp = &w.obstacles[0].implicit;
    for q in [[5.0, 1.0, 1.0], [3.0, -2.0, 0.0], [1.5, 0.5, 2.5]] {
        check_jets(imp, q);
    }
}

// ---------------------------------------------------------------------------------------
// robustness

/// Replace every number of a valid world, one at a time, by hostile values: loading must
/// return (either way) and never panic.
#[test]
fn hostile_numbers_never_panic() {
    let template = with2(
        "[[obstacles]]\nname = \"t\"\nshape = \"polygon\"\nvertices = [[2, 2], [4, 2], [3, 4]]\n\
         [[obstacles]]\nname = \"c\"\nshape = \"capsule\"\ncenter = [-3, 3]\nhalf_height = 1\nradius = 0.5\nangle = 0.2\n\
         [[obstacles]]\nname = \"e\"\nshape = \"ellipse\"\ncenter = [-3, -3]\nsemi_axes = [1, 0.5]\n",
    );
    let hostile = [
        "0", "-1", "1e-300", "1e300", "nan", "-inf", "1e9", "3.999999",
    ];
    // positions of numeric literals
    let bytes = template.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let starts =
            (c.is_ascii_digit() || c == b'-') && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric());
        if starts {
            let j = (i + 1..bytes.len())
                .find(|&j| !(bytes[j].is_ascii_digit() || bytes[j] == b'.' || bytes[j] == b'e'))
                .unwrap_or(bytes.len());
            spans.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    assert!(spans.len() > 20);
    let mut k = 0usize;
    for (a, b) in spans {
        // two hostile values per literal keeps the test quick
        for _ in 0..2 {
            let h = hostile[k % hostile.len()];
            k += 1;
            let text = format!("{}{}{}", &template[..a], h, &template[b..]);
            let r = std::panic::catch_unwind(|| parse(&text, Path::new("fuzz.toml")).map(|_| ()));
            assert!(r.is_ok(), "panicked on:\n{text}");
            if let Ok(Err(e)) = r {
                let m = e.to_string();
                assert!(!m.contains('\n') && m.starts_with("fuzz.toml: "), "{m}");
            }
        }
    }
}
