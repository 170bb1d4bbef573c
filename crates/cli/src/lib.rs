//! Shared pieces of the `planfw` and `planarm` binaries: output documents,
//! atomic file writing, and the SVG figures. The binaries hold no planning
//! logic; they parse arguments, call the libraries, and map errors to exit
//! codes (0 found, 1 not found, 2 bad input).

pub mod armargs;
pub mod armdoc;
pub mod fwdoc;
pub mod io;
pub mod svg_arm;
pub mod svg_fw;
pub mod text;
