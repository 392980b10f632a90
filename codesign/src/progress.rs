//! Progress of long work: a bar on stderr for a count of items (hidden when asked to be
//! quiet), the same style everywhere.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar for `total` items of `what` (e.g. "reference MEE queries"); hidden when `quiet`.
pub fn bar(total: u64, what: &str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(&format!("{{bar:30}} {{pos}}/{{len}} {what} eta {{eta}}"))
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
