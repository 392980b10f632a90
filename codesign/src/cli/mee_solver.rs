//! The reference MEE solvers' settings on the command line, shared by `mee` and
//! `mee-validate`.

use crate::mee::{GridConfig, SamplingConfig};

/// Which solver a query uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MeeMethod {
    /// The lattice solver (exact on its lattice).
    Grid,
    /// The sampling planner (anytime roadmap).
    Sampling,
    /// `shared::mee`'s closed form only.
    Fast,
    /// All three.
    All,
}

/// The reference solvers' settings shared by the subcommands.
#[derive(Clone, Debug, clap::Args)]
pub struct SolverArgs {
    /// Lattice: cells along the longer side of the search box.
    #[arg(long, default_value_t = GridConfig::default().cells)]
    pub cells: usize,
    /// Lattice: angle steps per symmetry period of the object.
    #[arg(long, default_value_t = GridConfig::default().angles)]
    pub angles: usize,
    /// Sampling planner: free samples.
    #[arg(long, default_value_t = SamplingConfig::default().samples)]
    pub samples: usize,
    /// Sampling planner: seed of the samples.
    #[arg(long, default_value_t = 0)]
    pub planner_seed: u64,
}

impl SolverArgs {
    /// The lattice solver's settings, checked.
    pub fn grid(&self) -> Result<GridConfig, String> {
        if !(4..=4000).contains(&self.cells) || !(1..=360).contains(&self.angles) {
            return Err("--cells must be in 4..=4000 and --angles in 1..=360".into());
        }
        // About 17 bytes per lattice node (clearance, cost, parent, closed).
        if self.cells * self.cells * self.angles > 20_000_000 {
            return Err(format!(
                "--cells {} with --angles {} is over 20 million lattice nodes (about 340 MB); lower one of them",
                self.cells, self.angles
            ));
        }
        Ok(GridConfig {
            cells: self.cells,
            angles: self.angles,
        })
    }
    /// The sampling planner's settings, checked.
    pub fn sampling(&self) -> Result<SamplingConfig, String> {
        if !(10..=1_000_000).contains(&self.samples) {
            return Err("--samples must be in 10..=1000000".into());
        }
        Ok(SamplingConfig {
            samples: self.samples,
            seed: self.planner_seed,
            ..SamplingConfig::default()
        })
    }
}
