//! Parsing of `planarm`'s numeric arguments and the default config paths.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

/// Parse `n` comma-separated finite numbers given to `flag`.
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
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => bail!("{flag}: value {} is {v}, not a finite number", i + 1),
            Err(_) => bail!("{flag}: value {} ({p:?}) is not a number", i + 1),
        })
        .collect()
}

/// A config path: as given, or the default name under `configs/` of the
/// working directory, falling back to the repository's `configs/` (so that
/// `cargo run` works from anywhere in the checkout).
pub fn config_path(given: Option<&Path>, default_name: &str) -> PathBuf {
    if let Some(p) = given {
        return p.to_path_buf();
    }
    let local = Path::new("configs").join(default_name);
    if local.exists() {
        return local;
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs")
        .join(default_name);
    if repo.exists() { repo } else { local }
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
