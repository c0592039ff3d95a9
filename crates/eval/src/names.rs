//! Values named by a fixed table of `(name, value)` pairs — `haic robustness`'s axes (`AXES`) and
//! `--leave-one-out`'s groups (`GROUPS`) — and the label a sweep's row gives its checkpoint.

use std::path::Path;

use crate::EvalError;

/// The value of `table` named `s`.
///
/// # Errors
/// An unknown name, as `what` (the message lists the known names).
pub(crate) fn parse<T: Copy>(
    table: &[(&'static str, T)],
    what: &str,
    s: &str,
) -> Result<T, EvalError> {
    table
        .iter()
        .find(|(n, _)| *n == s)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let known: Vec<&str> = table.iter().map(|(n, _)| *n).collect();
            EvalError::invalid(
                what,
                format!("expected one of {}, found `{s}`", known.join(", ")),
            )
        })
}

/// The name of `v` in `table`.
///
/// # Panics
/// `v` is not in `table` (each enum's table lists every value).
pub(crate) fn name<T: Copy + PartialEq>(table: &[(&'static str, T)], v: T) -> &'static str {
    table
        .iter()
        .find(|(_, x)| *x == v)
        .map(|(n, _)| *n)
        .expect("every value is listed in its table")
}

/// A checkpoint's label in a sweep's rows: a run folder's name, or `RUN/ckpt_X` for
/// `runs/RUN/checkpoints/ckpt_X.bin`.
pub(crate) fn checkpoint_label(p: &Path) -> String {
    let name = |q: &Path| q.file_name().map(|s| s.to_string_lossy().into_owned());
    if p.is_dir() {
        name(p)
    } else {
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        p.parent()
            .and_then(Path::parent)
            .and_then(name)
            .map(|r| format!("{r}/{stem}"))
    }
    .unwrap_or_else(|| p.display().to_string())
}
