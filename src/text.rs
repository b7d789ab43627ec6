//! Text for one-line messages.

use std::borrow::Cow;

/// `s` with each control character (a newline, a carriage return, a tab, ...) written as
/// its escape (`\n`, `\r`, `\t`, `\u{1b}`), so that a name or a path taken from a file
/// cannot break a one-line error message in two. Everything else is left as it is.
///
/// ```
/// assert_eq!(natmo::text::escape_controls("rock"), "rock");
/// assert_eq!(natmo::text::escape_controls("a\nb"), "a\\nb");
/// ```
pub fn escape_controls(s: &str) -> Cow<'_, str> {
    if !s.chars().any(char::is_control) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// A point in a message, as a world file writes it: `[x, y]`, rounded to four decimals.
pub fn point<const D: usize>(p: &[f64; D]) -> String {
    let parts: Vec<String> = p
        .iter()
        .map(|v| format!("{}", (v * 1e4).round() / 1e4))
        .collect();
    format!("[{}]", parts.join(", "))
}

/// A point in a report: `(x, y)` with four decimals each.
pub fn point4<const D: usize>(q: &[f64; D]) -> String {
    let parts: Vec<String> = q.iter().map(|v| format!("{v:.4}")).collect();
    format!("({})", parts.join(", "))
}
