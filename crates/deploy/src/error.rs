//! The one error enum of `haic-deploy`.
//!
//! Errors are for the non-real-time edges (decoding a sample, configuring, a transport failing).
//! Safety events inside the control loop are not errors: they move the FSM to Damping and are
//! reported as a [`crate::fsm::DampReason`].

/// Every failure `haic-deploy` reports. Messages name the message type or field and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum DeployError {
    /// A CDR sample is shorter than its type needs.
    #[error("{type_name}: CDR sample too short: need {needed} bytes (with the 4-byte encapsulation header), got {got}")]
    CdrTooShort {
        type_name: &'static str,
        needed: usize,
        got: usize,
    },
    /// The encapsulation header is not plain CDR (XCDR1) little- or big-endian.
    #[error("{type_name}: unsupported CDR encapsulation id {found:02x?}: expected [00, 01] (CDR_LE) or [00, 00] (CDR_BE)")]
    CdrEncapsulation {
        type_name: &'static str,
        found: [u8; 2],
    },
    /// An output buffer cannot hold the serialized sample.
    #[error("{type_name}: output buffer too small: need {needed} bytes, got {got}")]
    BufferTooSmall {
        type_name: &'static str,
        needed: usize,
        got: usize,
    },
    /// A configuration value is out of its valid range.
    #[error("deploy config: field `{field}`: {reason}")]
    Config { field: &'static str, reason: String },
    /// A DDS operation (rustdds) failed; `op` names it (e.g. `create participant`, `write`).
    #[error("DDS: {op}: {message}")]
    Dds { op: &'static str, message: String },
    /// The transport (DDS, loopback) failed.
    #[error("transport: {0}")]
    Transport(String),
}
