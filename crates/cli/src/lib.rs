//! Shared pieces of the `planfw` and `planarm` programs (and of `xtask`'s
//! reports): output documents, file writing without partial files, the SVG
//! figures, and the rendering of typed failures as text.
//!
//! Architecture invariant: the programs hold no planning logic. They parse
//! arguments, call `kinoplan-study` (which calls the planners), render its
//! data, and map errors to exit codes: 0 found, 1 not found (with the
//! reason), 2 bad input (one line naming the file, the key and the problem).
//!
//! ```
//! use kinoplan_cli::armargs::numbers;
//!
//! assert_eq!(numbers("--joints", "0, -1.5,2", &[3]).unwrap(), vec![0.0, -1.5, 2.0]);
//! assert!(numbers("--joints", "0,1", &[3]).is_err());
//! ```

pub mod armargs;
pub mod armcheck;
pub mod armdoc;
pub mod export;
pub mod fwdoc;
pub mod fwexport;
pub mod io;
pub mod log;
pub mod schemas;
pub mod svg_arm;
pub mod svg_fw;
pub mod text;
pub mod tourdoc;
