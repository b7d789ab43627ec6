//! The arena's suites of worlds besides the bundled ones: `generated`, a fixed seeded set of
//! random sphere and star worlds ([`generated`]), and `traps`, world files under
//! `suites/traps/` where potential fields are known to stall.

use crate::world::builder::WorldBuilder;
use crate::world::generate::{SphereParams, StarParams, sphere_world, star_world};

/// The seed of the `generated` suite.
pub const GENERATED_SEED: u64 = 2026;

/// The folder of the `traps` suite, relative to the repository.
pub const TRAPS_DIR: &str = "suites/traps";

/// The `generated` suite: three random sphere worlds (4, 6 and 8 disks) and three random star
/// worlds (3, 4 and 5 obstacles, aspect ratio up to 3), each with the parameters that made it
/// (a one-line description, for the world file's header). Fixed seeds: the same worlds on
/// every run.
pub fn generated() -> Result<Vec<(WorldBuilder<2>, String)>, String> {
    let mut out = Vec::new();
    for (i, n) in [4usize, 6, 8].into_iter().enumerate() {
        let p = SphereParams {
            obstacles: n,
            ..SphereParams::default()
        };
        let seed = GENERATED_SEED + i as u64;
        let name = format!("gen_sphere_{n}");
        out.push((
            sphere_world(&name, &p, seed)?,
            format!("natmo::world::generate::sphere_world(\"{name}\", {p:?}, seed {seed})"),
        ));
    }
    for (i, n) in [3usize, 4, 5].into_iter().enumerate() {
        let p = StarParams {
            obstacles: n,
            ..StarParams::default()
        };
        let seed = GENERATED_SEED + 10 + i as u64;
        let name = format!("gen_star_{n}");
        out.push((
            star_world(&name, &p, seed)?,
            format!("natmo::world::generate::star_world(\"{name}\", {p:?}, seed {seed})"),
        ));
    }
    Ok(out)
}
