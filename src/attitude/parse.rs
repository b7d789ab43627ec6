//! Reading numbers, vectors and 3×3 matrices out of TOML and JSON values with reasons that
//! say exactly which entry is wrong (the caller prefixes the field name).

use crate::so3::{Mat3, Vec3};

/// Why a value is not the numbers asked for; the caller prefixes the field name.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ValueError {
    /// A number that is NaN or infinite.
    #[error("must be a finite number, got {0}")]
    NotFinite(f64),
    /// Not a number (the value, shortened).
    #[error("expected a number, got {0}")]
    NotNumber(String),
    /// Not an array of `n` numbers (the value, shortened).
    #[error("expected {n} numbers, got {got}")]
    NotArray {
        /// The numbers expected.
        n: usize,
        /// The value given, shortened.
        got: String,
    },
    /// An array of the wrong length.
    #[error("expected {n} numbers, got {got}")]
    Length {
        /// The numbers expected.
        n: usize,
        /// The numbers given.
        got: usize,
    },
    /// An entry of an array that is not a finite number.
    #[error("entry {index}: {error}")]
    Entry {
        /// The entry, from 0.
        index: usize,
        /// What is wrong with it.
        error: Box<ValueError>,
    },
    /// Not an array of 3 rows (the value, shortened).
    #[error("expected 3 rows of 3 numbers, got {0}")]
    NotRows(String),
    /// Not 3 rows.
    #[error("expected 3 rows of 3 numbers, got {0} rows")]
    RowCount(usize),
    /// A row that is not 3 finite numbers.
    #[error("row {index}: {error}")]
    Row {
        /// The row, from 0.
        index: usize,
        /// What is wrong with it.
        error: Box<ValueError>,
    },
}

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
pub fn number<T: NumTree>(v: &T) -> Result<f64, ValueError> {
    match v.number() {
        Some(f) if f.is_finite() => Ok(f),
        Some(f) => Err(ValueError::NotFinite(f)),
        None => Err(ValueError::NotNumber(v.show())),
    }
}

/// `N` finite numbers.
pub fn array<T: NumTree, const N: usize>(v: &T) -> Result<[f64; N], ValueError> {
    let els = v.elements().ok_or_else(|| ValueError::NotArray {
        n: N,
        got: v.show(),
    })?;
    if els.len() != N {
        return Err(ValueError::Length {
            n: N,
            got: els.len(),
        });
    }
    let mut out = [0.0; N];
    for (i, e) in els.iter().enumerate() {
        out[i] = number(*e).map_err(|r| ValueError::Entry {
            index: i,
            error: Box::new(r),
        })?;
    }
    Ok(out)
}

/// A 3-vector.
pub fn vec3<T: NumTree>(v: &T) -> Result<Vec3, ValueError> {
    array::<T, 3>(v).map(|a| Vec3::new(a[0], a[1], a[2]))
}

/// 3 rows of 3 finite numbers.
pub fn rows3<T: NumTree>(v: &T) -> Result<[[f64; 3]; 3], ValueError> {
    let els = v.elements().ok_or_else(|| ValueError::NotRows(v.show()))?;
    if els.len() != 3 {
        return Err(ValueError::RowCount(els.len()));
    }
    let mut out = [[0.0; 3]; 3];
    for (i, row) in els.iter().enumerate() {
        out[i] = array::<T, 3>(*row).map_err(|r| ValueError::Row {
            index: i,
            error: Box::new(r),
        })?;
    }
    Ok(out)
}

/// A 3×3 matrix: 3 rows of 3 numbers, or 3 numbers for a diagonal matrix.
pub fn matrix<T: NumTree>(v: &T) -> Result<Mat3, ValueError> {
    let flat = v
        .elements()
        .is_some_and(|e| e.len() == 3 && e.iter().all(|x| x.elements().is_none()));
    if flat {
        return array::<T, 3>(v).map(|d| Mat3::from_diagonal(&Vec3::new(d[0], d[1], d[2])));
    }
    let r = rows3(v)?;
    Ok(Mat3::from_fn(|i, j| r[i][j]))
}
