//! The offline co-designer of CageCoOpt.
//!
//! Built so far: the command line ([`cli`]) over the shared kernel: the task reference
//! (`codesign tasks`) and the blob reader (`codesign inspect`). Training (PPO), the morphology
//! search (MTBO, BO, GA), the reference MEE planner, export and reports are open issues.

pub mod cli;
