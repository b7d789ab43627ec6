//! Reading numbers, vectors and 3×3 matrices out of TOML and JSON values with reasons that
//! say exactly which entry is wrong (the caller prefixes the field name).

use crate::so3::{Mat3, Vec3};

/// A TOML or JSON value, seen as a tree of arrays and numbers.
pub trait NumTree {
    /// The elements, when an array.
    fn elements(&self) -> Option<Vec<&Self>>;
    /// The number, when a number (NaN and infinities included, so they can be named).
    fn number(&self) -> Option<f64>;
    /// A short rendering for messages.
    fn show(&self) -> String;
}

impl NumTree for serde_json::Value {
    fn elements(&self) -> Option<Vec<&Self>> {
        self.as_array().map(|a| a.iter().collect())
    }
    fn number(&self) -> Option<f64> {
        self.as_f64()
    }
    fn show(&self) -> String {
        short(self.to_string())
    }
}

impl NumTree for toml::Value {
    fn elements(&self) -> Option<Vec<&Self>> {
        self.as_array().map(|a| a.iter().collect())
    }
    fn number(&self) -> Option<f64> {
        match self {
            toml::Value::Float(f) => Some(*f),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }
    fn show(&self) -> String {
        short(self.to_string())
    }
}

fn short(s: String) -> String {
    if s.chars().count() > 40 {
        format!("{}…", s.chars().take(40).collect::<String>())
    } else {
        s
    }
}

/// A finite number.
pub fn number<T: NumTree>(v: &T) -> Result<f64, String> {
    match v.number() {
        Some(f) if f.is_finite() => Ok(f),
        Some(f) => Err(format!("must be a finite number, got {f}")),
        None => Err(format!("expected a number, got {}", v.show())),
    }
}

/// `N` finite numbers.
pub fn array<T: NumTree, const N: usize>(v: &T) -> Result<[f64; N], String> {
    let els = v
        .elements()
        .ok_or_else(|| format!("expected {N} numbers, got {}", v.show()))?;
    if els.len() != N {
        return Err(format!("expected {N} numbers, got {}", els.len()));
    }
    let mut out = [0.0; N];
    for (i, e) in els.iter().enumerate() {
        out[i] = number(*e).map_err(|r| format!("entry {i}: {r}"))?;
    }
    Ok(out)
}

/// A 3-vector.
pub fn vec3<T: NumTree>(v: &T) -> Result<Vec3, String> {
    array::<T, 3>(v).map(|a| Vec3::new(a[0], a[1], a[2]))
}

/// 3 rows of 3 finite numbers.
pub fn rows3<T: NumTree>(v: &T) -> Result<[[f64; 3]; 3], String> {
    let els = v
        .elements()
        .ok_or_else(|| format!("expected 3 rows of 3 numbers, got {}", v.show()))?;
    if els.len() != 3 {
        return Err(format!(
            "expected 3 rows of 3 numbers, got {} rows",
            els.len()
        ));
    }
    let mut out = [[0.0; 3]; 3];
    for (i, row) in els.iter().enumerate() {
        out[i] = array::<T, 3>(*row).map_err(|r| format!("row {i}: {r}"))?;
    }
    Ok(out)
}

/// A 3×3 matrix: 3 rows of 3 numbers, or 3 numbers for a diagonal matrix.
pub fn matrix<T: NumTree>(v: &T) -> Result<Mat3, String> {
    let flat = v
        .elements()
        .is_some_and(|e| e.len() == 3 && e.iter().all(|x| x.elements().is_none()));
    if flat {
        return array::<T, 3>(v).map(|d| Mat3::from_diagonal(&Vec3::new(d[0], d[1], d[2])));
    }
    let r = rows3(v)?;
    Ok(Mat3::from_fn(|i, j| r[i][j]))
}
