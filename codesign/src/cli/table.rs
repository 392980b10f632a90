//! `codesign table`: the paper's comparison of MTBO, BO and GA (`codesign::workflow::table`),
//! each with policies trained with and without MEE, over several policy seeds; prints the table
//! and writes `table.json` and `table.md`.

use std::io::Write;
use std::path::PathBuf;

use shared::task::TaskId;

use crate::bo::Method;
use crate::cli::search_size::SearchSize;
use crate::runs::table::{Table, markdown};
use crate::workflow::table::TableSpec;

/// What `table` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct TableArgs {
    /// The task.
    #[arg(long, value_parser = str::parse::<TaskId>)]
    pub task: TaskId,
    /// Checkpoints of policies trained with MEE, one per seed (comma-separated); a run's folder
    /// stands for the policy that stands for the run (as `evaluate --policy`).
    #[arg(long, value_delimiter = ',')]
    pub mee_policies: Vec<PathBuf>,
    /// Checkpoints of policies trained with --no-mee, one per seed (comma-separated), or their
    /// runs' folders.
    #[arg(long, value_delimiter = ',')]
    pub no_mee_policies: Vec<PathBuf>,
    /// Methods to compare.
    #[arg(
        long,
        value_enum,
        ignore_case = true,
        value_delimiter = ',',
        default_value = "mtbo,bo,ga"
    )]
    pub methods: Vec<Method>,
    #[command(flatten)]
    pub size: SearchSize,
    /// Sample the policies' actions from their Gaussians (seeded per episode, as the authors'
    /// rollouts do) instead of taking their means.
    #[arg(long)]
    pub stochastic: bool,
    /// Disturbance sigma (default: each policy's training sigma).
    #[arg(long, allow_negative_numbers = true)]
    pub sigma: Option<f64>,
    /// Seed of the first policy's searches (the k-th policy's use seed + k).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Folder of the searches (one `optimize` folder each, resumed when present).
    #[arg(long)]
    pub out: PathBuf,
    /// The paper's figures, printed beside ours (default: the ones shipped with codesign,
    /// `codesign/data/paper_results.json`; a file of the same form replaces them).
    #[arg(long)]
    pub paper: Option<PathBuf>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Run only searches I, I+N, I+2N, ... of the table (one array task of a cluster each; the
    /// order is by method, then w/ before w/o MEE, then policy) and print their result lines; a
    /// `table` without `--shard` afterwards finds them done and writes the table.
    #[arg(long, value_parser = crate::shard::parse_shard)]
    pub shard: Option<(usize, usize)>,
}

/// Runs (or resumes) every search of the table and prints it; with `--shard`, only the shard's
/// searches (no table).
pub fn run(a: TableArgs, out: &mut impl Write) -> Result<Option<Table>, String> {
    a.size.check()?;
    let shard = a.shard;
    let spec = TableSpec {
        task: a.task,
        mee_policies: a.mee_policies,
        no_mee_policies: a.no_mee_policies,
        methods: a.methods,
        iterations: a.size.iterations,
        episodes: a.size.episodes,
        test_episodes: a.size.test_episodes,
        sampling: crate::eval::Sampling::from_flag(a.stochastic),
        sigma: a.sigma,
        seed: a.seed,
        out: a.out,
        paper: a.paper,
        quiet: a.quiet,
    };
    if let Some(shard) = shard {
        let ran = crate::workflow::table::run_shard(&spec, shard, out)?;
        let _ = writeln!(
            out,
            "shard {}/{}: {ran} searches done; `codesign table` with the same arguments and no --shard writes the table once every shard is done",
            shard.0, shard.1
        );
        return Ok(None);
    }
    let table = crate::workflow::table::run(&spec, out)?;
    let _ = write!(out, "{}", markdown(&table));
    Ok(Some(table))
}
