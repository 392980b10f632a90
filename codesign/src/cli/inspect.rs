//! `codesign inspect FILE.blob`: decode a blob with every check and print its header.

use std::io::Write;
use std::path::Path;

use serde_json::json;
use shared::blob::{self, MAX_BLOB_LEN, PolicyBlob};
use shared::policy::Activation;

use super::CliError;
use crate::io::read_bounded;

pub fn run(path: &Path, as_json: bool, out: &mut impl Write) -> Result<(), CliError> {
    let bytes = read_bounded(path, MAX_BLOB_LEN, "policy blob")?;
    let blob = blob::decode(&bytes).map_err(|source| CliError::Blob {
        path: path.to_path_buf(),
        source,
    })?;
    let crc = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().unwrap_or([0; 4]));
    // Writing to stdout can only fail when the reader went away: nothing to report.
    let _ = if as_json {
        writeln!(out, "{}", to_json(&blob, bytes.len(), crc))
    } else {
        write_text(&blob, bytes.len(), crc, out)
    };
    Ok(())
}

fn layers(blob: &PolicyBlob<'_>) -> Vec<(usize, usize, Option<f32>)> {
    blob.network
        .layers()
        .iter()
        .map(|l| {
            let step = match l.activation {
                Activation::Linear => None,
                Activation::Table { step, .. } => Some(step),
            };
            (l.inputs, l.outputs, step)
        })
        .collect()
}

fn write_text(
    blob: &PolicyBlob<'_>,
    len: usize,
    crc: u32,
    out: &mut impl Write,
) -> std::io::Result<()> {
    let spec = blob.task().spec();
    writeln!(
        out,
        "policy blob: format version {}, {len} bytes, CRC-32 {crc:#010x} (valid)",
        blob::VERSION
    )?;
    writeln!(out, "task: {}", blob.task())?;
    writeln!(out, "morphology:")?;
    for (p, v) in spec.morphology.iter().zip(blob.morphology.values()) {
        writeln!(out, "  {:<14} {v:.6} {}", p.name, p.unit)?;
    }
    writeln!(
        out,
        "network: {} observations -> {} actions",
        blob.network.input_width(),
        blob.network.output_width()
    )?;
    for (i, (inputs, outputs, step)) in layers(blob).into_iter().enumerate() {
        match step {
            Some(step) => writeln!(
                out,
                "  layer {i}: {inputs} -> {outputs}, int8, activation table (step {step})"
            )?,
            None => writeln!(out, "  layer {i}: {inputs} -> {outputs}, int8, linear")?,
        }
    }
    let scales: Vec<String> = spec
        .actions
        .iter()
        .zip(&blob.action_scale)
        .map(|(a, s)| format!("{} x{s} {}", a.name, a.unit))
        .collect();
    writeln!(out, "action scaling: {}", scales.join(", "))?;
    writeln!(
        out,
        "policy period: {} control cycles ({} Hz at 1 kHz)",
        blob.period_cycles,
        1000.0 / blob.period_cycles as f64
    )?;
    let p = &blob.provenance;
    writeln!(
        out,
        "provenance: seed {}, {} training steps, success rate at export {:.3}",
        p.seed, p.training_steps, p.success_rate
    )
}

fn to_json(blob: &PolicyBlob<'_>, len: usize, crc: u32) -> serde_json::Value {
    let spec = blob.task().spec();
    json!({
        "format_version": blob::VERSION,
        "bytes": len,
        "crc32": format!("{crc:#010x}"),
        "task": blob.task().name(),
        "morphology": spec.morphology.iter().zip(blob.morphology.values())
            .map(|(p, v)| json!({"name": p.name, "value": v, "unit": p.unit})).collect::<Vec<_>>(),
        "observations": blob.network.input_width(),
        "actions": blob.network.output_width(),
        "layers": layers(blob).into_iter().map(|(i, o, step)| json!({
            "inputs": i, "outputs": o, "activation": if step.is_some() { "table" } else { "linear" },
            "table_step": step,
        })).collect::<Vec<_>>(),
        "action_scale": blob.action_scale.as_slice(),
        "period_cycles": blob.period_cycles,
        "provenance": {
            "seed": blob.provenance.seed,
            "training_steps": blob.provenance.training_steps,
            "success_rate": blob.provenance.success_rate,
        },
    })
}
