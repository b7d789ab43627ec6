//! `robots/<stem>.arm.toml`: per-arm defaults beside a URDF (docs/interface.md "Robots").
//!
//! ```toml
//! ee = "tool0"                                   # end-effector link
//! package_paths = { "example-robot-data" = "ur5_description" }   # relative to this file
//! kp = 40.0                                      # default gains of the natural-motion law
//! kd = 12.0
//! target = [0.4, 0.2, 0.5]                       # a reachable demo target, m, base frame
//! home = [0.0, -1.0, 1.0, 0.0, 0.0, 0.0]         # a demo start, rad
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::urdf::{Fault, RobotError};

/// Why `.arm.toml` text cannot be used ([`parse_config`]); one line.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// Not TOML, or not the keys and types of an [`ArmConfig`] (the parser's message, on one
    /// line).
    #[error("{0}")]
    Toml(String),
    /// `kp` or `kd` is not a finite number > 0.
    #[error("{key}: must be a finite number > 0, got {value}")]
    Gain {
        /// `kp` or `kd`.
        key: &'static str,
        /// The value given.
        value: f64,
    },
    /// `target` has a NaN or infinite value.
    #[error("target: values must be finite, got {0:?}")]
    Target([f64; 3]),
    /// `home` has a NaN or infinite value.
    #[error("home: values must be finite, got {0:?}")]
    Home(Vec<f64>),
}

/// The contents of an `.arm.toml` file.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// End-effector link.
    pub ee: Option<String>,
    /// `package://NAME` → folder (relative to the `.arm.toml`).
    #[serde(default)]
    pub package_paths: BTreeMap<String, String>,
    /// Default `K_p`.
    pub kp: Option<f64>,
    /// Default `K_d`.
    pub kd: Option<f64>,
    /// A demo target, m.
    pub target: Option<[f64; 3]>,
    /// A demo start configuration.
    pub home: Option<Vec<f64>>,
}

/// `package://NAME` → folder pairs, resolved.
pub type PackagePaths = Vec<(String, PathBuf)>;

/// The `.arm.toml` path beside a URDF (`x.urdf` → `x.arm.toml`).
pub fn config_path(urdf: &Path) -> PathBuf {
    let stem = urdf
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    urdf.with_file_name(format!("{stem}.arm.toml"))
}

/// Parse and check `.arm.toml` text (package paths unresolved); the error is one line.
pub fn parse_config(text: &str) -> Result<ArmConfig, ConfigError> {
    let cfg: ArmConfig = toml::from_str(text).map_err(|e| {
        ConfigError::Toml(
            e.to_string()
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect::<Vec<_>>()
                .join(" "),
        )
    })?;
    for (key, v) in [("kp", cfg.kp), ("kd", cfg.kd)] {
        if let Some(value) = v.filter(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(ConfigError::Gain { key, value });
        }
    }
    if let Some(t) = cfg.target.filter(|t| t.iter().any(|v| !v.is_finite())) {
        return Err(ConfigError::Target(t));
    }
    if let Some(h) = cfg
        .home
        .as_ref()
        .filter(|h| h.iter().any(|v| !v.is_finite()))
    {
        return Err(ConfigError::Home(h.clone()));
    }
    Ok(cfg)
}

/// Read the `.arm.toml` beside `urdf`, if there is one; package paths come back resolved.
pub fn read_config(urdf: &Path) -> Result<Option<(ArmConfig, PackagePaths)>, RobotError> {
    let p = config_path(urdf);
    if !p.is_file() {
        return Ok(None);
    }
    let err = |reason: Fault| RobotError {
        path: p.clone(),
        reason,
    };
    let text = std::fs::read_to_string(&p).map_err(|e| err(Fault::Read(e.to_string())))?;
    let cfg = parse_config(&text).map_err(|e| err(Fault::Config(e)))?;
    let dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
    let pkgs = cfg
        .package_paths
        .iter()
        .map(|(k, v)| (k.clone(), dir.join(v)))
        .collect();
    Ok(Some((cfg, pkgs)))
}
