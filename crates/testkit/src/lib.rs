//! Test support shared by kinoplan's crates (a dev-dependency only, never
//! published).
//!
//! Architecture invariant: this crate depends on no kinoplan crate, so every
//! crate, the lowest included, can use it from its own tests without a
//! dependency cycle.
//!
//! ```
//! use proptest::prelude::*;
//!
//! // Squares are non-negative; the property is exercised on every case.
//! let exercised = kinoplan_testkit::check_counting(file!(), 16, -1e3f64..1e3, |x| {
//!     prop_assert!(x * x >= 0.0);
//!     Ok(true)
//! });
//! assert_eq!(exercised, 16);
//! ```

use std::cell::Cell;
use std::ops::Deref;
use std::path::{Path, PathBuf};

use proptest::strategy::Strategy;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};

/// The seed of every property test: the same cases on every run and machine.
pub const PROPTEST_SEED: u64 = 0x6b69_6e6f;

/// A property-test configuration with `cases` cases drawn from the fixed
/// [`PROPTEST_SEED`], so that a run is reproducible (regression files still
/// replay their shrunk cases first). Up to `cases` rejected cases are
/// allowed (at least proptest's default, 1 024), so that a property that
/// rejects a fixed share of its inputs keeps passing when it is run with
/// more cases (a seed sweep at four times the cases found one that did not).
pub fn proptest_config(cases: u32) -> Config {
    let defaults = Config::default();
    Config {
        cases,
        rng_seed: RngSeed::Fixed(PROPTEST_SEED),
        max_global_rejects: cases.max(defaults.max_global_rejects),
        ..defaults
    }
}

/// Check a property whose interesting cases are only some of the generated
/// ones, and say how many those were: `test` returns `Ok(true)` for a case
/// where the property was exercised (a path was found, say), `Ok(false)` for
/// one it holds trivially, or an error. Runs `cases` cases of `strategy` from
/// [`PROPTEST_SEED`] (shrinking and reporting failures as `proptest!` does,
/// with `source_file`'s regression file) and panics on a failure; returns the
/// number of exercised cases, which the caller asserts a minimum of, so that
/// the property cannot pass by exercising nothing.
pub fn check_counting<S: Strategy>(
    source_file: &'static str,
    cases: u32,
    strategy: S,
    test: impl Fn(S::Value) -> Result<bool, TestCaseError>,
) -> u32 {
    let exercised = Cell::new(0u32);
    let mut runner = TestRunner::new(Config {
        source_file: Some(source_file),
        ..proptest_config(cases)
    });
    let result = runner.run(&strategy, |v| {
        if test(v)? {
            exercised.set(exercised.get() + 1);
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    exercised.get()
}

/// The repository's `configs/` directory (the shipped configuration files).
pub fn configs_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

/// The path of a shipped configuration file, e.g. `config("ur5e.toml")`.
pub fn config(name: &str) -> PathBuf {
    configs_dir().join(name)
}

/// A scratch directory for a test: `kinoplan-NAME-PID` in the system's
/// temporary directory, created empty, and removed with everything in it
/// when dropped, so that test runs leave nothing behind. A test that fails
/// (panics) keeps its directory for inspection and says where it is. Use
/// it as a [`Path`] (it dereferences to one); keep it alive as long as the
/// files in it are needed.
#[derive(Debug)]
pub struct ScratchDir {
    path: PathBuf,
}

impl ScratchDir {
    /// A fresh, empty directory named after `name` and this process.
    ///
    /// # Panics
    ///
    /// When the directory cannot be created.
    pub fn new(name: &str) -> Self {
        let path = std::env::temp_dir().join(format!("kinoplan-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path)
            .unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
        Self { path }
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Deref for ScratchDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for ScratchDir {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept for inspection: {}", self.path.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scratch_dir_is_fresh_and_gone_when_dropped() {
        let path = {
            let d = ScratchDir::new("testkit-self");
            assert!(d.is_dir());
            assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0, "fresh");
            std::fs::write(d.join("a.txt"), "x").unwrap();
            std::fs::create_dir(d.join("sub")).unwrap();
            std::fs::write(d.join("sub/b.txt"), "y").unwrap();
            // A second one of the same name starts empty again.
            let again = ScratchDir::new("testkit-self");
            assert_eq!(std::fs::read_dir(&again).unwrap().count(), 0);
            std::fs::write(again.join("c.txt"), "z").unwrap();
            again.path().to_path_buf()
        };
        assert!(!path.exists(), "{} left behind", path.display());
    }
}
