//! What a training run keeps in its folder besides checkpoints, one concept per file (the
//! training loop itself is [`crate::train`]).
//!
//! * [`csv_log`] — `log.csv`: the per-iteration row, the column schema, the resumable writer.
//! * [`best`] — the best periodic evaluation kept in `RUN/best/`.

pub mod best;
pub mod csv_log;

pub use best::BestEval;
pub use csv_log::{csv_header, csv_header_stage1, IterLog, STUDENT_EVAL_COLUMNS, TIMING_COLUMNS};
