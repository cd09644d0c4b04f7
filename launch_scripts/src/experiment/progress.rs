//! What a run shows while it runs: one progress bar for `swarm adapt` and `swarm launch`,
//! and lines that reach a log file when the bar is not drawn.

/// A progress bar of `len` ticks drawn with `template` (indicatif's syntax; a constant of
/// ours, so a bad one is a bug), hidden with `quiet`: every long command's bar.
pub fn bar(len: u64, quiet: bool, template: &'static str) -> indicatif::ProgressBar {
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(len)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}

/// The progress bar of a run, one tick per PSO iteration (hidden with `quiet`): the same
/// for `swarm adapt` and `swarm launch`, which write the same files.
pub fn iterations_bar(iterations: usize, quiet: bool) -> indicatif::ProgressBar {
    bar(
        iterations as u64,
        quiet,
        "{elapsed_precise} [{bar:30}] {pos}/{len} iterations, ETA {eta}  {msg}",
    )
}

/// `line` above the bar; on stderr when the bar is not drawn (stderr is not a terminal, or
/// `quiet`), so that warnings and per-iteration lines still reach a log file.
pub fn println_above(bar: &indicatif::ProgressBar, line: impl AsRef<str>) {
    if bar.is_hidden() {
        eprintln!("{}", line.as_ref());
    } else {
        bar.println(line);
    }
}
