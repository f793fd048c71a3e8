//! Render progress: a progress bar on a terminal, and where stderr is not a terminal (a render
//! farm's log) the lines Open Job Description's runtimes read, `openjd_progress: N` (percent of
//! the whole command, every frame included) and `openjd_status: TEXT`.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;

/// How progress is shown.
enum Sink {
    Bar(ProgressBar),
    /// `openjd_progress` lines; the last percent printed.
    Lines(Mutex<Option<u64>>),
    Hidden,
}

/// Progress over a command's frames, each counted in its own work units.
pub struct Progress {
    sink: Sink,
    frames: u64,
    frame: u64,
    total: u64,
}

impl Progress {
    /// Progress of `frames` frames: hidden when `quiet`, else a bar on a terminal and lines
    /// elsewhere.
    pub fn new(quiet: bool, frames: usize) -> Self {
        let sink = if quiet {
            Sink::Hidden
        } else if std::io::stderr().is_terminal() {
            Sink::Bar(ProgressBar::new(1))
        } else {
            Sink::Lines(Mutex::new(None))
        };
        Self {
            sink,
            frames: frames.max(1) as u64,
            frame: 0,
            total: 1,
        }
    }

    /// Start frame `index` (0-based in the command), of `total` work units.
    pub fn start_frame(&mut self, index: usize, total: u64, status: &str) {
        self.frame = index as u64;
        self.total = total.max(1);
        match &self.sink {
            Sink::Bar(bar) => {
                bar.reset();
                bar.set_length(self.total);
                bar.set_style(
                    ProgressStyle::with_template(
                        "{spinner} [{elapsed_precise}] {wide_bar} {percent}% ({eta} left) {msg}",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
                );
            }
            Sink::Lines(_) => {
                println_err(&format!("openjd_status: {status}"));
                self.set(0);
            }
            Sink::Hidden => {}
        }
    }

    /// `done` of the frame's work units are finished (callable from any thread).
    pub fn set(&self, done: u64) {
        match &self.sink {
            Sink::Bar(bar) => bar.set_position(done),
            Sink::Lines(last) => {
                let done = done.min(self.total);
                let pct = (100 * (self.frame * self.total + done)) / (self.frames * self.total);
                // Print each percent once, in increasing order, whichever thread gets there.
                let mut last = last.lock().unwrap_or_else(|e| e.into_inner());
                if last.is_none_or(|l| pct > l) {
                    *last = Some(pct);
                    println_err(&format!("openjd_progress: {pct}"));
                }
            }
            Sink::Hidden => {}
        }
    }

    /// The bar's message (on a terminal only).
    pub fn message(&self, msg: String) {
        if let Sink::Bar(bar) = &self.sink {
            bar.set_message(msg);
        }
    }

    /// The frame is done: clear the bar, or print a status line.
    pub fn finish_frame(&self, status: &str) {
        match &self.sink {
            Sink::Bar(bar) => bar.finish_and_clear(),
            Sink::Lines(_) => {
                self.set(self.total);
                println_err(&format!("openjd_status: {status}"));
            }
            Sink::Hidden => {}
        }
    }
}

/// One whole line on stderr (locked, so lines of different threads do not interleave).
fn println_err(line: &str) {
    use std::io::Write;
    let mut e = std::io::stderr().lock();
    let _ = writeln!(e, "{line}");
}
