//! Strict reading of kinoplan's TOML files with one-line errors.
//!
//! Every error names the file, the key (a dotted path such as
//! `vehicle.speed` or `obstacles[2].radius`) and the problem, on one line:
//! `configs/x.toml: vehicle.speed: must be > 0, got 0`.
//!
//! Architecture invariant: this crate knows no geometry, no aircraft, no arm
//! and no planner. It turns text into typed values or a [`ConfigError`]; the
//! domain crates (`kinoplan-fixedwing`, `kinoplan-ur5`) and the study crate
//! check what the values mean with a [`Checker`].
//!
//! ```
//! use kinoplan_config::{Checker, parse_toml};
//!
//! #[derive(Debug, serde::Deserialize)]
//! #[serde(deny_unknown_fields)]
//! struct Vehicle { speed: f64 }
//!
//! let v: Vehicle = parse_toml("plane.toml", "speed = 15.0").unwrap();
//! assert_eq!(Checker::new("plane.toml").positive("speed", v.speed).unwrap(), 15.0);
//! let e = parse_toml::<Vehicle>("plane.toml", "speed = 15.0\nwings = 2").unwrap_err();
//! assert_eq!(e.to_string(), "plane.toml: wings: unknown field `wings`, expected `speed`");
//! ```

use std::path::Path;

use serde::de::DeserializeOwned;

/// A parsed TOML document (a table of keys).
pub use toml::Table;

/// The largest magnitude any number in a file may have, in the file's own
/// units (m, mm, s, degrees, …). Far beyond any physical scene, and small
/// enough that squares and products of a few of them stay finite, so no
/// derived quantity overflows.
pub const MAX_MAGNITUDE: f64 = 1e9; // the messages say 1e9

/// `v` as a message shows it: plain for ordinary values, in exponent form
/// from 1e9 or below 1e-6 (a 300-digit number is not a one-line message).
pub fn show(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-6..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A configuration error: which file, which key, what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {key}: {problem}")]
pub struct ConfigError {
    /// The file as the user named it.
    pub file: String,
    /// Dotted key path, `line N` for syntax errors, `(file)` for I/O errors.
    pub key: String,
    /// What is wrong, one line.
    pub problem: String,
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The largest input file read, bytes (128 MiB: a scenario of about 1.7
/// million spheres).
pub const MAX_INPUT_BYTES: u64 = 128 << 20;

/// Read an input file as UTF-8 text, naming `path` in the error; `-` reads
/// standard input. Only regular files (or a symbolic link to one) are read,
/// never a device, a FIFO or a directory, and at most [`MAX_INPUT_BYTES`]:
/// neither `/dev/zero` nor a FIFO nobody writes to can make a run read
/// forever.
pub fn read_text(path: &Path) -> Result<String, ConfigError> {
    use std::io::Read;
    let name = path.display().to_string();
    let err = |problem: String| ConfigError {
        file: name.clone(),
        key: "(file)".into(),
        problem,
    };
    let mut bytes = Vec::new();
    if path == Path::new("-") {
        std::io::stdin()
            .lock()
            .take(MAX_INPUT_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| {
                err(format!(
                    "cannot read standard input: {}",
                    one_line(&e.to_string())
                ))
            })?;
    } else {
        let meta = std::fs::metadata(path)
            .map_err(|e| err(format!("cannot read: {}", one_line(&e.to_string()))))?;
        if !meta.is_file() {
            let what = if meta.is_dir() {
                "a directory"
            } else {
                "not a regular file (a device, FIFO or socket)"
            };
            return Err(err(format!("cannot read: {what}")));
        }
        if meta.len() > MAX_INPUT_BYTES {
            return Err(err(format!(
                "is {} bytes, more than the {} MiB an input may have",
                meta.len(),
                MAX_INPUT_BYTES >> 20
            )));
        }
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes))
            .map_err(|e| err(format!("cannot read: {}", one_line(&e.to_string()))))?;
    }
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(err(format!(
            "is more than the {} MiB an input may have",
            MAX_INPUT_BYTES >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        err(format!(
            "is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Read and deserialize a TOML file into `T`.
///
/// Distinguishes a missing or unreadable file, an empty file, a TOML syntax
/// error (with its line), and a schema error (with its key path). Use
/// `#[serde(deny_unknown_fields)]` on `T`'s structs to reject unknown keys.
pub fn load_toml<T: DeserializeOwned>(path: &Path) -> Result<T, ConfigError> {
    let text = read_text(path)?;
    parse_toml(&path.display().to_string(), &text)
}

/// Deserialize TOML `text` (from `file`, for messages) into `T`.
pub fn parse_toml<T: DeserializeOwned>(file: &str, text: &str) -> Result<T, ConfigError> {
    from_table(file, parse_table(file, text)?, "")
}

/// Parse TOML `text` (from `file`, for messages) into a table, without
/// interpreting it: for files whose tables are read by different crates.
pub fn parse_table(file: &str, text: &str) -> Result<Table, ConfigError> {
    let err = |key: String, problem: String| ConfigError {
        file: file.to_string(),
        key,
        problem,
    };
    if text.trim().is_empty() {
        return Err(err("(file)".into(), "file is empty".into()));
    }
    toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let key = line.map_or("(syntax)".to_string(), |l| format!("line {l}"));
        err(key, format!("TOML syntax error: {}", one_line(e.message())))
    })
}

/// A file's text with its `[[key]]` tables taken out: what
/// [`split_array_tables`] returns.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitText {
    /// The rest of the file, every line of a taken table blanked (so line
    /// numbers are the file's).
    pub rest: String,
    /// Each `[[key]]` table: the line of its header (1-based) and its text,
    /// header included.
    pub tables: Vec<(usize, std::ops::Range<usize>)>,
}

/// Take the `[[key]]` tables (e.g. `[[obstacles]]`) out of TOML `text`, to
/// be read one at a time by [`parse_array_table`]: the TOML reader keeps a
/// whole document in a model of about 3 KB per small table, so a scenario of
/// 10⁶ obstacles read as one document needs gigabytes, while read table by
/// table it needs only its typed values. `None` when the text has no such
/// table, or when a multi-line string could hide a header (then the file is
/// read as one document, as before).
pub fn split_array_tables(text: &str, key: &str) -> Option<SplitText> {
    if text.contains("\"\"\"") || text.contains("'''") {
        return None;
    }
    let header = format!("[[{key}]]");
    let uncommented = |line: &str| line.split('#').next().unwrap_or("").trim().to_string();
    let is_header = |line: &str| uncommented(line) == header;
    // A table header: `[name]` or `[[name]]` alone on its line (an element
    // of a multi-line array has a comma or sits inside its array's lines).
    let starts_table = |line: &str| {
        let l = uncommented(line);
        l.starts_with('[') && l.ends_with(']') && !l.contains(',')
    };
    let mut rest = String::with_capacity(text.len() / 8);
    let mut tables = Vec::new();
    let mut current: Option<(usize, usize)> = None;
    let mut offset = 0;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        if starts_table(line) {
            if let Some((l, from)) = current.take() {
                tables.push((l, from..offset));
            }
            if is_header(line) {
                current = Some((i + 1, offset));
            }
        }
        if current.is_some() {
            rest.push('\n');
        } else {
            rest.push_str(line);
        }
        offset += line.len();
    }
    if let Some((l, from)) = current {
        tables.push((l, from..text.len()));
    }
    (!tables.is_empty()).then_some(SplitText { rest, tables })
}

/// Read one `[[key]]` table of a [`split_array_tables`] result into `T`:
/// `text` is the table's text, `line` its header's line in the file and
/// `index` its place among the `[[key]]` tables. Errors name the file's line
/// and the key path `key[index].…`, as reading the whole file would.
pub fn parse_array_table<T: DeserializeOwned>(
    file: &str,
    text: &str,
    line: usize,
    key: &str,
    index: usize,
) -> Result<T, ConfigError> {
    let mut table: Table = toml::from_str(text).map_err(|e| {
        let l = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + line);
        ConfigError {
            file: file.to_string(),
            key: l.map_or("(syntax)".to_string(), |l| format!("line {l}")),
            problem: format!("TOML syntax error: {}", one_line(e.message())),
        }
    })?;
    let prefix = format!("{key}[{index}]");
    match table.remove(key) {
        Some(toml::Value::Array(mut a)) if a.len() == 1 => match a.pop() {
            Some(toml::Value::Table(t)) => from_table(file, t, &prefix),
            _ => unreachable!("a [[key]] header makes a table"),
        },
        _ => Err(ConfigError {
            file: file.to_string(),
            key: prefix,
            problem: "expected one table".into(),
        }),
    }
}

/// Deserialize a table (or the value of one key of a file, `prefix` naming
/// that key, `""` for the whole file) into `T`; errors name the full key path.
pub fn from_table<T: DeserializeOwned>(
    file: &str,
    table: Table,
    prefix: &str,
) -> Result<T, ConfigError> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let path = e.path().to_string();
        let inner = if path == "." || path.is_empty() {
            String::new()
        } else {
            path
        };
        let key = match (prefix.is_empty(), inner.is_empty()) {
            (true, true) => "(top level)".to_string(),
            (true, false) => inner,
            (false, true) => prefix.to_string(),
            (false, false) if inner.starts_with('[') => format!("{prefix}{inner}"),
            (false, false) => format!("{prefix}.{inner}"),
        };
        ConfigError {
            file: file.to_string(),
            key,
            problem: plain_types(&one_line(&e.inner().to_string())),
        }
    })
}

/// serde names Rust's types in its messages ("expected usize"); a user
/// reads what the value must be instead. Used for every file read (TOML here,
/// the JSON documents by their readers).
pub fn plain_types(problem: &str) -> String {
    let mut s = problem.to_string();
    for (rust, plain) in [
        ("expected usize", "expected a non-negative integer"),
        ("expected u64", "expected a non-negative integer"),
        ("expected u32", "expected a non-negative integer"),
        ("expected u16", "expected a non-negative integer"),
        ("expected u8", "expected a non-negative integer"),
        ("expected i64", "expected an integer"),
        ("expected i32", "expected an integer"),
        ("expected f64", "expected a number"),
    ] {
        if let Some(at) = s.find(rust) {
            // Whole words only: "expected u8" must not match "expected u80".
            let end = at + rust.len();
            if !s[end..].starts_with(|c: char| c.is_ascii_alphanumeric()) {
                s.replace_range(at..end, plain);
            }
        }
    }
    s
}

/// Remove the table `key` from `table` and deserialize it into `T` (`None`
/// when the key is absent); errors name `key.…`.
pub fn take_table<T: DeserializeOwned>(
    file: &str,
    table: &mut Table,
    key: &str,
) -> Result<Option<T>, ConfigError> {
    match table.remove(key) {
        None => Ok(None),
        Some(toml::Value::Table(t)) => from_table(file, t, key).map(Some),
        Some(other) => Err(ConfigError {
            file: file.to_string(),
            key: key.to_string(),
            problem: format!("invalid type: {}, expected a table", other.type_str()),
        }),
    }
}

/// Semantic checks on deserialized values, producing [`ConfigError`]s for one file.
#[derive(Debug, Clone, Copy)]
pub struct Checker<'a> {
    /// The file the values came from.
    pub file: &'a str,
}

impl<'a> Checker<'a> {
    /// A checker for values read from `file`.
    pub fn new(file: &'a str) -> Self {
        Self { file }
    }

    /// An error about `key`.
    pub fn error(&self, key: impl Into<String>, problem: impl Into<String>) -> ConfigError {
        ConfigError {
            file: self.file.to_string(),
            key: key.into(),
            problem: problem.into(),
        }
    }

    /// `v` must be a finite number of magnitude at most [`MAX_MAGNITUDE`].
    pub fn finite(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if !v.is_finite() {
            Err(self.error(key, format!("must be a finite number, got {v}")))
        } else if v.abs() > MAX_MAGNITUDE {
            Err(self.error(
                key,
                format!("must be at most 1e9 in magnitude, got {}", show(v)),
            ))
        } else {
            Ok(v)
        }
    }

    /// `v` must be finite and > 0.
    pub fn positive(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        let v = self.finite(key, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.error(key, format!("must be > 0, got {}", show(v))))
        }
    }

    /// `v` must be finite and ≥ 0.
    pub fn non_negative(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        let v = self.finite(key, v)?;
        if v >= 0.0 {
            Ok(v)
        } else {
            Err(self.error(key, format!("must be ≥ 0, got {}", show(v))))
        }
    }

    /// A count `v` must be in `min..=max`.
    pub fn count(&self, key: &str, v: usize, min: usize, max: usize) -> Result<usize, ConfigError> {
        if v < min {
            Err(self.error(key, format!("must be ≥ {min}, got {v}")))
        } else if v > max {
            Err(self.error(key, format!("must be at most {max}, got {v}")))
        } else {
            Ok(v)
        }
    }

    /// Every component finite and of magnitude at most [`MAX_MAGNITUDE`];
    /// errors name the component (`key[i]`).
    pub fn finite_array<const N: usize>(
        &self,
        key: &str,
        v: [f64; N],
    ) -> Result<[f64; N], ConfigError> {
        for (i, c) in v.iter().enumerate() {
            self.finite(&format!("{key}[{i}]"), *c)?;
        }
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        x: f64,
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Doc {
        inner: Inner,
        list: Vec<Inner>,
    }

    #[test]
    fn errors_name_plain_types_not_rust_ones() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct Counts {
            n: usize,
            x: f64,
        }
        let e = parse_toml::<Counts>("f.toml", "n = -1\nx = 1.0\n").unwrap_err();
        assert_eq!(e.key, "n");
        assert!(e.problem.contains("expected a non-negative integer"), "{e}");
        assert!(!e.problem.contains("usize"), "{e}");
        let e = parse_toml::<Counts>("f.toml", "n = 1\nx = \"a\"\n").unwrap_err();
        assert!(e.problem.contains("expected a number"), "{e}");
        assert_eq!(plain_types("expected u80 x"), "expected u80 x");
    }

    #[test]
    fn errors_name_the_key() {
        let e = parse_toml::<Doc>("f.toml", "list = []\n[inner]\nx = 1\ny = 2\n").unwrap_err();
        assert_eq!(e.key, "inner.y");
        assert!(e.problem.contains("unknown field `y`"), "{e}");
        let e = parse_toml::<Doc>("f.toml", "list = [{x = \"a\"}]\n[inner]\nx = 1\n").unwrap_err();
        assert_eq!(e.key, "list[0].x");
        let e = parse_toml::<Doc>("f.toml", "list = []\n").unwrap_err();
        assert!(e.problem.contains("missing field `inner`"), "{e}");
        let e = parse_toml::<Doc>("f.toml", "list = [\n[inner\n").unwrap_err();
        assert!(e.key.starts_with("line "), "{e}");
        assert!(!e.to_string().contains('\n'));
        let e = parse_toml::<Doc>("f.toml", "  \n").unwrap_err();
        assert_eq!(e.problem, "file is empty");
    }

    #[test]
    fn taken_tables_keep_their_key_path() {
        let mut t = parse_table("f.toml", "[inner]\nx = 1\ny = 2\n[other]\nx = 3\n").unwrap();
        let e = take_table::<Inner>("f.toml", &mut t, "inner").unwrap_err();
        assert_eq!(e.key, "inner.y");
        let other: Option<Inner> = take_table("f.toml", &mut t, "other").unwrap();
        assert_eq!(other.unwrap().x, 3.0);
        assert!(t.is_empty());
        assert!(
            take_table::<Inner>("f.toml", &mut t, "absent")
                .unwrap()
                .is_none()
        );
        let mut t = parse_table("f.toml", "inner = 3\n").unwrap();
        let e = take_table::<Inner>("f.toml", &mut t, "inner").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.problem.as_str()),
            ("inner", "invalid type: integer, expected a table")
        );
    }

    #[test]
    fn integers_read_as_floats() {
        let d: Doc = parse_toml("f.toml", "list = [{x = 3}]\n[inner]\nx = 1.5\n").unwrap();
        assert_eq!(d.list[0].x, 3.0);
    }
}
