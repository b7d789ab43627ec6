//! A disk cache of certification results, so that a restarted service with unchanged worlds
//! serves within a second.
//!
//! An entry is keyed by natmo's version, the world file's content and the tuning options; it
//! holds what tuning found (`k`, `λ`, the form, the gains, the census and the
//! diffeomorphism check), not the function itself, which is rebuilt from the world. Before an
//! entry is trusted, `φ` is evaluated again at every cached critical point and must equal the
//! cached value to `1e-12`: a world fitted differently (another natmo build, a changed mesh
//! file) does not reuse a stale certificate. Anything unreadable is ignored and the world is
//! tuned again.
//!
//! The content is the file's TOML with its top-level `name` taken out, in a canonical form:
//! the certificate does not depend on what a world is called, its comments or its layout, so
//! a world loaded under another name (`natmo/load/world/{name}`, a renamed file) or with an
//! edited comment is not tuned again. Text that is not TOML is keyed as it is.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{DiffeoCheck, TuneStep, Tuned, TuningOptions, rebuild, rebuild_with, region, tune};
use crate::nav::{Census, Form, NavigationFunction};
use crate::world::World;

/// Where a tuned world came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// Tuned now (and stored when a cache folder is set).
    Tuned,
    /// Rebuilt from the cache.
    Cache,
}

/// The cache: a folder of JSON entries, or none.
#[derive(Clone, Debug, Default)]
pub struct CertCache {
    dir: Option<PathBuf>,
}

#[derive(Serialize, Deserialize)]
#[serde(bound = "")]
struct Record<const D: usize> {
    natmo: String,
    key: String,
    /// The name the world had when it was stored (for a person reading the folder).
    world: String,
    k: f64,
    lambda: Option<f64>,
    form: Form,
    kp: f64,
    kd: f64,
    omega: f64,
    census: Census<D>,
    model_census: Option<Census<D>>,
    diffeo: Option<DiffeoCheck>,
    median_gradient: [(Form, Option<f64>); 2],
    trial_time_s: [(Form, Option<f64>); 2],
    steps: Vec<TuneStep>,
    /// The star-to-sphere map served (`None` for a sphere world).
    transform: Option<crate::nav::Transform>,
    /// The interval proof of the function served.
    proof: Option<super::prove::Proof>,
}

/// FNV-1a, 64 bits: a stable hash (the standard library's is not stable across releases).
fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for &b in *p {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        // Separate the parts so that ("ab", "c") and ("a", "bc") differ.
        h ^= 0xff;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl CertCache {
    /// A cache in `dir` (created on first store), or no cache.
    pub fn new(dir: Option<PathBuf>) -> Self {
        CertCache { dir }
    }

    /// The default folder: `$NATMO_CACHE_DIR`, else `$XDG_CACHE_HOME/natmo`, else
    /// `$HOME/.cache/natmo`.
    pub fn default_dir() -> Option<PathBuf> {
        let env = |k: &str| {
            std::env::var_os(k)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from)
        };
        env("NATMO_CACHE_DIR")
            .or_else(|| env("XDG_CACHE_HOME").map(|d| d.join("natmo")))
            .or_else(|| env("HOME").map(|d| d.join(".cache").join("natmo")))
    }

    /// The folder, if any.
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    /// What the certificate depends on of a world file's text: the TOML without its top-level
    /// `name`, written out again (keys sorted, comments and layout gone); the text itself when
    /// it does not parse.
    fn content(text: &str) -> std::borrow::Cow<'_, str> {
        match text.parse::<toml::Table>() {
            Ok(mut t) => {
                t.remove("name");
                match toml::to_string(&t) {
                    Ok(s) => s.into(),
                    Err(_) => text.into(),
                }
            }
            Err(_) => text.into(),
        }
    }

    fn key<const D: usize>(text: &str, opts: &TuningOptions) -> String {
        let o = format!(
            "{D}|{:?}|{}|{}|{}|{:?}|{}|{:?}|{:?}",
            opts.census,
            opts.k_max,
            opts.log10_lambda_max,
            opts.diffeo_samples,
            opts.omega,
            opts.target_time_s,
            opts.form,
            opts.proof
        );
        format!(
            "{:016x}",
            fnv1a(&[
                env!("CARGO_PKG_VERSION").as_bytes(),
                // The record's schema and the census's rules.
                b"cert-v4",
                Self::content(text).as_bytes(),
                o.as_bytes()
            ])
        )
    }

    fn path(&self, key: &str) -> Option<PathBuf> {
        self.dir.as_ref().map(|d| d.join(format!("{key}.json")))
    }

    /// Tune `world` (whose file text is `text`), or rebuild it from the cache.
    pub fn tune<const D: usize>(
        &self,
        world: &World<D>,
        text: &str,
        opts: &TuningOptions,
        progress: &mut dyn FnMut(&str),
    ) -> (Tuned<D>, Source) {
        let key = Self::key::<D>(text, opts);
        let path = self.path(&key);
        if let Some(t) = path.as_ref().and_then(|p| self.load(world, p, &key)) {
            progress("certificate read from the cache");
            return (t, Source::Cache);
        }
        let t = tune(world, opts, progress);
        if let Some(p) = &path
            && let Err(e) = self.store(&world.name, &t, p, &key)
        {
            tracing::warn!("{}: cannot write the certificate cache: {e}", p.display());
        }
        (t, Source::Tuned)
    }

    fn load<const D: usize>(&self, world: &World<D>, path: &Path, key: &str) -> Option<Tuned<D>> {
        let text = std::fs::read_to_string(path).ok()?;
        let r: Record<D> = serde_json::from_str(&text).ok()?;
        if r.natmo != env!("CARGO_PKG_VERSION") || r.key != key {
            return None;
        }
        let nav = match r.transform {
            Some(t) => rebuild_with(world, t, r.k, r.lambda, r.form),
            None => rebuild(world, r.k, r.lambda, r.form),
        };
        // The function must be the one certified: φ at every critical point as cached.
        let same = r.census.critical_points.iter().all(|p| {
            let v = nav.value(&p.q);
            (v - p.phi).abs() <= 1e-12 * p.phi.abs().max(1e-300) || v == p.phi
        });
        if !same {
            tracing::info!(
                "{}: cached certificate does not match the rebuilt function; tuning again",
                world.name
            );
            return None;
        }
        let nan = |v: Option<f64>| v.unwrap_or(f64::INFINITY);
        Some(Tuned {
            nav,
            census: r.census,
            diffeo: r.diffeo,
            kp: r.kp,
            kd: r.kd,
            omega: r.omega,
            median_gradient: r.median_gradient.map(|(f, v)| (f, v.unwrap_or(f64::NAN))),
            trial_time_s: r.trial_time_s.map(|(f, v)| (f, nan(v))),
            model_census: r.model_census,
            steps: r.steps,
            region: region(world),
            proof: r.proof,
        })
    }

    fn store<const D: usize>(
        &self,
        name: &str,
        t: &Tuned<D>,
        path: &Path,
        key: &str,
    ) -> std::io::Result<()> {
        let r = Record::<D> {
            natmo: env!("CARGO_PKG_VERSION").to_string(),
            key: key.to_string(),
            world: name.to_string(),
            k: t.nav.k(),
            lambda: t.nav.lambda(),
            form: t.nav.form(),
            kp: t.kp,
            kd: t.kd,
            omega: t.omega,
            census: t.census.clone(),
            model_census: t.model_census.clone(),
            diffeo: t.diffeo.clone(),
            median_gradient: t.median_gradient.map(|(f, v)| (f, finite(v))),
            trial_time_s: t.trial_time_s.map(|(f, v)| (f, finite(v))),
            steps: t.steps.clone(),
            transform: t.nav.transform(),
            proof: t.proof.clone(),
        };
        let text = serde_json::to_string(&r).map_err(std::io::Error::other)?;
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d)?;
        }
        // Write then rename, so that a concurrent reader never sees half a file; the
        // temporary name is this write's own (threads of one process may store one key).
        static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = path.with_extension(format!("json.{}.{n}.tmp", std::process::id()));
        std::fs::write(&tmp, text)?;
        std::fs::rename(&tmp, path)
    }
}

#[cfg(test)]
mod tests {
    use super::{CertCache, fnv1a};
    use crate::certify::TuningOptions;

    const WORLD: &str = "name = \"a\"\ndim = 2\ndestination = [1.0, 0.0]\n\n[workspace]\nshape = \"ball\"\ncenter = [0.0, 0.0]\nradius = 10.0\n";

    fn key(text: &str) -> String {
        CertCache::key::<2>(text, &TuningOptions::default())
    }

    #[test]
    fn the_key_ignores_the_name_comments_and_layout_but_not_the_content() {
        let renamed = WORLD.replace("name = \"a\"", "name = \"b\"");
        let commented = format!("# a comment\n{}", WORLD.replace(" = ", "="));
        assert_eq!(key(WORLD), key(&renamed));
        assert_eq!(key(WORLD), key(&commented));
        // A number or the tuning options change the key.
        let moved = WORLD.replace("[1.0, 0.0]", "[1.5, 0.0]");
        assert_ne!(key(WORLD), key(&moved));
        let mut o = TuningOptions::default();
        o.k_max += 1.0;
        assert_ne!(key(WORLD), CertCache::key::<2>(WORLD, &o));
        // Not TOML: keyed as it is.
        assert_ne!(key("not toml ["), key("not toml [ "));
    }

    #[test]
    fn fnv1a_separates_parts_and_is_stable() {
        assert_ne!(fnv1a(&[b"ab", b"c"]), fnv1a(&[b"a", b"bc"]));
        assert_eq!(fnv1a(&[b"natmo"]), fnv1a(&[b"natmo"]));
    }
}
