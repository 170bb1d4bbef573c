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
use std::path::PathBuf;

use proptest::strategy::Strategy;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};

/// The seed of every property test: the same cases on every run and machine.
pub const PROPTEST_SEED: u64 = 0x6b69_6e6f;

/// A property-test configuration with `cases` cases drawn from the fixed
/// [`PROPTEST_SEED`], so that a run is reproducible (regression files still
/// replay their shrunk cases first).
pub fn proptest_config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(PROPTEST_SEED),
        ..Config::default()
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
