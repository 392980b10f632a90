//! The policy blob: a frozen int8 policy together with the design it was chosen for, as
//! `codesign export` writes it and `runtime` loads it.
//!
//! Layout (all little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 0..8 | [`MAGIC`] |
//! | 8..10 | format [`VERSION`] (u16) |
//! | 10..14 | payload length `n` (u32) |
//! | 14..14+n | payload: postcard-encoded fields, in the order below |
//! | 14+n..18+n | CRC-32 (IEEE) of bytes `0..14+n` |
//!
//! Payload fields: task code (u8); morphology count (u8) and per parameter its name (str) and
//! value (f64); observation count (u8), normalisation means then gains (f32 each); layer count
//! (u8) and per layer inputs, outputs (u16), weights (bytes, int8 row-major), scales (f32 per
//! output), biases (i32 per output), activation code (u8: 0 linear, 1 table) and for a table its
//! step (f32) and entries (bytes); action count (u8) and scales (f32 each); policy period in
//! control cycles (u16); provenance: seed (u64), training steps (u64), success rate at export
//! (f32).
//!
//! Decoding borrows weights and tables from the input bytes: no allocation, no copy of the
//! weights, and no panic on any input. Every malformed input gets its own [`BlobError`].

mod crc32;
mod error;

pub use crc32::crc32;
pub use error::{BlobError, Field};

use serde::{Deserialize, Serialize};

use crate::policy::{
    ACTIVATION_TABLE_LEN, Activation, LayerParams, MAX_LAYERS, MAX_WIDTH, Network, ObsNorm,
};
use crate::task::{MAX_ACTION, MAX_MORPHOLOGY, MAX_OBSERVATION, Morphology, TaskId};

/// The first eight bytes of every blob.
pub const MAGIC: [u8; 8] = *b"CCOPOLB\x00";
/// The format version this build writes and reads. 2: the network's input is 16-bit
/// (`shared::policy::INPUT_LIMIT`), so the normalisation gains of a version-1 blob, made for
/// an 8-bit input, mean something else.
pub const VERSION: u16 = 2;
/// Magic, version and payload length.
pub const HEADER_LEN: usize = 14;
/// The trailing CRC-32.
pub const CRC_LEN: usize = 4;
/// An upper bound on the size of any blob this format allows, bytes: a buffer this large always
/// fits [`encode`]'s output.
pub const MAX_BLOB_LEN: usize = HEADER_LEN
    + CRC_LEN
    + 64
    + MAX_MORPHOLOGY * 64
    + MAX_OBSERVATION * 8
    + MAX_LAYERS * (16 + MAX_WIDTH * MAX_WIDTH + MAX_WIDTH * 9 + 16 + ACTIVATION_TABLE_LEN)
    + MAX_ACTION * 4;

/// Where a policy came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Provenance {
    /// Training seed.
    pub seed: u64,
    /// Environment steps of training.
    pub training_steps: u64,
    /// Success rate measured at export (int8 policy, the chosen design), in `[0, 1]`.
    pub success_rate: f32,
}

/// A decoded (or to-be-encoded) policy blob.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyBlob<'a> {
    /// The design the policy runs with.
    pub morphology: Morphology,
    /// The int8 network with its input normalisation.
    pub network: Network<'a>,
    /// Command = clamp(action, -1, 1) * scale, per action entry.
    pub action_scale: heapless::Vec<f32, MAX_ACTION>,
    /// The policy runs every this many 1 kHz control cycles.
    pub period_cycles: u16,
    /// Where it came from.
    pub provenance: Provenance,
}

impl PolicyBlob<'_> {
    /// The task.
    pub fn task(&self) -> TaskId {
        self.morphology.task()
    }

    /// Checks that the parts agree with each other and with the task: network widths against the
    /// task's observation and action layouts, finite positive action scales, a non-zero period,
    /// a success rate in `[0, 1]`. (The morphology and the network check themselves when built.)
    pub fn check(&self) -> Result<(), BlobError> {
        let spec = self.task().spec();
        let (obs, act) = (spec.observation.len(), spec.actions.len());
        let (inputs, outputs) = (self.network.input_width(), self.network.output_width());
        if inputs != obs {
            return Err(BlobError::LayoutMismatch {
                task: self.task(),
                input: true,
                expected: obs,
                got: inputs,
            });
        }
        if outputs != act {
            return Err(BlobError::LayoutMismatch {
                task: self.task(),
                input: false,
                expected: act,
                got: outputs,
            });
        }
        if self.action_scale.len() != act {
            return Err(BlobError::ActionCount {
                expected: act,
                got: self.action_scale.len(),
            });
        }
        for (i, s) in self.action_scale.iter().enumerate() {
            if !(s.is_finite() && *s > 0.0) {
                return Err(BlobError::BadActionScale { index: i as u8 });
            }
        }
        if self.period_cycles == 0 {
            return Err(BlobError::ZeroPeriod);
        }
        let r = self.provenance.success_rate;
        if !(0.0..=1.0).contains(&r) {
            return Err(BlobError::BadSuccessRate);
        }
        Ok(())
    }
}

/// Writes `blob` into `out` and returns the number of bytes written. Checks the blob first
/// ([`PolicyBlob::check`]), so that nothing is written that [`decode`] would refuse.
pub fn encode(blob: &PolicyBlob<'_>, out: &mut [u8]) -> Result<usize, BlobError> {
    blob.check()?;
    let capacity = out.len();
    if capacity < HEADER_LEN + CRC_LEN {
        return Err(BlobError::BufferTooSmall { capacity });
    }
    let mut w = Writer {
        buf: out,
        pos: HEADER_LEN,
    };
    write_payload(&mut w, blob)?;
    let payload_end = w.pos;
    frame(w.buf, payload_end)
}

/// Fills in the header and the CRC around a payload already written at `HEADER_LEN..end`.
fn frame(buf: &mut [u8], end: usize) -> Result<usize, BlobError> {
    let capacity = buf.len();
    if end + CRC_LEN > capacity {
        return Err(BlobError::BufferTooSmall { capacity });
    }
    buf[..8].copy_from_slice(&MAGIC);
    buf[8..10].copy_from_slice(&VERSION.to_le_bytes());
    buf[10..14].copy_from_slice(&((end - HEADER_LEN) as u32).to_le_bytes());
    let crc = crc32(&buf[..end]);
    buf[end..end + CRC_LEN].copy_from_slice(&crc.to_le_bytes());
    Ok(end + CRC_LEN)
}

fn write_payload(w: &mut Writer<'_>, blob: &PolicyBlob<'_>) -> Result<(), BlobError> {
    let task = blob.task();
    w.put(&(task as u8))?;
    let schema = task.spec().morphology;
    w.put(&(schema.len() as u8))?;
    for (spec, value) in schema.iter().zip(blob.morphology.values()) {
        w.put(&spec.name)?;
        w.put(value)?;
    }
    let norm = blob.network.norm();
    w.put(&(norm.len as u8))?;
    for m in &norm.mean[..norm.len] {
        w.put(m)?;
    }
    for g in &norm.gain[..norm.len] {
        w.put(g)?;
    }
    let layers = blob.network.layers();
    w.put(&(layers.len() as u8))?;
    for layer in layers {
        w.put(&(layer.inputs as u16))?;
        w.put(&(layer.outputs as u16))?;
        w.put(&layer.weights)?;
        for s in &layer.scales[..layer.outputs] {
            w.put(s)?;
        }
        for b in &layer.biases[..layer.outputs] {
            w.put(b)?;
        }
        match layer.activation {
            Activation::Linear => w.put(&0u8)?,
            Activation::Table { step, table } => {
                w.put(&1u8)?;
                w.put(&step)?;
                w.put(&table)?;
            }
        }
    }
    w.put(&(blob.action_scale.len() as u8))?;
    for s in &blob.action_scale {
        w.put(s)?;
    }
    w.put(&blob.period_cycles)?;
    w.put(&blob.provenance.seed)?;
    w.put(&blob.provenance.training_steps)?;
    w.put(&blob.provenance.success_rate)?;
    Ok(())
}

/// Reads a blob from `bytes`, checking magic, version, length, checksum, every field and every
/// cross-field rule. Weights and tables are borrowed from `bytes`.
pub fn decode(bytes: &[u8]) -> Result<PolicyBlob<'_>, BlobError> {
    let len = bytes.len();
    let head = len.min(8);
    if bytes[..head] != MAGIC[..head] {
        let mut found = [0u8; 8];
        found[..head].copy_from_slice(&bytes[..head]);
        return Err(BlobError::BadMagic { found });
    }
    if len < HEADER_LEN + CRC_LEN {
        return Err(BlobError::Truncated {
            len,
            needed: HEADER_LEN + CRC_LEN,
        });
    }
    let version = u16::from_le_bytes([bytes[8], bytes[9]]);
    if version != VERSION {
        return Err(BlobError::UnsupportedVersion {
            found: version,
            supported: VERSION,
        });
    }
    let payload_len = u32::from_le_bytes([bytes[10], bytes[11], bytes[12], bytes[13]]) as usize;
    let total = HEADER_LEN
        .saturating_add(payload_len)
        .saturating_add(CRC_LEN);
    if len < total {
        return Err(BlobError::Truncated { len, needed: total });
    }
    if len > total {
        return Err(BlobError::TrailingBytes {
            len,
            expected: total,
        });
    }
    let end = HEADER_LEN + payload_len;
    let stored = u32::from_le_bytes([bytes[end], bytes[end + 1], bytes[end + 2], bytes[end + 3]]);
    let computed = crc32(&bytes[..end]);
    if stored != computed {
        return Err(BlobError::ChecksumMismatch { stored, computed });
    }
    let mut r = Reader {
        buf: bytes,
        pos: HEADER_LEN,
        end,
    };
    let blob = read_payload(&mut r)?;
    if r.pos != end {
        return Err(BlobError::PayloadTrailing { at: r.pos });
    }
    blob.check()?;
    Ok(blob)
}

fn read_payload<'a>(r: &mut Reader<'a>) -> Result<PolicyBlob<'a>, BlobError> {
    let code: u8 = r.take(Field::Task)?;
    let task = TaskId::from_code(code).ok_or(BlobError::UnknownTask { code })?;
    let schema = task.spec().morphology;

    let count = r.count(Field::MorphologyCount, MAX_MORPHOLOGY)?;
    let mut values = [0.0f64; MAX_MORPHOLOGY];
    for (i, value) in values.iter_mut().enumerate().take(count) {
        let name: &str = r.take(Field::MorphologyName(i as u8))?;
        *value = r.take(Field::MorphologyValue(i as u8))?;
        if let Some(spec) = schema.get(i)
            && spec.name != name
        {
            return Err(BlobError::MorphologyName {
                index: i as u8,
                expected: spec.name,
            });
        }
    }
    let morphology = Morphology::new(task, &values[..count])?;

    let obs = r.count(Field::ObservationCount, MAX_OBSERVATION)?;
    let mut norm = ObsNorm {
        len: obs,
        mean: [0.0; MAX_OBSERVATION],
        gain: [0.0; MAX_OBSERVATION],
    };
    for i in 0..obs {
        norm.mean[i] = r.take(Field::ObservationMean(i as u8))?;
    }
    for i in 0..obs {
        norm.gain[i] = r.take(Field::ObservationGain(i as u8))?;
    }

    let layer_count = r.count(Field::LayerCount, MAX_LAYERS)?;
    let mut scales = [[0.0f32; MAX_WIDTH]; MAX_LAYERS];
    let mut biases = [[0i32; MAX_WIDTH]; MAX_LAYERS];
    let mut shapes: [(usize, usize, &'a [u8], Activation<'a>); MAX_LAYERS] =
        [(0, 0, &[], Activation::Linear); MAX_LAYERS];
    let mut params: heapless::Vec<LayerParams<'a, '_>, MAX_LAYERS> = heapless::Vec::new();
    for l in 0..layer_count {
        let li = l as u8;
        let inputs = r.width(Field::LayerInputs(li))?;
        let outputs = r.width(Field::LayerOutputs(li))?;
        let weights: &'a [u8] = r.take(Field::LayerWeights(li))?;
        for s in &mut scales[l][..outputs] {
            *s = r.take(Field::LayerScales(li))?;
        }
        for b in &mut biases[l][..outputs] {
            *b = r.take(Field::LayerBiases(li))?;
        }
        let activation = match r.take::<u8>(Field::LayerActivation(li))? {
            0 => Activation::Linear,
            1 => Activation::Table {
                step: r.take(Field::LayerTableStep(li))?,
                table: r.take(Field::LayerTable(li))?,
            },
            code => return Err(BlobError::UnknownActivation { layer: li, code }),
        };
        shapes[l] = (inputs, outputs, weights, activation);
    }
    for (l, &(inputs, outputs, weights, activation)) in shapes[..layer_count].iter().enumerate() {
        // Cannot fail: layer_count <= MAX_LAYERS.
        let _ = params.push(LayerParams {
            inputs,
            outputs,
            weights,
            scales: &scales[l][..outputs],
            biases: &biases[l][..outputs],
            activation,
        });
    }
    let network = Network::new(norm, &params)?;

    let actions = r.count(Field::ActionCount, MAX_ACTION)?;
    let mut action_scale = heapless::Vec::new();
    for i in 0..actions {
        let s: f32 = r.take(Field::ActionScale(i as u8))?;
        // Cannot fail: actions <= MAX_ACTION.
        let _ = action_scale.push(s);
    }
    let period_cycles = r.take(Field::Period)?;
    let provenance = Provenance {
        seed: r.take(Field::Seed)?,
        training_steps: r.take(Field::TrainingSteps)?,
        success_rate: r.take(Field::SuccessRate)?,
    };
    Ok(PolicyBlob {
        morphology,
        network,
        action_scale,
        period_cycles,
        provenance,
    })
}

struct Writer<'b> {
    buf: &'b mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn put<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), BlobError> {
        let capacity = self.buf.len();
        // Keep room for the CRC behind the payload.
        let room = capacity.saturating_sub(CRC_LEN);
        let dst = self
            .buf
            .get_mut(self.pos..room)
            .ok_or(BlobError::BufferTooSmall { capacity })?;
        let n = postcard::to_slice(value, dst)
            .map_err(|_| BlobError::BufferTooSmall { capacity })?
            .len();
        self.pos += n;
        Ok(())
    }
}

struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    end: usize,
}

impl<'a> Reader<'a> {
    fn take<T: Deserialize<'a>>(&mut self, field: Field) -> Result<T, BlobError> {
        let at = self.pos;
        match postcard::take_from_bytes::<T>(&self.buf[self.pos..self.end]) {
            Ok((value, rest)) => {
                self.pos = self.end - rest.len();
                Ok(value)
            }
            Err(postcard::Error::DeserializeUnexpectedEnd) => {
                Err(BlobError::FieldTruncated { field, at })
            }
            Err(_) => Err(BlobError::FieldMalformed { field, at }),
        }
    }

    fn count(&mut self, field: Field, max: usize) -> Result<usize, BlobError> {
        let count = self.take::<u8>(field)? as usize;
        if count > max {
            return Err(BlobError::CountOverLimit { field, count, max });
        }
        Ok(count)
    }

    fn width(&mut self, field: Field) -> Result<usize, BlobError> {
        let count = self.take::<u16>(field)? as usize;
        if count > MAX_WIDTH {
            return Err(BlobError::CountOverLimit {
                field,
                count,
                max: MAX_WIDTH,
            });
        }
        Ok(count)
    }
}

#[cfg(test)]
mod tests;
