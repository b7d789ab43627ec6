//! The planners by name: natmo's own, and any a Rust program adds with [`register`]. The
//! arena (`natmo arena --planners`), the service (`natmo/plan/{planner}/{world}`) and
//! `natmo/info`'s `planners` list all read this one registry.
//!
//! A name may carry a variant after a colon (`navfn:energy`): the factory registered under
//! `navfn` receives `energy`.
//!
//! ```
//! use natmo::certify::Tuned;
//! use natmo::planner::{Planner, by_name, names, register, rrt_connect::RrtConnect};
//!
//! fn slow_rrt<'a>(
//!     _variant: Option<&str>,
//!     _tuned: Option<&'a Tuned<2>>,
//! ) -> Result<Box<dyn Planner<2> + 'a>, String> {
//!     Ok(Box::new(RrtConnect { range: 0.05, ..RrtConnect::default() }))
//! }
//! register::<2>("slow_rrt", slow_rrt).unwrap();
//! assert!(names::<2>().contains(&"slow_rrt".to_string()));
//! assert_eq!(by_name::<2>("slow_rrt", None).unwrap().name(), "rrt_connect");
//! assert!(register::<2>("prm", slow_rrt).is_err());
//! ```

use std::any::Any;
use std::sync::RwLock;

use super::{Planner, apf, astar, navfn, prm, rrt_connect};
use crate::certify::Tuned;

/// What a registry entry builds: from the name's variant (after `:`) and the world's
/// certified function (when the caller has one), a planner.
pub type Factory<const D: usize> =
    for<'a> fn(Option<&str>, Option<&'a Tuned<D>>) -> Result<Box<dyn Planner<D> + 'a>, String>;

struct Entry<const D: usize> {
    name: String,
    factory: Factory<D>,
}

/// The added entries, one list per dimension (each a `Vec<Entry<D>>` behind `Any`).
static ADDED: RwLock<Vec<Box<dyn Any + Send + Sync>>> = RwLock::new(Vec::new());

fn plain<'a, const D: usize>(
    name: &str,
    variant: Option<&str>,
    p: Box<dyn Planner<D> + 'a>,
) -> Result<Box<dyn Planner<D> + 'a>, String> {
    match variant {
        None => Ok(p),
        Some(v) => Err(format!("planner \"{name}\" has no variants (got \"{v}\")")),
    }
}

fn navfn<'a, const D: usize>(
    variant: Option<&str>,
    tuned: Option<&'a Tuned<D>>,
) -> Result<Box<dyn Planner<D> + 'a>, String> {
    let t = tuned.ok_or("navfn needs a certified navigation function")?;
    Ok(match variant {
        None => Box::new(navfn::NavFn::new(t)),
        Some(v) => Box::new(navfn::NavFn::with_law(
            t,
            crate::control::limited::Law::parse(v)?,
        )),
    })
}

fn apf<'a, const D: usize>(
    v: Option<&str>,
    _: Option<&'a Tuned<D>>,
) -> Result<Box<dyn Planner<D> + 'a>, String> {
    plain("apf", v, Box::new(apf::Apf::default()))
}

fn rrt_connect<'a, const D: usize>(
    v: Option<&str>,
    _: Option<&'a Tuned<D>>,
) -> Result<Box<dyn Planner<D> + 'a>, String> {
    plain(
        "rrt_connect",
        v,
        Box::new(rrt_connect::RrtConnect::default()),
    )
}

fn astar<'a, const D: usize>(
    v: Option<&str>,
    _: Option<&'a Tuned<D>>,
) -> Result<Box<dyn Planner<D> + 'a>, String> {
    plain("astar", v, Box::new(astar::AStar::default()))
}

fn prm<'a, const D: usize>(
    v: Option<&str>,
    _: Option<&'a Tuned<D>>,
) -> Result<Box<dyn Planner<D> + 'a>, String> {
    plain("prm", v, Box::new(prm::Prm::default()))
}

/// natmo's own planners, in the order they are listed.
fn builtin<const D: usize>() -> [(&'static str, Factory<D>); 5] {
    [
        ("navfn", navfn::<D>),
        ("apf", apf::<D>),
        ("rrt_connect", rrt_connect::<D>),
        ("astar", astar::<D>),
        ("prm", prm::<D>),
    ]
}

fn with_added<const D: usize, R>(f: impl FnOnce(&[Entry<D>]) -> R) -> R {
    let added = ADDED.read().unwrap_or_else(|e| e.into_inner());
    let list = added
        .iter()
        .find_map(|b| b.downcast_ref::<Vec<Entry<D>>>())
        .map(|v| v.as_slice())
        .unwrap_or(&[]);
    f(list)
}

/// Add a planner for `D`-dimensional worlds under `name` (letters, digits, `_`, `-`; not a
/// name already taken): from then on [`by_name`], the arena and the service find it.
pub fn register<const D: usize>(name: &str, factory: Factory<D>) -> Result<(), String> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if !ok {
        return Err(format!(
            "planner name \"{name}\": use letters, digits, '_' and '-'"
        ));
    }
    if names::<D>().iter().any(|n| n == name) {
        return Err(format!("planner name \"{name}\" is taken"));
    }
    let mut added = ADDED.write().unwrap_or_else(|e| e.into_inner());
    let entry = Entry {
        name: name.to_string(),
        factory,
    };
    match added
        .iter_mut()
        .find_map(|b| b.downcast_mut::<Vec<Entry<D>>>())
    {
        Some(v) => v.push(entry),
        None => added.push(Box::new(vec![entry])),
    }
    Ok(())
}

/// Every planner's name for `D`-dimensional worlds: natmo's own first, then the added ones
/// in the order they were registered.
pub fn names<const D: usize>() -> Vec<String> {
    let mut v: Vec<String> = builtin::<D>().iter().map(|(n, _)| n.to_string()).collect();
    with_added::<D, _>(|a| v.extend(a.iter().map(|e| e.name.clone())));
    v
}

/// Every planner's name, for worlds of either dimension (as [`names`], the planar list
/// first): what `natmo/info` lists and the service declares.
pub fn all_names() -> Vec<String> {
    let mut v = names::<2>();
    for n in names::<3>() {
        if !v.contains(&n) {
            v.push(n);
        }
    }
    v
}

/// The planner called `name` (optionally `name:variant`), for a world and its certified
/// function (`navfn` needs it).
pub fn by_name<'a, const D: usize>(
    name: &str,
    tuned: Option<&'a Tuned<D>>,
) -> Result<Box<dyn Planner<D> + 'a>, String> {
    let (base, variant) = match name.split_once(':') {
        Some((b, v)) => (b, Some(v)),
        None => (name, None),
    };
    if let Some((_, f)) = builtin::<D>().into_iter().find(|(n, _)| *n == base) {
        return f(variant, tuned);
    }
    let added = with_added::<D, _>(|a| a.iter().find(|e| e.name == base).map(|e| e.factory));
    match added {
        Some(f) => f(variant, tuned),
        None => Err(format!(
            "unknown planner \"{name}\" (planners: {})",
            names::<D>().join(", ")
        )),
    }
}
