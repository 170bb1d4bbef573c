//! Parsing of `planarm`'s numeric arguments and the default config paths.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

/// Parse `n` comma-separated finite numbers given to `flag`, each at most
/// [`kinoplan_config::MAX_MAGNITUDE`] in magnitude (as in the files: far
/// beyond any pose or angle, and small enough for what is computed from
/// them to stay finite).
pub fn numbers(flag: &str, raw: &str, allowed: &[usize]) -> Result<Vec<f64>> {
    let parts: Vec<&str> = raw.split(',').map(str::trim).collect();
    if !allowed.contains(&parts.len()) {
        let want = allowed
            .iter()
            .map(|n| n.to_string())
            .collect::<Vec<_>>()
            .join(" or ");
        bail!(
            "{flag}: expected {want} comma-separated numbers, got {}",
            parts.len()
        );
    }
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| match p.parse::<f64>() {
            Ok(v) if v.abs() <= kinoplan_config::MAX_MAGNITUDE => Ok(v),
            Ok(v) if v.is_finite() => bail!(
                "{flag}: value {} must be at most 1e9 in magnitude, got {}",
                i + 1,
                kinoplan_config::show(v)
            ),
            Ok(v) => bail!("{flag}: value {} is {v}, not a finite number", i + 1),
            Err(_) => bail!("{flag}: value {} ({p:?}) is not a number", i + 1),
        })
        .collect()
}

/// Where a configuration comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConfigSource {
    /// A file (given, or `configs/NAME` of the working directory).
    File(PathBuf),
    /// The copy of the shipped `configs/NAME` built into the program: no
    /// file was given and the working directory has no `configs/NAME`.
    Builtin {
        /// The file's name.
        name: &'static str,
        /// Its text.
        text: &'static str,
    },
}

/// The shipped configurations built into the programs, so that an installed
/// `planarm` (`cargo install --path crates/cli`) runs anywhere.
const BUILTIN: [(&str, &str); 3] = [
    (
        "orchard.toml",
        include_str!("../../../configs/orchard.toml"),
    ),
    ("ur5e.toml", include_str!("../../../configs/ur5e.toml")),
    ("ur5.toml", include_str!("../../../configs/ur5.toml")),
];

/// A configuration: as given, else `configs/NAME` of the working directory,
/// else the built-in copy of the shipped one (never a path of the machine
/// the program was built on).
pub fn config_path(given: Option<&Path>, default_name: &str) -> ConfigSource {
    if let Some(p) = given {
        return ConfigSource::File(p.to_path_buf());
    }
    let local = Path::new("configs").join(default_name);
    if local.exists() {
        return ConfigSource::File(local);
    }
    match BUILTIN.iter().find(|(n, _)| *n == default_name) {
        Some((name, text)) => ConfigSource::Builtin { name, text },
        None => ConfigSource::File(local),
    }
}

impl ConfigSource {
    /// Read it with `from_file` or `from_text` (file name, text); the
    /// built-in copy is announced on standard error.
    pub fn load<T, E>(
        &self,
        from_file: impl FnOnce(&Path) -> Result<T, E>,
        from_text: impl FnOnce(&str, &str) -> Result<T, E>,
    ) -> Result<T, E> {
        match self {
            ConfigSource::File(p) => {
                crate::log::detail("planarm", &format!("loading {}", p.display()));
                from_file(p)
            }
            ConfigSource::Builtin { name, text } => {
                crate::log::warn(
                    "planarm",
                    &format!(
                        "no configs/{name} here: using the built-in copy of kinoplan's {name}"
                    ),
                );
                from_text(&format!("(built-in) {name}"), text)
            }
        }
    }
}

/// Parse `--branches`: `all` (every branch of `known`, in its order) or
/// comma-separated branch numbers among `known`, no empties, no duplicates.
pub fn branch_list(raw: &str, known: &[u32]) -> Result<Vec<u32>> {
    if raw.trim() == "all" {
        return Ok(known.to_vec());
    }
    let mut out = Vec::new();
    for (i, p) in raw.split(',').map(str::trim).enumerate() {
        if p.is_empty() {
            bail!("--branches: entry {} is empty", i + 1);
        }
        let Ok(id) = p.parse::<u32>() else {
            bail!("--branches: {p:?} is not a branch number");
        };
        if !known.contains(&id) {
            let (lo, hi) = (
                known.iter().min().copied().unwrap_or(0),
                known.iter().max().copied().unwrap_or(0),
            );
            bail!("--branches: branch {id} does not exist (the scene has branches {lo}–{hi})");
        }
        if out.contains(&id) {
            bail!("--branches: branch {id} is listed twice");
        }
        out.push(id);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_rejects() {
        assert_eq!(
            numbers("--j", "1, -2.5,3", &[3]).unwrap(),
            vec![1.0, -2.5, 3.0]
        );
        assert!(
            numbers("--j", "1,2", &[3])
                .unwrap_err()
                .to_string()
                .contains("expected 3")
        );
        assert!(
            numbers("--j", "1,x,3", &[3])
                .unwrap_err()
                .to_string()
                .contains("value 2")
        );
        assert!(
            numbers("--j", "1,nan,3", &[3])
                .unwrap_err()
                .to_string()
                .contains("finite")
        );
        assert!(
            numbers("--j", "1,,3", &[3])
                .unwrap_err()
                .to_string()
                .contains("value 2")
        );
    }
}
