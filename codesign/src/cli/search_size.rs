//! The flags that size a design search, as `optimize`, `table` and `pipeline` take them.

use crate::bo::Method;
use crate::bo::rollouts::{episodes_per_query, test_episodes};

/// How long a search runs and how many episodes it spends; unset, each is the authors' (or,
/// for `pipeline`, its budget's).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::Args)]
pub struct SearchSize {
    /// Iterations of a search (GA: generations); default the task's (50, Scoop 30), with
    /// `pipeline` its budget's.
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Episodes per query, one (design, shape) evaluation; default the authors' for the method
    /// (MTBO 20; BO, GA and random 4), with `pipeline --budget quick` half of MTBO's.
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Test episodes of each recommended design, random shapes; default the authors' for the
    /// method (MTBO 25; BO, GA and random 20).
    #[arg(long)]
    pub test_episodes: Option<usize>,
}

impl SearchSize {
    /// Refuses a size of 0, naming the flag.
    pub fn check(&self) -> Result<(), String> {
        for (flag, v) in [
            ("--iterations", self.iterations),
            ("--episodes", self.episodes),
            ("--test-episodes", self.test_episodes),
        ] {
            if v == Some(0) {
                return Err(format!("{flag}: must be at least 1"));
            }
        }
        Ok(())
    }

    /// Episodes per query of `method`: the flag's, else the authors'.
    pub fn query_episodes(&self, method: Method) -> usize {
        self.episodes.unwrap_or_else(|| episodes_per_query(method))
    }

    /// Test episodes of `method`: the flag's, else the authors'.
    pub fn test_episodes(&self, method: Method) -> usize {
        self.test_episodes.unwrap_or_else(|| test_episodes(method))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Probe {
        #[command(flatten)]
        size: SearchSize,
    }

    #[test]
    fn unset_sizes_are_the_authors_and_zero_is_refused() {
        let p = Probe::parse_from(["probe"]);
        assert_eq!(p.size, SearchSize::default());
        assert_eq!(
            p.size.query_episodes(Method::Mtbo),
            episodes_per_query(Method::Mtbo)
        );
        assert_eq!(p.size.test_episodes(Method::Ga), test_episodes(Method::Ga));
        let p = Probe::parse_from(["probe", "--episodes", "3", "--test-episodes", "0"]);
        assert_eq!(p.size.query_episodes(Method::Bo), 3);
        assert_eq!(
            p.size.check().unwrap_err(),
            "--test-episodes: must be at least 1"
        );
    }
}
