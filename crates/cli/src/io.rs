//! Output without partial or damaged files, and standard output that a
//! closed pipe cannot turn into a panic.
//!
//! Contract of every `--output`/`--svg` of the programs:
//! * every output path is checked before any work (its directory exists and
//!   a file can be created there, or it is an existing special file such as
//!   `/dev/null`, or `-` for standard output);
//! * every output is rendered before any is written, and a regular file is
//!   written to a temporary file beside it and renamed over it only when all
//!   have been written, so a failure leaves no new file behind;
//! * a symbolic link is followed (its target is written, the link stays), and
//!   a special file (a device, a FIFO) is written directly, never replaced;
//! * `-` writes to standard output.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// Exit status when standard output is a closed pipe (128 + SIGPIPE, what a
/// shell reports for a program killed by it): the reader has gone, so the
/// program stops quietly.
pub const BROKEN_PIPE_EXIT: i32 = 141;

/// Write `text` to standard output; a closed pipe ends the program quietly
/// with [`BROKEN_PIPE_EXIT`], any other failure is returned.
pub fn emit(text: &str) -> Result<()> {
    emit_bytes(text.as_bytes())
}

/// [`emit`] for bytes.
pub fn emit_bytes(bytes: &[u8]) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            std::process::exit(BROKEN_PIPE_EXIT)
        }
        Err(e) => Err(e).context("cannot write to standard output"),
    }
}

/// `print!` through [`emit`]: `out!("{x}")?`.
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => {
        $crate::io::emit(&format!($($t)*))
    };
}

/// `println!` through [`emit`]: `outln!("{x}")?`.
#[macro_export]
macro_rules! outln {
    () => {
        $crate::io::emit("\n")
    };
    ($($t:tt)*) => {
        $crate::io::emit(&(format!($($t)*) + "\n"))
    };
}

/// Is `p` the standard-output name `-`?
pub fn is_stdout(p: &Path) -> bool {
    p == Path::new("-")
}

/// Where an output path really leads: a symbolic link's target (followed
/// to its end, relative links resolved against the link's directory).
fn resolve(p: &Path) -> PathBuf {
    let mut p = p.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => match std::fs::read_link(&p) {
                Ok(t) if t.is_absolute() => p = t,
                Ok(t) => p = p.parent().unwrap_or(Path::new(".")).join(t),
                Err(_) => return p,
            },
            _ => return p,
        }
    }
    p
}

fn directory_of(p: &Path) -> &Path {
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

fn temporary_beside(p: &Path) -> Result<PathBuf> {
    let name = p
        .file_name()
        .with_context(|| format!("{}: not a file path", p.display()))?;
    Ok(directory_of(p).join(format!(
        ".{}.tmp{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// Fail early, before any work, when output `p` (given as `flag`) could not
/// be written: its directory is missing or not writable, or it is a
/// directory.
pub fn check_writable(p: &Option<PathBuf>, flag: &str) -> Result<()> {
    let Some(given) = p else {
        return Ok(());
    };
    if is_stdout(given) {
        return Ok(());
    }
    let target = resolve(given);
    if let Ok(m) = std::fs::metadata(&target) {
        if m.is_dir() {
            bail!("{flag} {}: is a directory", given.display());
        }
        if !m.is_file() {
            // A device or FIFO: written directly when the time comes.
            return Ok(());
        }
    }
    let dir = directory_of(&target);
    if !dir.is_dir() {
        bail!(
            "{flag} {}: directory {} does not exist",
            given.display(),
            dir.display()
        );
    }
    // Prove a file can be made there (a read-only directory, /proc, …).
    let tmp = temporary_beside(&target)?;
    std::fs::File::create(&tmp)
        .map_err(|e| anyhow::anyhow!("{flag} {}: cannot write there: {e}", given.display()))?;
    let _ = std::fs::remove_file(&tmp);
    Ok(())
}

/// Write every `(path, bytes)` of `outputs` (paths as given: `-` for
/// standard output, links followed, special files written directly), all
/// or none of the regular files: each is written beside its target first
/// and renamed over it only when every write has succeeded.
pub fn write_outputs(outputs: &[(&Path, &[u8])]) -> Result<()> {
    let mut staged: Vec<(PathBuf, PathBuf)> = Vec::new();
    let undo = |staged: &[(PathBuf, PathBuf)]| {
        for (tmp, _) in staged {
            let _ = std::fs::remove_file(tmp);
        }
    };
    for (given, bytes) in outputs {
        if is_stdout(given) {
            continue;
        }
        let target = resolve(given);
        let special = std::fs::metadata(&target).is_ok_and(|m| !m.is_file() && !m.is_dir());
        if special {
            let written = std::fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .and_then(|mut f| f.write_all(bytes).and_then(|_| f.flush()));
            if let Err(e) = written {
                undo(&staged);
                bail!("cannot write {}: {e}", given.display());
            }
            continue;
        }
        let tmp = match temporary_beside(&target) {
            Ok(t) => t,
            Err(e) => {
                undo(&staged);
                return Err(e);
            }
        };
        if let Err(e) = std::fs::write(&tmp, bytes) {
            let _ = std::fs::remove_file(&tmp);
            undo(&staged);
            bail!("cannot write {}: {e}", given.display());
        }
        staged.push((tmp, target));
    }
    for (k, (tmp, target)) in staged.iter().enumerate() {
        if let Err(e) = std::fs::rename(tmp, target) {
            undo(&staged[k..]);
            bail!("cannot write {}: {e}", target.display());
        }
    }
    for (given, bytes) in outputs {
        if is_stdout(given) {
            emit(std::str::from_utf8(bytes).context("output is not text")?)?;
        }
    }
    Ok(())
}

/// Write one output (see [`write_outputs`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_outputs(&[(path, bytes)])
}

/// At most one of the outputs may be standard output (`--json`, or `-` for
/// a file option); `uses` lists `(flag, uses stdout)`.
pub fn one_stdout(uses: &[(&str, bool)]) -> Result<()> {
    let on: Vec<&str> = uses.iter().filter(|u| u.1).map(|u| u.0).collect();
    if on.len() > 1 {
        bail!(
            "{} would all write to standard output: choose one",
            on.join(" and ")
        );
    }
    Ok(())
}

/// Before any work: at most one of `--json`, `--output -` and `--svg -`
/// on standard output, and both output paths writable.
pub fn check_outputs(json: bool, output: &Option<PathBuf>, svg: &Option<PathBuf>) -> Result<()> {
    let stdout = |p: &Option<PathBuf>| p.as_deref().is_some_and(is_stdout);
    one_stdout(&[
        ("--json", json),
        ("--output -", stdout(output)),
        ("--svg -", stdout(svg)),
    ])?;
    check_writable(output, "--output")?;
    check_writable(svg, "--svg")
}

/// Write the document `json` to `output` and the figure `svg` to
/// `svg_path` where asked (all or none), then on standard output the
/// document (`json_flag`) or the human `summary` (not with `-q`), unless a
/// file option (`-`) took standard output.
pub fn emit_outputs(
    json_flag: bool,
    output: &Option<PathBuf>,
    json: &str,
    svg_path: &Option<PathBuf>,
    svg: Option<&str>,
    summary: impl FnOnce() -> String,
) -> Result<()> {
    let mut outputs: Vec<(&Path, &[u8])> = Vec::new();
    if let Some(out) = output {
        outputs.push((out, json.as_bytes()));
    }
    if let (Some(out), Some(svg)) = (svg_path, svg) {
        outputs.push((out, svg.as_bytes()));
    }
    write_outputs(&outputs)?;
    let taken =
        output.as_deref().is_some_and(is_stdout) || svg_path.as_deref().is_some_and(is_stdout);
    if taken {
        Ok(())
    } else if json_flag {
        emit(json)
    } else if crate::log::quiet() {
        Ok(())
    } else {
        emit(&summary())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> kinoplan_testkit::ScratchDir {
        kinoplan_testkit::ScratchDir::new(&format!("io-{tag}"))
    }

    #[test]
    fn a_symlink_is_followed_not_replaced() {
        let d = dir("link");
        let target = d.join("target.json");
        std::fs::write(&target, "old").unwrap();
        let link = d.join("link.json");
        std::os::unix::fs::symlink("target.json", &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
    }

    #[test]
    fn a_device_is_written_not_replaced() {
        write_atomic(Path::new("/dev/null"), b"x").unwrap();
        let m = std::fs::metadata("/dev/null").unwrap();
        assert!(!m.is_file(), "/dev/null is still a device");
        if Path::new("/dev/full").exists() {
            let e = write_atomic(Path::new("/dev/full"), b"x").unwrap_err();
            assert!(e.to_string().contains("/dev/full"), "{e}");
            assert!(!std::fs::metadata("/dev/full").unwrap().is_file());
        }
    }

    #[test]
    fn all_or_none() {
        let d = dir("all");
        let good = d.join("a.json");
        let bad = d.join("missing/b.svg");
        assert!(write_outputs(&[(&good, b"a"), (&bad, b"b")]).is_err());
        assert!(!good.exists(), "nothing written when one output fails");
        assert_eq!(
            std::fs::read_dir(&d).unwrap().count(),
            0,
            "no temporary left"
        );
    }

    #[test]
    fn unwritable_places_are_refused_early() {
        let d = dir("early");
        assert!(check_writable(&Some(d.to_path_buf()), "--output").is_err());
        assert!(check_writable(&Some(d.join("no/such/x.json")), "--output").is_err());
        if Path::new("/proc").is_dir() {
            assert!(check_writable(&Some(PathBuf::from("/proc/x.svg")), "--svg").is_err());
        }
        assert!(check_writable(&Some(PathBuf::from("-")), "--output").is_ok());
        assert!(check_writable(&Some(PathBuf::from("/dev/null")), "--output").is_ok());
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0);
    }
}
