//! `codesign tasks`: the task reference, straight from `shared::task`.

use std::io::Write;

use serde_json::{Value, json};
use shared::task::{ShapeKind, TaskId, TaskSpec};

use super::CliError;

pub fn run(task: Option<TaskId>, as_json: bool, out: &mut impl Write) -> Result<(), CliError> {
    let tasks: Vec<TaskId> = task.map_or(TaskId::ALL.to_vec(), |t| vec![t]);
    // Writing to stdout can only fail when the reader went away (a closed pipe): nothing to report.
    if as_json {
        let v: Vec<Value> = tasks.iter().map(|t| to_json(t.spec())).collect();
        let _ = writeln!(
            out,
            "{}",
            serde_json::to_string_pretty(&v).unwrap_or_default()
        );
    } else {
        for t in tasks {
            let _ = write_text(t.spec(), out);
        }
    }
    Ok(())
}

fn shape_text(kind: &ShapeKind) -> String {
    match kind {
        ShapeKind::Disk { radius } => format!("disk r={radius}"),
        ShapeKind::Polygon { vertices } => format!("polygon of {} vertices", vertices.len()),
        ShapeKind::Cube { half } => format!("cube half-side={half}"),
    }
}

fn write_text(s: &TaskSpec, out: &mut impl Write) -> std::io::Result<()> {
    writeln!(out, "{} — {}", s.name, s.summary)?;
    writeln!(out, "  morphology:")?;
    for p in s.morphology {
        writeln!(
            out,
            "    {:<14} [{:.4}, {:.4}] {:<4} {}",
            p.name, p.lower, p.upper, p.unit, p.doc
        )?;
    }
    writeln!(out, "  shapes:")?;
    for (i, sh) in s.shapes.iter().enumerate() {
        writeln!(
            out,
            "    {i:>2} {:<10} {:<24} mass {:.4} friction {:.3}",
            sh.name,
            shape_text(&sh.kind),
            sh.mass,
            sh.friction
        )?;
    }
    let obs: Vec<&str> = s.observation.iter().map(|f| f.name).collect();
    writeln!(out, "  observation ({}): {}", obs.len(), obs.join(", "))?;
    let acts: Vec<String> = s
        .actions
        .iter()
        .map(|a| format!("{} (x{} {})", a.name, a.scale, a.unit))
        .collect();
    writeln!(out, "  action ({}): {}", acts.len(), acts.join(", "))?;
    let t = &s.timing;
    writeln!(
        out,
        "  timing: physics {:.5} s, {} steps per action, horizon {} actions, policy every {} ms on the 1 kHz path",
        t.physics_dt, t.steps_per_action, t.horizon_actions, t.period_cycles
    )?;
    writeln!(
        out,
        "  disturbance: {:?} every {:.5} s (a force acts {:.5} s), train sigma {}, sweep 0..{}",
        s.disturbance.kind,
        s.disturbance.interval,
        s.disturbance.pulse,
        s.disturbance.train_sigma,
        s.disturbance.sweep_max_sigma
    )?;
    writeln!(
        out,
        "  friction: {:?} of the surfaces' coefficients, floor {:.4}, tool {:.4}",
        s.contact.rule, s.contact.floor, s.contact.tool
    )?;
    writeln!(
        out,
        "  reward: w_E {} (0 is the w/o-MEE ablation), r_suc {}; design score success + {} x caging (BO, GA: {} x), {} search iterations",
        s.mee_reward_weight,
        s.success_reward,
        s.score_mee_weight,
        s.baseline_score_mee_weight,
        s.design_iterations
    )?;
    writeln!(out)
}

fn to_json(s: &TaskSpec) -> Value {
    json!({
        "name": s.name,
        "summary": s.summary,
        "morphology": s.morphology.iter().map(|p| json!({
            "name": p.name, "unit": p.unit, "lower": p.lower, "upper": p.upper, "doc": p.doc,
        })).collect::<Vec<_>>(),
        "shapes": s.shapes.iter().map(|sh| json!({
            "name": sh.name, "kind": shape_text(&sh.kind), "mass": sh.mass,
            "friction": sh.friction, "height": sh.height,
            "bounding_radius": sh.kind.bounding_radius(),
        })).collect::<Vec<_>>(),
        "observation": s.observation.iter().map(|f| json!({"name": f.name, "doc": f.to_string(), "scale": f.scale, "unit": f.unit})).collect::<Vec<_>>(),
        "actions": s.actions.iter().map(|a| json!({
            "name": a.name, "unit": a.unit, "scale": a.scale,
            "max_velocity": a.limits.velocity, "max_acceleration": a.limits.acceleration,
            "max_jerk": a.limits.jerk,
        })).collect::<Vec<_>>(),
        "joints": s.joints.iter().map(|j| json!({
            "name": j.name, "unit": j.unit, "lower": j.lower, "upper": j.upper,
        })).collect::<Vec<_>>(),
        "timing": {
            "physics_dt": s.timing.physics_dt,
            "steps_per_action": s.timing.steps_per_action,
            "horizon_actions": s.timing.horizon_actions,
            "period_cycles": s.timing.period_cycles,
        },
        "disturbance": {
            "kind": format!("{:?}", s.disturbance.kind),
            "interval": s.disturbance.interval,
            "pulse": s.disturbance.pulse,
            "train_sigma": s.disturbance.train_sigma,
            "sweep_max_sigma": s.disturbance.sweep_max_sigma,
        },
        "contact": {
            "rule": format!("{:?}", s.contact.rule),
            "floor": s.contact.floor,
            "tool": s.contact.tool,
        },
        "mee_reward_weight": s.mee_reward_weight,
        "success_reward": s.success_reward,
        "score_mee_weight": s.score_mee_weight,
        "baseline_score_mee_weight": s.baseline_score_mee_weight,
        "design_iterations": s.design_iterations,
    })
}
