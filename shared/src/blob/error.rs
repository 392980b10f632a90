//! Everything that can be wrong with a policy blob, each with its own variant.

use core::fmt;

use crate::policy::NetworkError;
use crate::task::{MorphologyError, TaskId};

/// Which part of the payload was being read or written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// The task code.
    Task,
    /// The number of morphology values.
    MorphologyCount,
    /// The name of morphology value `i`.
    MorphologyName(u8),
    /// Morphology value `i`.
    MorphologyValue(u8),
    /// The observation length.
    ObservationCount,
    /// Normalisation mean `i`.
    ObservationMean(u8),
    /// Normalisation gain `i`.
    ObservationGain(u8),
    /// The number of layers.
    LayerCount,
    /// Input width of layer `l`.
    LayerInputs(u8),
    /// Output width of layer `l`.
    LayerOutputs(u8),
    /// Weights of layer `l`.
    LayerWeights(u8),
    /// Weight scales of layer `l`.
    LayerScales(u8),
    /// Biases of layer `l`.
    LayerBiases(u8),
    /// Activation code of layer `l`.
    LayerActivation(u8),
    /// Activation table step of layer `l`.
    LayerTableStep(u8),
    /// Activation table of layer `l`.
    LayerTable(u8),
    /// The number of action scales.
    ActionCount,
    /// Action scale `i`.
    ActionScale(u8),
    /// The policy period.
    Period,
    /// Provenance: training seed.
    Seed,
    /// Provenance: training steps.
    TrainingSteps,
    /// Provenance: success rate at export.
    SuccessRate,
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Field::Task => f.write_str("task"),
            Field::MorphologyCount => f.write_str("morphology count"),
            Field::MorphologyName(i) => write!(f, "morphology name {i}"),
            Field::MorphologyValue(i) => write!(f, "morphology value {i}"),
            Field::ObservationCount => f.write_str("observation count"),
            Field::ObservationMean(i) => write!(f, "observation mean {i}"),
            Field::ObservationGain(i) => write!(f, "observation gain {i}"),
            Field::LayerCount => f.write_str("layer count"),
            Field::LayerInputs(l) => write!(f, "layer {l} inputs"),
            Field::LayerOutputs(l) => write!(f, "layer {l} outputs"),
            Field::LayerWeights(l) => write!(f, "layer {l} weights"),
            Field::LayerScales(l) => write!(f, "layer {l} scales"),
            Field::LayerBiases(l) => write!(f, "layer {l} biases"),
            Field::LayerActivation(l) => write!(f, "layer {l} activation"),
            Field::LayerTableStep(l) => write!(f, "layer {l} table step"),
            Field::LayerTable(l) => write!(f, "layer {l} activation table"),
            Field::ActionCount => f.write_str("action count"),
            Field::ActionScale(i) => write!(f, "action scale {i}"),
            Field::Period => f.write_str("policy period"),
            Field::Seed => f.write_str("seed"),
            Field::TrainingSteps => f.write_str("training steps"),
            Field::SuccessRate => f.write_str("success rate"),
        }
    }
}

/// Why bytes are not a valid policy blob (decoding), or a blob cannot be written (encoding).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BlobError {
    /// The file does not start with the blob magic.
    BadMagic {
        /// The first (up to 8) bytes found.
        found: [u8; 8],
    },
    /// The format version is not one this build reads.
    UnsupportedVersion {
        /// Version found.
        found: u16,
        /// Version supported.
        supported: u16,
    },
    /// The bytes end before the header says they should.
    Truncated {
        /// Bytes present.
        len: usize,
        /// Bytes the header requires.
        needed: usize,
    },
    /// Bytes follow the checksum.
    TrailingBytes {
        /// Bytes present.
        len: usize,
        /// Bytes the header declares.
        expected: usize,
    },
    /// The CRC-32 over header and payload does not match the stored one.
    ChecksumMismatch {
        /// CRC stored in the blob.
        stored: u32,
        /// CRC computed over the bytes.
        computed: u32,
    },
    /// A field runs past the end of the payload.
    FieldTruncated {
        /// The field.
        field: Field,
        /// Byte offset in the blob where it starts.
        at: usize,
    },
    /// A field's bytes are not a valid encoding.
    FieldMalformed {
        /// The field.
        field: Field,
        /// Byte offset in the blob where it starts.
        at: usize,
    },
    /// The payload has bytes after its last field.
    PayloadTrailing {
        /// Byte offset in the blob of the first unread byte.
        at: usize,
    },
    /// The task code is not a known task.
    UnknownTask {
        /// Code found.
        code: u8,
    },
    /// A count (layers, widths, entries) is above what this format allows.
    CountOverLimit {
        /// The field.
        field: Field,
        /// Count found.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// A morphology name differs from the task's schema (the blob was written against another
    /// schema).
    MorphologyName {
        /// Index of the parameter.
        index: u8,
        /// Name the schema has.
        expected: &'static str,
    },
    /// The morphology values are not a valid design.
    Morphology(MorphologyError),
    /// The network does not match the task's observation or action layout.
    LayoutMismatch {
        /// The task.
        task: TaskId,
        /// `true`: input width vs observation; `false`: output width vs action.
        input: bool,
        /// Width the task requires.
        expected: usize,
        /// Width of the network.
        got: usize,
    },
    /// The network is malformed (shapes, scales, tables).
    Network(NetworkError),
    /// An activation code is unknown.
    UnknownActivation {
        /// The layer.
        layer: u8,
        /// Code found.
        code: u8,
    },
    /// An action scale is NaN, infinite or not positive.
    BadActionScale {
        /// The action entry.
        index: u8,
    },
    /// The action scales are not one per action of the task.
    ActionCount {
        /// Actions of the task.
        expected: usize,
        /// Scales given.
        got: usize,
    },
    /// The policy period is 0 cycles.
    ZeroPeriod,
    /// The success rate at export is not in `[0, 1]`.
    BadSuccessRate,
    /// The output buffer is too small for the encoded blob.
    BufferTooSmall {
        /// Bytes available.
        capacity: usize,
    },
}

impl fmt::Display for BlobError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            BlobError::BadMagic { found } => write!(
                f,
                "not a policy blob: bad magic {found:02x?} (expected {:02x?})",
                super::MAGIC
            ),
            BlobError::UnsupportedVersion { found, supported } => write!(
                f,
                "unsupported blob format version {found} (this build reads version {supported})"
            ),
            BlobError::Truncated { len, needed } => {
                write!(
                    f,
                    "blob truncated at byte {len}: the header requires {needed} bytes"
                )
            }
            BlobError::TrailingBytes { len, expected } => write!(
                f,
                "blob has {len} bytes but its header declares {expected}: trailing bytes"
            ),
            BlobError::ChecksumMismatch { stored, computed } => write!(
                f,
                "blob checksum mismatch: stored CRC-32 {stored:#010x}, computed {computed:#010x} (the file is corrupted)"
            ),
            BlobError::FieldTruncated { field, at } => {
                write!(
                    f,
                    "blob field '{field}' at byte {at} runs past the end of the payload"
                )
            }
            BlobError::FieldMalformed { field, at } => {
                write!(
                    f,
                    "blob field '{field}' at byte {at} is not a valid encoding"
                )
            }
            BlobError::PayloadTrailing { at } => {
                write!(f, "blob payload has unread bytes from byte {at}")
            }
            BlobError::UnknownTask { code } => {
                write!(f, "blob task code {code} is not a known task")
            }
            BlobError::CountOverLimit { field, count, max } => {
                write!(f, "blob field '{field}': {count} is over the limit {max}")
            }
            BlobError::MorphologyName { index, expected } => write!(
                f,
                "blob morphology name {index} does not match the task schema (expected '{expected}')"
            ),
            BlobError::Morphology(e) => write!(f, "blob morphology: {e}"),
            BlobError::LayoutMismatch {
                task,
                input,
                expected,
                got,
            } => {
                let (what, layout) = if input {
                    ("input", "observation")
                } else {
                    ("output", "action")
                };
                write!(
                    f,
                    "blob network {what} width {got} does not match the {expected}-entry {layout} of {task}"
                )
            }
            BlobError::Network(e) => write!(f, "blob network: {e}"),
            BlobError::UnknownActivation { layer, code } => {
                write!(f, "blob layer {layer}: unknown activation code {code}")
            }
            BlobError::BadActionScale { index } => write!(
                f,
                "blob action scale {index} is not a finite positive number"
            ),
            BlobError::ActionCount { expected, got } => write!(
                f,
                "blob has {got} action scales, the task has {expected} actions"
            ),
            BlobError::ZeroPeriod => f.write_str("blob policy period is 0 control cycles"),
            BlobError::BadSuccessRate => {
                f.write_str("blob provenance success rate is not a number in [0, 1]")
            }
            BlobError::BufferTooSmall { capacity } => {
                write!(f, "blob does not fit the {capacity}-byte output buffer")
            }
        }
    }
}

impl From<NetworkError> for BlobError {
    fn from(e: NetworkError) -> Self {
        BlobError::Network(e)
    }
}

impl From<MorphologyError> for BlobError {
    fn from(e: MorphologyError) -> Self {
        BlobError::Morphology(e)
    }
}

impl core::error::Error for BlobError {}
