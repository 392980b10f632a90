//! Round trips and every way a blob can be wrong.

use std::string::String;
use std::vec::Vec;

use super::*;
use crate::policy::NetworkError;
use crate::task::MorphologyError;
use crate::testkit::{RawPolicy, Rng};

/// Everything a payload holds, as plain data that a test can bend out of shape.
#[derive(Clone)]
struct Raw {
    task_code: u8,
    names: Vec<String>,
    policy: RawPolicy,
    activation_codes: Vec<u8>,
    action_scale: Vec<f32>,
    period: u16,
    success: f32,
    /// Overrides of the counts written (to write absurd counts with no data behind them).
    layer_count: Option<u8>,
    obs_count: Option<u8>,
}

impl Raw {
    fn valid(task: TaskId, seed: u64) -> Raw {
        let mut rng = Rng(seed);
        let hidden: Vec<usize> = (0..1 + rng.below(3)).map(|_| 1 + rng.below(48)).collect();
        let policy = RawPolicy::random(task, &hidden, &mut rng);
        let spec = task.spec();
        Raw {
            task_code: task as u8,
            names: spec.morphology.iter().map(|p| p.name.into()).collect(),
            activation_codes: policy
                .layers
                .iter()
                .map(|l| l.table.is_some() as u8)
                .collect(),
            policy,
            action_scale: spec.actions.iter().map(|a| a.scale as f32).collect(),
            period: spec.timing.period_cycles,
            success: 0.875,
            layer_count: None,
            obs_count: None,
        }
    }

    /// Writes the payload in the documented field order and frames it (valid CRC).
    fn bytes(&self) -> Vec<u8> {
        let mut buf = std::vec![0u8; MAX_BLOB_LEN];
        let mut w = Writer {
            buf: &mut buf,
            pos: HEADER_LEN,
        };
        let p = &self.policy;
        w.put(&self.task_code).unwrap();
        w.put(&(self.names.len() as u8)).unwrap();
        for (name, v) in self.names.iter().zip(&p.morphology) {
            w.put(name.as_str()).unwrap();
            w.put(v).unwrap();
        }
        w.put(&self.obs_count.unwrap_or(p.mean.len() as u8))
            .unwrap();
        for m in &p.mean {
            w.put(m).unwrap();
        }
        for g in &p.gain {
            w.put(g).unwrap();
        }
        w.put(&self.layer_count.unwrap_or(p.layers.len() as u8))
            .unwrap();
        for (l, layer) in p.layers.iter().enumerate() {
            w.put(&(layer.inputs as u16)).unwrap();
            w.put(&(layer.outputs as u16)).unwrap();
            w.put(layer.weights.as_slice()).unwrap();
            for s in &layer.scales {
                w.put(s).unwrap();
            }
            for b in &layer.biases {
                w.put(b).unwrap();
            }
            w.put(&self.activation_codes[l]).unwrap();
            if let Some((step, table)) = &layer.table {
                w.put(step).unwrap();
                w.put(table.as_slice()).unwrap();
            }
        }
        w.put(&(self.action_scale.len() as u8)).unwrap();
        for s in &self.action_scale {
            w.put(s).unwrap();
        }
        w.put(&self.period).unwrap();
        w.put(&7u64).unwrap();
        w.put(&1_000_000u64).unwrap();
        w.put(&self.success).unwrap();
        let end = w.pos;
        let n = frame(&mut buf, end).unwrap();
        buf.truncate(n);
        buf
    }
}

fn encoded(blob: &PolicyBlob<'_>) -> Vec<u8> {
    let mut buf = std::vec![0u8; MAX_BLOB_LEN];
    let n = encode(blob, &mut buf).expect("valid blob encodes");
    buf.truncate(n);
    buf
}

#[test]
fn random_policies_round_trip_byte_identically() {
    for (i, task) in TaskId::ALL.into_iter().cycle().take(40).enumerate() {
        let raw = Raw::valid(task, i as u64);
        let blob = raw.policy.blob();
        let bytes = encoded(&blob);
        // The encoder writes exactly the documented layout.
        assert_eq!(bytes, raw.bytes(), "{task} seed {i}");
        let back = decode(&bytes).expect("round trip decodes");
        assert_eq!(back, blob);
        assert_eq!(encoded(&back), bytes);
    }
}

#[test]
fn every_truncation_is_reported_as_truncated() {
    let bytes = Raw::valid(TaskId::VPush, 1).bytes();
    for len in 0..bytes.len() {
        match decode(&bytes[..len]) {
            Err(BlobError::Truncated { len: l, .. }) => assert_eq!(l, len),
            other => panic!("length {len}: {other:?}"),
        }
    }
}

#[test]
fn every_single_bit_flip_is_caught_by_its_own_check() {
    let mut bytes = Raw::valid(TaskId::Catch, 2).bytes();
    let payload_end = bytes.len() - CRC_LEN;
    let mut seen = 0usize;
    for byte in 0..bytes.len() {
        for bit in 0..8 {
            bytes[byte] ^= 1 << bit;
            let r = decode(&bytes).map(|_| ());
            bytes[byte] ^= 1 << bit;
            let ok = match byte {
                0..8 => matches!(r, Err(BlobError::BadMagic { .. })),
                8..10 => {
                    matches!(r, Err(BlobError::UnsupportedVersion { found, supported: VERSION }) if found != VERSION)
                }
                10..14 => matches!(
                    r,
                    Err(BlobError::Truncated { .. } | BlobError::TrailingBytes { .. })
                ),
                _ if byte < payload_end => matches!(r, Err(BlobError::ChecksumMismatch { .. })),
                _ => {
                    matches!(r, Err(BlobError::ChecksumMismatch { stored, computed }) if stored != computed)
                }
            };
            assert!(ok, "bit {bit} of byte {byte}: {r:?}");
            seen += 1;
        }
    }
    assert!(
        seen >= 8 * 1000,
        "blob too small to mean much: {seen} flips"
    );
}

#[test]
fn a_hundred_thousand_payload_mutations_with_valid_crc_never_panic() {
    // The CRC stops random corruption; this drives the field parser itself with framed garbage.
    let base = Raw::valid(TaskId::PandaUPush, 3).bytes();
    let payload = base[HEADER_LEN..base.len() - CRC_LEN].to_vec();
    let mut rng = Rng(99);
    let mut buf = std::vec![0u8; MAX_BLOB_LEN];
    let mut out = std::vec![0u8; MAX_BLOB_LEN];
    let (mut accepted, mut refused) = (0u32, 0u32);
    for _ in 0..100_000 {
        let mut p = payload.clone();
        match rng.below(4) {
            0 => {
                let i = rng.below(p.len());
                p[i] = rng.next_u64() as u8;
            }
            1 => {
                let i = rng.below(p.len());
                p.truncate(i);
            }
            2 => {
                let i = rng.below(p.len());
                p.insert(i, rng.next_u64() as u8);
            }
            _ => {
                // Early bytes hold the counts and names: hit them hardest.
                let i = rng.below(p.len().min(64));
                p[i] = rng.next_u64() as u8;
            }
        }
        buf[HEADER_LEN..HEADER_LEN + p.len()].copy_from_slice(&p);
        let n = frame(&mut buf, HEADER_LEN + p.len()).unwrap();
        match decode(&buf[..n]) {
            Ok(blob) => {
                accepted += 1;
                // What is accepted is a whole blob: it encodes back to the very bytes read,
                // and its network gives finite actions.
                let m = encode(&blob, &mut out).expect("an accepted blob re-encodes");
                assert_eq!(
                    &out[..m],
                    &buf[..n],
                    "an accepted blob re-encodes to other bytes"
                );
                let obs = [0.5f32; crate::task::MAX_OBSERVATION];
                let mut act = [0.0f32; crate::task::MAX_ACTION];
                let dims = blob.network.input_width();
                blob.network
                    .infer(&obs[..dims], &mut act)
                    .expect("an accepted blob infers");
                assert!(act.iter().all(|a| a.is_finite()), "{act:?}");
            }
            Err(e) => {
                // Every error has a message.
                let _ = std::format!("{e}");
                refused += 1;
            }
        }
    }
    assert!(refused > 50_000, "accepted {accepted}, refused {refused}");
    // Weight bytes may take any value: many mutations are valid blobs, and each was checked.
    assert!(accepted > 10_000, "accepted {accepted}, refused {refused}");
}

#[test]
fn wrong_magic_version_and_task_are_named() {
    let bytes = Raw::valid(TaskId::Scoop, 4).bytes();
    let mut b = bytes.clone();
    b[0] = b'X';
    assert!(matches!(decode(&b), Err(BlobError::BadMagic { found }) if found[0] == b'X'));
    let mut b = bytes.clone();
    // A version-1 blob (8-bit input) is refused, not misread.
    b[8] = 1;
    assert_eq!(
        decode(&b),
        Err(BlobError::UnsupportedVersion {
            found: 1,
            supported: VERSION
        })
    );
    assert!(matches!(decode(b"hello"), Err(BlobError::BadMagic { .. })));

    let mut raw = Raw::valid(TaskId::Scoop, 4);
    raw.task_code = 9;
    assert_eq!(
        decode(&raw.bytes()),
        Err(BlobError::UnknownTask { code: 9 })
    );
    // A Scoop payload labelled VPush: the morphology count no longer fits the schema.
    raw.task_code = TaskId::VPush as u8;
    assert!(matches!(
        decode(&raw.bytes()),
        Err(BlobError::MorphologyName {
            index: 0,
            expected: "theta"
        })
    ));
}

#[test]
fn morphology_must_match_the_schema() {
    let mut raw = Raw::valid(TaskId::Catch, 5);
    raw.names[3] = "beta".into();
    assert_eq!(
        decode(&raw.bytes()),
        Err(BlobError::MorphologyName {
            index: 3,
            expected: "alpha0"
        })
    );
    let mut raw = Raw::valid(TaskId::Catch, 5);
    raw.policy.morphology[0] = 11.0;
    assert!(matches!(
        decode(&raw.bytes()),
        Err(BlobError::Morphology(MorphologyError::OutOfBounds {
            name: "d0",
            ..
        }))
    ));
    let mut raw = Raw::valid(TaskId::PandaUPush, 5);
    raw.policy.morphology = std::vec![core::f64::consts::PI / 6.0, 0.05, -1.0, 0.08];
    assert!(matches!(
        decode(&raw.bytes()),
        Err(BlobError::Morphology(
            MorphologyError::MouthTooNarrow { .. }
        ))
    ));
}

#[test]
fn absurd_sizes_are_refused_before_reading() {
    let mut raw = Raw::valid(TaskId::VPush, 6);
    raw.layer_count = Some(200);
    assert_eq!(
        decode(&raw.bytes()),
        Err(BlobError::CountOverLimit {
            field: Field::LayerCount,
            count: 200,
            max: MAX_LAYERS
        })
    );
    let mut raw = Raw::valid(TaskId::VPush, 6);
    raw.obs_count = Some(250);
    assert!(matches!(
        decode(&raw.bytes()),
        Err(BlobError::CountOverLimit {
            field: Field::ObservationCount,
            count: 250,
            ..
        })
    ));
    let mut raw = Raw::valid(TaskId::VPush, 6);
    raw.policy.layers[0].outputs = 60_000;
    assert!(matches!(
        decode(&raw.bytes()),
        Err(BlobError::CountOverLimit {
            field: Field::LayerOutputs(0),
            count: 60_000,
            max: MAX_WIDTH
        })
    ));
    // More weights than inputs x outputs.
    let mut raw = Raw::valid(TaskId::VPush, 6);
    raw.policy.layers[0].weights.push(1);
    assert!(matches!(
        decode(&raw.bytes()),
        Err(BlobError::Network(NetworkError::WeightCount {
            layer: 0,
            ..
        }))
    ));
}

#[test]
fn non_finite_numbers_are_refused_where_they_stand() {
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -1.0] {
        let mut raw = Raw::valid(TaskId::Catch, 7);
        let last = raw.policy.layers.len() - 1;
        raw.policy.layers[last].scales[0] = bad;
        assert_eq!(
            decode(&raw.bytes()),
            Err(BlobError::Network(NetworkError::BadScale {
                layer: last,
                channel: 0
            })),
            "{bad}"
        );
        let mut raw = Raw::valid(TaskId::Catch, 7);
        raw.policy.layers[0].table.as_mut().unwrap().0 = bad;
        assert_eq!(
            decode(&raw.bytes()),
            Err(BlobError::Network(NetworkError::BadTableStep { layer: 0 }))
        );
        let mut raw = Raw::valid(TaskId::Catch, 7);
        raw.action_scale[0] = bad;
        assert_eq!(
            decode(&raw.bytes()),
            Err(BlobError::BadActionScale { index: 0 })
        );
    }
    let mut raw = Raw::valid(TaskId::Catch, 7);
    raw.policy.gain[4] = f32::NAN;
    assert_eq!(
        decode(&raw.bytes()),
        Err(BlobError::Network(NetworkError::BadNormalisation {
            index: 4
        }))
    );
    let mut raw = Raw::valid(TaskId::Catch, 7);
    raw.success = f32::NAN;
    assert_eq!(decode(&raw.bytes()), Err(BlobError::BadSuccessRate));
    // A scale so small that every requantised index would be 0.
    let mut raw = Raw::valid(TaskId::Catch, 7);
    raw.policy.layers[0].scales[1] = 1e-30;
    assert_eq!(
        decode(&raw.bytes()),
        Err(BlobError::Network(NetworkError::ScaleOutOfRange {
            layer: 0,
            channel: 1
        }))
    );
}

#[test]
fn structure_errors_have_their_own_variants() {
    let mut raw = Raw::valid(TaskId::Scoop, 8);
    raw.activation_codes[0] = 7;
    assert_eq!(
        decode(&raw.bytes()),
        Err(BlobError::UnknownActivation { layer: 0, code: 7 })
    );
    let mut raw = Raw::valid(TaskId::Scoop, 8);
    raw.policy.layers[0].table.as_mut().unwrap().1.pop();
    assert!(matches!(
        decode(&raw.bytes()),
        Err(BlobError::Network(NetworkError::TableLength {
            layer: 0,
            got: 4095
        }))
    ));
    let mut raw = Raw::valid(TaskId::Scoop, 8);
    raw.action_scale.pop();
    assert_eq!(
        decode(&raw.bytes()),
        Err(BlobError::ActionCount {
            expected: 4,
            got: 3
        })
    );
    let mut raw = Raw::valid(TaskId::Scoop, 8);
    raw.period = 0;
    assert_eq!(decode(&raw.bytes()), Err(BlobError::ZeroPeriod));
    // A network built for another task's observation.
    let mut raw = Raw::valid(TaskId::VPush, 8);
    raw.policy = RawPolicy::random(TaskId::Catch, &[8], &mut Rng(1));
    raw.policy.morphology = std::vec![1.0];
    raw.activation_codes = std::vec![1, 0];
    assert!(matches!(
        decode(&raw.bytes()),
        Err(BlobError::LayoutMismatch {
            input: true,
            expected: 10,
            got: 12,
            ..
        })
    ));
    // Trailing bytes after the payload's last field, inside a valid frame.
    let bytes = Raw::valid(TaskId::Scoop, 8).bytes();
    let mut buf = std::vec![0u8; bytes.len() + 1];
    let end = bytes.len() - CRC_LEN;
    buf[..end].copy_from_slice(&bytes[..end]);
    buf[end] = 0;
    let n = frame(&mut buf, end + 1).unwrap();
    assert_eq!(
        decode(&buf[..n]),
        Err(BlobError::PayloadTrailing { at: end })
    );
}

#[test]
fn encoding_refuses_small_buffers_and_inconsistent_blobs() {
    let raw = Raw::valid(TaskId::VPush, 9);
    let blob = raw.policy.blob();
    let n = encoded(&blob).len();
    let mut buf = std::vec![0u8; n - 1];
    assert_eq!(
        encode(&blob, &mut buf),
        Err(BlobError::BufferTooSmall { capacity: n - 1 })
    );
    let mut bad = blob.clone();
    bad.period_cycles = 0;
    assert_eq!(
        encode(&bad, &mut std::vec![0u8; n]),
        Err(BlobError::ZeroPeriod)
    );
}

#[test]
fn messages_name_what_is_wrong() {
    let s = std::format!(
        "{}",
        BlobError::ChecksumMismatch {
            stored: 1,
            computed: 2
        }
    );
    assert!(s.contains("0x00000001") && s.contains("0x00000002"), "{s}");
    let s = std::format!(
        "{}",
        BlobError::Truncated {
            len: 10,
            needed: 18
        }
    );
    assert!(s.contains("byte 10"), "{s}");
    let s = std::format!(
        "{}",
        BlobError::CountOverLimit {
            field: Field::LayerOutputs(2),
            count: 300,
            max: 256
        }
    );
    assert!(
        s.contains("layer 2 outputs") && s.contains("300") && s.contains("256"),
        "{s}"
    );
    let s = std::format!(
        "{}",
        BlobError::Network(NetworkError::BadScale {
            layer: 1,
            channel: 3
        })
    );
    assert!(s.contains("layer 1") && s.contains("channel 3"), "{s}");
}
