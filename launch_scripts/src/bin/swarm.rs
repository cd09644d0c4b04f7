use std::process::ExitCode;

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`swarm config | head`), as command-line tools do,
    // instead of panicking inside `println!`.
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; restores the default
    // disposition of SIGPIPE, which the Rust runtime sets to "ignore".
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match launch_scripts::cli::main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // `{:#}` prints the whole context chain on one line, without a backtrace.
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
