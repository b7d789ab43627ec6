//! Errors of loading a world file: always one line that names the file, the object and the
//! reason, e.g. `worlds/x.toml: obstacle "rock": radius must be > 0`.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::text::escape_controls;

/// Which part of a world file an error is about.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Object {
    /// The file as a whole (unreadable, not TOML, a bad top-level key).
    File,
    /// A top-level key such as `dim` or `name`.
    Key(String),
    /// The `[workspace]` table.
    Workspace,
    /// The `destination`.
    Destination,
    /// An obstacle, by its name (`obstacle-<index>` when the file gives none).
    Obstacle(String),
    /// The `[tuning]` table.
    Tuning,
}

impl fmt::Display for Object {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Object::File => Ok(()),
            Object::Key(k) => write!(f, "{}: ", escape_controls(k)),
            Object::Workspace => write!(f, "workspace: "),
            Object::Destination => write!(f, "destination: "),
            Object::Obstacle(n) => write!(f, "obstacle \"{}\": ", escape_controls(n)),
            Object::Tuning => write!(f, "tuning: "),
        }
    }
}

/// A world file that cannot be used. Its `Display` is a single line:
/// `<path>: <object>: <reason>` (the object part is left out for file-level errors).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}: {object}{}", escape_controls(&path.display().to_string()), escape_controls(reason))]
pub struct WorldError {
    /// The world file.
    pub path: PathBuf,
    /// The part of the file the error is about.
    pub object: Object,
    /// What is wrong, on one line.
    pub reason: String,
}

impl WorldError {
    /// An error about `object` in the file at `path`; newlines in `reason` are folded so the
    /// message stays on one line.
    pub fn new(path: &Path, object: Object, reason: impl Into<String>) -> Self {
        let reason: String = reason.into();
        let reason = reason
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join(" ");
        WorldError {
            path: path.to_path_buf(),
            object,
            reason,
        }
    }

    /// The obstacle's name, when the error is about one obstacle.
    pub fn obstacle(&self) -> Option<&str> {
        match &self.object {
            Object::Obstacle(n) => Some(n),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_is_one_line_and_names_everything() {
        let e = WorldError::new(
            Path::new("worlds/x.toml"),
            Object::Obstacle("rock".into()),
            "radius must be > 0\n(got -1)",
        );
        assert_eq!(
            e.to_string(),
            "worlds/x.toml: obstacle \"rock\": radius must be > 0 (got -1)"
        );
        let e = WorldError::new(Path::new("a.toml"), Object::File, "no such file");
        assert_eq!(e.to_string(), "a.toml: no such file");
    }
}
