//! Progress of long work, the same everywhere: a bar on stderr when stderr is a terminal, plain
//! lines when it is a file or a pipe (a log, a Slurm job's output), nothing when asked to be
//! quiet. Progress never touches a result: it only counts items as they finish.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// A line is written at every tenth of the work, and at least this often while it moves.
const LINE_EVERY: Duration = Duration::from_secs(30);

/// How far some work of `total` items has gone.
pub struct Progress {
    out: Out,
}

enum Out {
    Hidden,
    Bar(ProgressBar),
    Lines(Mutex<Lines>),
}

/// The state of plain-line progress.
struct Lines {
    label: String,
    what: String,
    total: u64,
    pos: u64,
    message: String,
    start: Instant,
    last_line: Instant,
    /// The tenth of the work the last line reported.
    last_tenth: u64,
    /// The count the last line reported.
    last_pos: Option<u64>,
}

impl Lines {
    fn new(label: &str, total: u64, what: &str) -> Self {
        let now = Instant::now();
        Lines {
            label: label.to_owned(),
            what: what.to_owned(),
            total,
            pos: 0,
            message: String::new(),
            start: now,
            last_line: now,
            last_tenth: 0,
            last_pos: None,
        }
    }

    fn tenth(&self) -> u64 {
        (self.pos.min(self.total) * 10)
            .checked_div(self.total)
            .unwrap_or(10)
    }

    fn line(&self) -> String {
        let elapsed = self.start.elapsed().as_secs_f64();
        let pct = (100 * self.pos.min(self.total))
            .checked_div(self.total)
            .unwrap_or(100);
        let mut line = format!(
            "{}: {}/{} {} ({pct} %), {}",
            self.label,
            self.pos,
            self.total,
            self.what,
            duration(elapsed)
        );
        if self.pos > 0 && self.pos < self.total {
            let left = elapsed * (self.total - self.pos) as f64 / self.pos as f64;
            line.push_str(&format!(", eta {}", duration(left)));
        }
        if !self.message.is_empty() {
            line.push_str(", ");
            line.push_str(&self.message);
        }
        line
    }

    /// Writes a line if the work crossed a tenth or the last line is old.
    fn maybe_write(&mut self) {
        let tenth = self.tenth();
        if tenth > self.last_tenth || self.last_line.elapsed() >= LINE_EVERY {
            self.last_tenth = tenth;
            self.write();
        }
    }

    fn write(&mut self) {
        self.last_line = Instant::now();
        self.last_pos = Some(self.pos);
        let _ = writeln!(std::io::stderr(), "{}", self.line());
    }
}

/// `12.3 s`, `4 min 05 s`, `2 h 03 min`.
fn duration(seconds: f64) -> String {
    let s = seconds.max(0.0);
    if s < 60.0 {
        format!("{s:.1} s")
    } else if s < 3600.0 {
        format!("{} min {:02} s", (s / 60.0) as u64, (s % 60.0) as u64)
    } else {
        format!(
            "{} h {:02} min",
            (s / 3600.0) as u64,
            ((s % 3600.0) / 60.0) as u64
        )
    }
}

impl Progress {
    /// Progress of `label` (the command or stage: "evaluate") over `total` items of `what`
    /// ("episodes"); a bar on a terminal, lines otherwise, nothing when `quiet`.
    pub fn new(label: &str, total: u64, what: &str, quiet: bool) -> Self {
        if quiet {
            return Self::hidden();
        }
        if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(total);
            bar.set_style(
                ProgressStyle::with_template(&format!(
                    "{label} {{bar:30}} {{pos}}/{{len}} {what} {{per_sec}} eta {{eta}} {{msg}}"
                ))
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            return Self { out: Out::Bar(bar) };
        }
        Self {
            out: Out::Lines(Mutex::new(Lines::new(label, total, what))),
        }
    }

    /// No progress shown.
    pub fn hidden() -> Self {
        Self { out: Out::Hidden }
    }

    fn lines(&self, f: impl FnOnce(&mut Lines)) {
        if let Out::Lines(lines) = &self.out {
            // A thread that panicked while holding the lock cannot leave the counts invalid.
            let mut l = lines.lock().unwrap_or_else(|e| e.into_inner());
            f(&mut l);
        }
    }

    /// Where work resumed: `pos` items were done before (no line is written for them).
    pub fn resume_at(&self, pos: u64) {
        match &self.out {
            Out::Bar(bar) => bar.set_position(pos),
            _ => self.lines(|l| {
                l.pos = pos;
                l.last_tenth = l.tenth();
            }),
        }
    }

    /// `n` more items are done (callable from many threads).
    pub fn inc(&self, n: u64) {
        match &self.out {
            Out::Bar(bar) => bar.inc(n),
            _ => self.lines(|l| {
                l.pos += n;
                l.maybe_write();
            }),
        }
    }

    /// `pos` items are done in all.
    pub fn set_position(&self, pos: u64) {
        match &self.out {
            Out::Bar(bar) => bar.set_position(pos),
            _ => self.lines(|l| {
                l.pos = pos;
                l.maybe_write();
            }),
        }
    }

    /// What the work has reached beyond the count ("best 0.91"), shown with it.
    pub fn set_message(&self, message: String) {
        match &self.out {
            Out::Bar(bar) => bar.set_message(message),
            _ => self.lines(|l| l.message = message),
        }
    }

    /// The work is over: the bar is cleared, a log gets its last line.
    pub fn finish(&self) {
        match &self.out {
            Out::Bar(bar) => bar.finish_and_clear(),
            // The last count is written once: not again if the last tenth's line gave it.
            _ => self.lines(|l| {
                if l.last_pos != Some(l.pos) {
                    l.write();
                }
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(total: u64) -> Lines {
        Lines::new("evaluate", total, "episodes")
    }

    #[test]
    fn a_line_says_the_count_its_share_and_what_is_left() {
        let mut l = lines(200);
        l.pos = 50;
        l.message = "best 0.91".into();
        let line = l.line();
        assert!(
            line.starts_with("evaluate: 50/200 episodes (25 %), "),
            "{line}"
        );
        assert!(line.contains(", eta "), "{line}");
        assert!(line.ends_with(", best 0.91"), "{line}");
        l.pos = 200;
        assert!(!l.line().contains("eta"), "{}", l.line());
    }

    #[test]
    fn tenths_count_whole_tenths_and_empty_work_is_done() {
        let mut l = lines(30);
        assert_eq!(l.tenth(), 0);
        l.pos = 2;
        assert_eq!(l.tenth(), 0);
        l.pos = 3;
        assert_eq!(l.tenth(), 1);
        l.pos = 31;
        assert_eq!(l.tenth(), 10);
        assert_eq!(lines(0).tenth(), 10);
    }

    #[test]
    fn durations_read_in_the_unit_that_fits() {
        assert_eq!(duration(12.34), "12.3 s");
        assert_eq!(duration(245.0), "4 min 05 s");
        assert_eq!(duration(7380.0), "2 h 03 min");
    }
}
