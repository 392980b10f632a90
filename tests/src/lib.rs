//! Hardware-in-the-loop tests: runtime against firmware-sim (issue: export and runtime). Not built yet.
