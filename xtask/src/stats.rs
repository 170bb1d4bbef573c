//! Output helpers for the studies' tables and CSV files (the statistics
//! themselves are `kinoplan_study::stats`).

/// A number for a Markdown table: `—` when not finite.
pub fn cell(x: f64, decimals: usize) -> String {
    if x.is_finite() {
        format!("{x:.decimals$}")
    } else {
        "—".to_string()
    }
}

/// A number for a CSV cell: shortest round-trip form, empty when not finite.
pub fn csv_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells() {
        assert_eq!(cell(f64::NAN, 2), "—");
        assert_eq!(cell(2.0 / 3.0, 2), "0.67");
        assert_eq!(csv_num(0.5), "0.5");
        assert_eq!(csv_num(f64::INFINITY), "");
    }
}
