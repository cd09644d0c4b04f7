//! What a run shows while it runs: one progress bar for `swarm adapt` and `swarm launch`,
//! and lines that reach a log file when the bar is not drawn.

/// The progress bar of a run, one tick per PSO iteration (hidden with `quiet`): the same
/// for `swarm adapt` and `swarm launch`, which write the same files.
pub fn iterations_bar(iterations: usize, quiet: bool) -> indicatif::ProgressBar {
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(iterations as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} iterations, ETA {eta}  {msg}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar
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
