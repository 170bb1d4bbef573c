//! What the programs say on standard error besides errors: warnings and
//! notices (silenced by `-q/--quiet`), and details (only with
//! `-v/--verbose`). Errors and the reason of a failure are always printed.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU8, Ordering};

/// 0 quiet, 1 normal, 2 verbose.
static LEVEL: AtomicU8 = AtomicU8::new(1);

/// Set the level from the `-q` and `-v` flags (`-q` wins).
pub fn set(quiet: bool, verbose: bool) {
    let level = if quiet {
        0
    } else if verbose {
        2
    } else {
        1
    };
    LEVEL.store(level, Ordering::Relaxed);
}

/// Is `-q` in force? (The programs then also omit their summary.)
pub fn quiet() -> bool {
    LEVEL.load(Ordering::Relaxed) == 0
}

/// Is `-v` in force?
pub fn verbose() -> bool {
    LEVEL.load(Ordering::Relaxed) >= 2
}

/// A warning or notice, `program: message`, unless quiet.
pub fn warn(program: &str, message: &str) {
    if !quiet() {
        eprintln!("{program}: {message}");
    }
}

/// A detail, only when verbose.
pub fn detail(program: &str, message: &str) {
    if verbose() {
        eprintln!("{program}: {message}");
    }
}

/// Should a run expected to take over a second show a progress bar? Only on
/// a terminal, and not when quiet.
pub fn progress_wanted() -> bool {
    !quiet() && std::io::stderr().is_terminal()
}

/// A progress bar of `len` steps on standard error, in the programs' one
/// style (`planarm: [elapsed] bar pos/len message`).
pub fn progress_bar(len: u64) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "planarm: [{elapsed_precise}] {wide_bar} {pos}/{len} {msg}",
        )
        .expect("a valid template"),
    );
    bar
}

/// The `completions SHELL` and `man` subcommands of a program whose
/// command line is `C`: print the script (`Some(shell)`) or the page
/// (`None`) on standard output.
pub fn print_completions_or_man<C: clap::CommandFactory>(
    shell: Option<clap_complete::Shell>,
) -> anyhow::Result<std::process::ExitCode> {
    let mut cmd = C::command();
    let bytes = match shell {
        Some(shell) => completions(&mut cmd, shell),
        None => man_page(cmd)?,
    };
    crate::io::emit_bytes(&bytes)?;
    Ok(std::process::ExitCode::SUCCESS)
}

/// `planfw completions SHELL` / `planarm man`: the shell completion script
/// or the roff manual page of the program `cmd`, as bytes.
pub fn completions(cmd: &mut clap::Command, shell: clap_complete::Shell) -> Vec<u8> {
    let name = cmd.get_name().to_string();
    let mut out = Vec::new();
    clap_complete::generate(shell, cmd, name, &mut out);
    out
}

/// The roff manual page of `cmd` (section 1).
pub fn man_page(cmd: clap::Command) -> anyhow::Result<Vec<u8>> {
    let mut out = Vec::new();
    clap_mangen::Man::new(cmd).render(&mut out)?;
    Ok(out)
}
