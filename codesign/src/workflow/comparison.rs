//! The paper's comparison for one task, from nothing: the part of `codesign pipeline --budget
//! paper` that trains every policy seed in the task's conditions of the paper
//! (`runs::pipeline::conditions`), runs the paper's table of MTBO, BO and GA over them (with sampled actions, as the authors' rollouts, and with the
//! mean action beside), sweeps every policy at the paper's sigmas, and draws the pooled sweep
//! figure and the training curves over seeds.
//!
//! Every piece is a folder or file of its own under the pipeline's folder
//! ([`crate::runs::pipeline`] names them), so a run killed anywhere continues where it stopped.
//! The work is a list of items in two stages, the trainings and then the searches and sweeps
//! that read them; a shard `I/N` does items `I, I+N, ...` of each stage and stops at the second
//! stage while another shard's trainings are unfinished. A run without a shard afterwards does
//! what is left and assembles the tables and figures, equal bit for bit to an unsharded run.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use crate::bo::Method;
use crate::error::Result;
use crate::eval::Sampling;
use crate::runs::pipeline::{
    COMPARISON_MD, CURVES_FIGURE, Condition, FIGURES, PAPER_SWEEP, SWEEP4_FIGURE, TABLE,
    TABLE_MEAN, conditions, policy_dir,
};
use crate::runs::sweep::csv;
use crate::runs::table::{Table, markdown};
use crate::runs::train::{CHECKPOINT, evaluated_policy, finished, policy_file};
use crate::workflow::curves::{self, Curves};
use crate::workflow::pipeline::Pipeline;
use crate::workflow::sweep::{self, Sweep};
use crate::workflow::table::{self, TableSpec};
use crate::workflow::train::{self, Training};

/// What the comparison spends beyond its trainings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ComparisonSpend {
    /// Iterations per search; `None`: the task's.
    pub iterations: Option<usize>,
    /// Episodes per query; `None`: the authors' per method.
    pub query_episodes: Option<usize>,
    /// Test episodes per recommended design; `None`: the authors' per method.
    pub test_episodes: Option<usize>,
    /// Episodes per sigma of each policy's sweep (the paper's 250 rollouts per point are 50 per
    /// seed over five seeds).
    pub sweep_episodes: usize,
}

impl ComparisonSpend {
    /// The paper's: the task's iterations, the authors' episodes, 50 sweep episodes per seed.
    pub const PAPER: ComparisonSpend = ComparisonSpend {
        iterations: None,
        query_episodes: None,
        test_episodes: None,
        sweep_episodes: 50,
    };
}

/// The seed the tables' searches start from (`codesign table`'s default), so that `codesign
/// table` over the same policies runs the same searches.
pub const TABLE_SEED: u64 = 0;

/// One training of the comparison.
#[derive(Clone, Debug)]
pub struct Planned {
    /// Its condition.
    pub condition: Condition,
    /// Its seed.
    pub seed: u64,
    /// Its folder.
    pub dir: PathBuf,
}

/// Every training, by seed, then condition (the main one first).
pub fn trainings(a: &Pipeline) -> Vec<Planned> {
    a.seeds
        .iter()
        .flat_map(|&seed| {
            conditions(a.task).iter().map(move |c| Planned {
                condition: *c,
                seed,
                dir: policy_dir(&a.out, c, seed, a.seed),
            })
        })
        .collect()
}

fn train_one(a: &Pipeline, p: &Planned) -> Result<()> {
    train::run(&Training {
        task: a.task,
        steps: None,
        seed: p.seed,
        sigma: p.condition.no_disturbance.then_some(0.0),
        no_mee: p.condition.no_mee,
        config: a.config.clone(),
        out: p.dir.clone(),
        resume: p.dir.join(CHECKPOINT).exists(),
        envs: None,
        checkpoint_every: None,
        quiet: a.quiet,
    })?;
    Ok(())
}

/// The two tables: sampled actions, then the mean action.
pub fn tables(a: &Pipeline, spend: &ComparisonSpend) -> [TableSpec; 2] {
    let plan = trainings(a);
    let policies = |c: &Condition| -> Vec<PathBuf> {
        plan.iter()
            .filter(|p| p.condition == *c)
            .map(|p| {
                // Before the run has trained, the file it will have.
                evaluated_policy(&p.dir, a.task).unwrap_or_else(|_| policy_file(&p.dir, a.task))
            })
            .collect()
    };
    let spec = |sampling: Sampling, dir: &str| TableSpec {
        task: a.task,
        mee_policies: policies(&conditions(a.task)[0]),
        no_mee_policies: policies(&conditions(a.task)[1]),
        methods: vec![Method::Mtbo, Method::Bo, Method::Ga],
        iterations: spend.iterations,
        episodes: spend.query_episodes,
        test_episodes: spend.test_episodes,
        sampling,
        sigma: None,
        seed: TABLE_SEED,
        out: a.out.join(dir),
        paper: a.paper.clone(),
        quiet: a.quiet,
    };
    [
        spec(Sampling::Stochastic, TABLE),
        spec(Sampling::Mean, TABLE_MEAN),
    ]
}

fn sweep_one(a: &Pipeline, spend: &ComparisonSpend, p: &Planned) -> Result<()> {
    let path = p.dir.join(PAPER_SWEEP);
    if path.exists() {
        return Ok(());
    }
    let points = sweep::points(&sweep::run(&Sweep {
        policy: Some(evaluated_policy(&p.dir, a.task)?),
        blob: None,
        task: a.task,
        morphology: None,
        sigmas: None,
        episodes: spend.sweep_episodes,
        horizon: None,
        seed: sweep::policy_seed_sweep(p.seed),
        fidelity: firmware_sim::Fidelity::Kinematic,
        shard: None,
        sampling: Sampling::Stochastic,
        quiet: a.quiet,
    })?);
    crate::io::write_atomically(&path, csv(&points).as_bytes())?;
    Ok(())
}

/// The second stage's items: every search of both tables, then every policy's sweep.
enum Item {
    Search { table: usize, index: usize },
    Sweep(usize),
}

fn items(a: &Pipeline, spend: &ComparisonSpend) -> Result<Vec<Item>> {
    let mut out = Vec::new();
    for (t, spec) in tables(a, spend).iter().enumerate() {
        for index in 0..table::searches(spec)? {
            out.push(Item::Search { table: t, index });
        }
    }
    out.extend((0..trainings(a).len()).map(Item::Sweep));
    Ok(out)
}

fn run_item(
    a: &Pipeline,
    spend: &ComparisonSpend,
    item: &Item,
    log: &mut impl Write,
) -> Result<()> {
    match *item {
        Item::Search { table: t, index } => {
            let spec = &tables(a, spend)[t];
            table::run_searches(spec, |j| j == index, log)?;
        }
        Item::Sweep(k) => sweep_one(a, spend, &trainings(a)[k])?,
    }
    Ok(())
}

/// What a shard did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShardDone {
    /// Trainings it ran (or found finished) of its share.
    pub trainings: usize,
    /// Searches and sweeps of its share it ran; 0 while it waits.
    pub items: usize,
    /// The trainings of other shards that were unfinished, so the second stage waited.
    pub waiting_for: Vec<PathBuf>,
}

/// Runs shard `(i, n)`'s share of the comparison: its trainings, then, once every training is
/// finished, its searches and sweeps. The pipeline's own stages count as one more item.
pub fn run_shard<W: Write>(
    a: &Pipeline,
    spend: &ComparisonSpend,
    (i, n): (usize, usize),
    own_stages: impl FnOnce(&mut W) -> Result<()>,
    log: &mut W,
) -> Result<ShardDone> {
    let plan = trainings(a);
    let mut done = ShardDone {
        trainings: 0,
        items: 0,
        waiting_for: Vec::new(),
    };
    for p in plan.iter().skip(i).step_by(n) {
        train_one(a, p)?;
        done.trainings += 1;
    }
    done.waiting_for = plan
        .iter()
        .filter(|p| !finished(&p.dir))
        .map(|p| p.dir.clone())
        .collect();
    if !done.waiting_for.is_empty() {
        return Ok(done);
    }
    // Item 0 is the pipeline's own stages (search, export, evaluation, sweeps of its seed).
    let items = items(a, spend)?;
    let mut own_stages = Some(own_stages);
    for k in (0..=items.len()).skip(i).step_by(n) {
        if k == 0 {
            if let Some(f) = own_stages.take() {
                f(log)?;
            }
        } else {
            run_item(a, spend, &items[k - 1], log)?;
        }
        done.items += 1;
    }
    Ok(done)
}

/// What the comparison produced.
#[derive(Clone, Debug)]
pub struct ComparisonDone {
    /// The table with sampled actions and the one with the mean action.
    pub tables: [Table; 2],
    /// The pooled sweep figure and the training curves (paths without extension).
    pub figures: [PathBuf; 2],
}

/// Runs every training (the pipeline's first stage, before its own search).
pub fn run_trainings(a: &Pipeline, log: &mut impl Write) -> Result<()> {
    for (k, p) in trainings(a).iter().enumerate() {
        if !a.quiet {
            let _ = writeln!(
                log,
                "== comparison: train {}/{} ({}, seed {}): {}",
                k + 1,
                trainings(a).len(),
                p.condition.name,
                p.seed,
                p.dir.display()
            );
        }
        train_one(a, p)?;
    }
    Ok(())
}

/// Runs what is left of the comparison's second stage and assembles it: both tables, every
/// sweep, the figures and `comparison.md`.
pub fn finish(
    a: &Pipeline,
    spend: &ComparisonSpend,
    log: &mut impl Write,
) -> Result<ComparisonDone> {
    let plan = trainings(a);
    let start = Instant::now();
    for (k, p) in plan.iter().enumerate() {
        if !a.quiet {
            let _ = writeln!(
                log,
                "== comparison: sweep {}/{}: {}",
                k + 1,
                plan.len(),
                p.dir.join(PAPER_SWEEP).display()
            );
        }
        sweep_one(a, spend, p)?;
    }
    let sweeps_s = start.elapsed().as_secs_f64();
    let mut times = Vec::new();
    let mut done = Vec::new();
    for spec in tables(a, spend) {
        if !a.quiet {
            let _ = writeln!(log, "== comparison: table {}", spec.out.display());
        }
        let start = Instant::now();
        done.push(table::run(&spec, log)?);
        times.push(start.elapsed().as_secs_f64());
    }
    let figures = a.out.join(FIGURES);
    crate::io::create_dir(&figures)?;
    let sweep4 = figures.join(SWEEP4_FIGURE);
    let sweeps: Vec<(PathBuf, PathBuf)> = plan
        .iter()
        .map(|p| (p.dir.clone(), p.dir.join(PAPER_SWEEP)))
        .collect();
    crate::workflow::report::sweep_figure(a.task, &sweeps, true, a.paper.as_deref(), &sweep4)?;
    let curves_path = figures.join(CURVES_FIGURE);
    curves::run(&Curves {
        runs: plan.iter().map(|p| p.dir.clone()).collect(),
        title: format!("{}: training success over seeds", a.task),
        out: curves_path.clone(),
    })?;
    let [stochastic, mean]: [Table; 2] = done.try_into().expect("two tables");
    let md = summary_markdown(a, spend, &stochastic, &mean, [sweeps_s, times[0], times[1]]);
    crate::io::write_atomically(&a.out.join(COMPARISON_MD), md.as_bytes())?;
    Ok(ComparisonDone {
        tables: [stochastic, mean],
        figures: [sweep4, curves_path],
    })
}

fn summary_markdown(
    a: &Pipeline,
    spend: &ComparisonSpend,
    stochastic: &Table,
    mean: &Table,
    [sweeps_s, stochastic_s, mean_s]: [f64; 3],
) -> String {
    let seeds: Vec<String> = a.seeds.iter().map(u64::to_string).collect();
    format!(
        "# The paper's comparison: {task}\n\n\
         Policies of seeds {seeds}, each trained in the paper's conditions for this task \
         (w/ and w/o MEE; w/ and w/o disturbance where the paper sweeps it), one `train` \
         folder each (`policies/`, and the pipeline's own `train*/` for seed {own}).\n\n\
         ## The table, actions sampled as the authors' rollouts sample them\n\n{t1}\n\
         ## The same with the mean action (as the runtime runs the blob)\n\n{t2}\n\
         ## Figures\n\n\
         - success against disturbance, every seed's {eps} episodes per sigma pooled per \
         condition, beside the paper's curves: `{FIGURES}/{SWEEP4_FIGURE}.svg`\n\
         - training success over seeds, mean and spread per condition: \
         `{FIGURES}/{CURVES_FIGURE}.svg`\n\n\
         ## This invocation's wall time\n\n\
         Work found finished (a resumed run) costs nothing here, so these are the times of what \
         this invocation did: sweeps {sweeps_s:.0} s, sampled table {stochastic_s:.0} s, \
         mean-action table {mean_s:.0} s.\n",
        task = a.task,
        seeds = seeds.join(", "),
        own = a.seed,
        t1 = markdown(stochastic),
        t2 = markdown(mean),
        eps = spend.sweep_episodes,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workflow::pipeline::{self, Budget, Spend};
    use shared::task::TaskId;
    use std::path::Path;

    fn tiny(out: &Path, config: &Path) -> Pipeline {
        Pipeline {
            task: TaskId::Catch,
            budget: Budget::Paper,
            spend: Spend {
                iterations: 2,
                query_episodes: 2,
                sweep_episodes: 2,
                final_episodes: 4,
                export: (200, 4),
                comparison: Some(ComparisonSpend {
                    iterations: Some(2),
                    query_episodes: Some(2),
                    test_episodes: Some(2),
                    sweep_episodes: 2,
                }),
            },
            seeds: vec![1, 2],
            config: Some(config.to_path_buf()),
            out: out.to_path_buf(),
            paper: None,
            seed: 1,
            ablations: false,
            quiet: true,
        }
    }

    /// Every file the comparison writes (tables, sweeps, curves' data), with its bytes.
    fn comparison_files(out: &Path, a: &Pipeline) -> Vec<(String, Vec<u8>)> {
        let mut files: Vec<PathBuf> = vec![
            out.join(TABLE).join(crate::runs::table::TABLE_JSON),
            out.join(TABLE_MEAN).join(crate::runs::table::TABLE_JSON),
            out.join(FIGURES).join(format!("{CURVES_FIGURE}.csv")),
            out.join(FIGURES).join(format!("{SWEEP4_FIGURE}.svg")),
        ];
        files.extend(trainings(a).iter().map(|p| p.dir.join(PAPER_SWEEP)));
        files.extend(trainings(a).iter().map(|p| p.dir.join(CHECKPOINT)));
        files
            .iter()
            .map(|f| {
                let name = f.strip_prefix(out).unwrap().display().to_string();
                let bytes = std::fs::read(f).unwrap_or_else(|e| panic!("{name}: {e}"));
                let text = String::from_utf8_lossy(&bytes).replace(out.to_str().unwrap(), "DIR");
                (name, text.into_bytes())
            })
            .collect()
    }

    #[test]
    fn the_paper_budget_trains_every_seed_and_condition_and_shards_end_as_one_run() {
        let root = std::env::temp_dir().join(format!("cco-comparison-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        let config = root.join("config.json");
        std::fs::write(
            &config,
            r#"{"ppo": {"total_steps": 512, "num_envs": 4, "rollout_len": 64, "minibatches": 2, "epochs": 1, "hidden": [16, 16]}, "horizon": 40}"#,
        )
        .unwrap();

        let whole = root.join("whole");
        let a = tiny(&whole, &config);
        pipeline::run(&a, &mut std::io::sink()).unwrap();
        // Two seeds in four conditions: the pipeline's own seed in its train*/ folders, the
        // other in policies/.
        let plan = trainings(&a);
        assert_eq!(plan.len(), 8);
        assert!(plan.iter().all(|p| finished(&p.dir)));
        assert!(whole.join("train-nomee-nodist").join(CHECKPOINT).exists());
        assert!(
            whole
                .join("policies/nomee-nodist-s2")
                .join(CHECKPOINT)
                .exists()
        );
        let table: Table = serde_json::from_slice(
            &std::fs::read(whole.join(TABLE).join(crate::runs::table::TABLE_JSON)).unwrap(),
        )
        .unwrap();
        // Three methods, w/ and w/o MEE, each over both seeds' policies.
        assert_eq!(table.rows.len(), 6);
        assert!(table.rows.iter().all(|r| r.searches.len() == 2));
        assert_eq!(table.sampling, Sampling::Stochastic);
        let md = std::fs::read_to_string(whole.join(COMPARISON_MD)).unwrap();
        assert!(
            md.contains("seeds 1, 2") && md.contains("sweep4.svg"),
            "{md}"
        );
        assert!(whole.join(crate::runs::pipeline::REPORT_HTML).exists());

        // The same in two shards: shard 1 first finds shard 0's trainings missing and waits;
        // shard 0 then trains its share and, with shard 1's done, does its searches and sweeps;
        // shard 1 again does its own; a run without a shard assembles the rest.
        let cut = root.join("cut");
        let b = tiny(&cut, &config);
        let first = pipeline::run_shard(&b, (1, 2), &mut std::io::sink()).unwrap();
        assert_eq!(first.trainings, 4);
        assert_eq!(first.items, 0);
        assert_eq!(first.waiting_for.len(), 4);
        let zero = pipeline::run_shard(&b, (0, 2), &mut std::io::sink()).unwrap();
        assert!(zero.waiting_for.is_empty() && zero.items > 0, "{zero:?}");
        let one = pipeline::run_shard(&b, (1, 2), &mut std::io::sink()).unwrap();
        assert!(one.waiting_for.is_empty() && one.items > 0, "{one:?}");
        pipeline::run(&b, &mut std::io::sink()).unwrap();
        assert_eq!(comparison_files(&whole, &a), comparison_files(&cut, &b));
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn panda_upush_trains_only_the_conditions_of_its_table_and_tables_their_best_policies() {
        let mut a = tiny(Path::new("unused"), Path::new("unused.json"));
        a.task = TaskId::PandaUPush;
        let plan = trainings(&a);
        let names: Vec<_> = plan.iter().map(|p| (p.condition.name, p.seed)).collect();
        assert_eq!(
            names,
            [("mee", 1), ("nomee", 1), ("mee", 2), ("nomee", 2)],
            "{names:?}"
        );
        let [t, _] = tables(&a, &ComparisonSpend::PAPER);
        let best = |d: &str| Path::new("unused").join(d).join(crate::runs::train::BEST);
        assert_eq!(
            t.mee_policies,
            [best("train"), best("policies/mee-s2")],
            "{t:?}"
        );
        assert_eq!(
            t.no_mee_policies,
            [best("train-nomee"), best("policies/nomee-s2")],
            "{t:?}"
        );
    }

    #[test]
    fn a_shard_needs_the_paper_budget() {
        let root = std::env::temp_dir().join(format!("cco-comparison-q-{}", std::process::id()));
        let mut a = tiny(&root, Path::new("unused.json"));
        a.spend = Budget::Quick.spend(TaskId::Catch);
        let e = pipeline::run_shard(&a, (0, 2), &mut std::io::sink()).unwrap_err();
        assert!(e.to_string().contains("paper budget"), "{e}");
    }
}
