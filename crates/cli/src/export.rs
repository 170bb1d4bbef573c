//! `planarm export`: a planned arm trajectory in the forms a robot
//! controller or ROS reads.
//!
//! * `urscript`: a URScript program of `movej`, one per motion, each with
//!   `t` = the duration of kinoplan's cubic for that motion (rounded up to
//!   the microsecond) and blend `r = 0`
//!   (the controller's own profile over the same time, stopping at every
//!   configuration as the cubic does), the cut's stop as `sleep`. `movej`
//!   rather than `servoj`: the path is a list of configurations joined by
//!   straight joint motions, which is what `movej` executes; streaming
//!   `servoj` setpoints at 500 Hz would need a real-time connection.
//! * `csv`: `t_s`, the six positions (rad) and the six velocities (rad/s),
//!   sampled from the cubic every `1/rate` s, the last row at the end.
//! * `ros-joint-trajectory`: a `trajectory_msgs/JointTrajectory` as YAML
//!   (`joint_names`, and per point `positions`, `velocities`,
//!   `time_from_start` as `sec`/`nanosec`).
//! * `json`: the document's own `trajectory`.
//!
//! The URScript and YAML positions are written exactly (see `list`), so what
//! a controller receives is what `planarm export` re-checked.

use std::fmt::Write as _;

use anyhow::{Result, bail};

use crate::armdoc::TrajectoryDoc;

/// An export format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// URScript.
    UrScript,
    /// Sampled CSV.
    Csv,
    /// ROS `trajectory_msgs/JointTrajectory` YAML.
    RosJointTrajectory,
    /// JSON.
    Json,
}

impl Format {
    /// Every format, by its name.
    pub const ALL: [(&'static str, Format); 4] = [
        ("urscript", Format::UrScript),
        ("csv", Format::Csv),
        ("ros-joint-trajectory", Format::RosJointTrajectory),
        ("json", Format::Json),
    ];

    /// The format named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, f)| *f)
    }
}

/// `q` as a comma-separated list, each number as the shortest decimal that
/// reads back as the same `f64` (never an exponent, always a decimal point,
/// which URScript and YAML both read as a float): the configurations
/// written are exactly the ones the re-check proved.
fn list(q: &[f64; 6]) -> String {
    q.iter()
        .map(|v| {
            let s = format!("{v}");
            if s.contains('.') { s } else { s + ".0" }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// `x` to 9 decimals, without a sign on what rounds to zero.
fn nine(x: f64) -> String {
    if x.abs() < 5e-10 {
        "0.000000000".into()
    } else {
        format!("{x:.9}")
    }
}

/// The trajectory `t` (described by `what`, for the header comment) in
/// `format`; `rate` is the CSV's sampling rate, Hz.
pub fn render(t: &TrajectoryDoc, what: &str, format: Format, rate: f64) -> Result<String> {
    if t.points.is_empty() {
        bail!("the trajectory has no points");
    }
    let mut out = String::new();
    match format {
        Format::UrScript => {
            let _ = writeln!(out, "# kinoplan: {what}");
            let _ = writeln!(
                out,
                "# One movej per motion, t = the duration of kinoplan's cubic for it (rounded up to \
                 the microsecond), r = 0 (stop at every configuration); sleep = the cut. {:.6} s in all after the first move.",
                t.points.last().map_or(0.0, |p| p.t_s)
            );
            let _ = writeln!(out, "def kinoplan_path():");
            let first = &t.points[0];
            let _ = writeln!(
                out,
                "  movej([{}], a=1.4, v=1.05)  # to the start, at the controller's default speed",
                list(&first.positions)
            );
            for w in t.points.windows(2) {
                let dt = w[1].t_s - w[0].t_s;
                if w[1].positions == w[0].positions {
                    if dt > 0.0 {
                        let _ = writeln!(out, "  sleep({dt:.6})");
                    }
                } else {
                    // Rounded up to the microsecond written, so that no
                    // motion is given less than its time (to within a
                    // picosecond per second, the rounding of the product).
                    let t = (dt * 1e6 * (1.0 - 1e-12)).ceil() / 1e6;
                    let _ = writeln!(
                        out,
                        "  movej([{}], a=1.4, v=1.05, t={t:.6}, r=0)",
                        list(&w[1].positions)
                    );
                }
            }
            let _ = writeln!(out, "end\nkinoplan_path()");
        }
        Format::Csv => {
            if !(rate.is_finite() && rate > 0.0 && rate <= 10_000.0) {
                bail!(
                    "--rate: must be in (0, 10000] Hz, got {}",
                    kinoplan_config::show(rate)
                );
            }
            let names = &t.joint_names;
            let _ = writeln!(
                out,
                "t_s,{},{}",
                names.join(","),
                names
                    .iter()
                    .map(|n| format!("{n}_vel"))
                    .collect::<Vec<_>>()
                    .join(",")
            );
            let timed = t.timed();
            let end = timed.duration();
            let steps = (end * rate).floor() as usize;
            let mut row = |time: f64| {
                let (q, v) = timed.sample(time);
                let _ = writeln!(
                    out,
                    "{time:.6},{},{}",
                    q.iter().map(|x| nine(*x)).collect::<Vec<_>>().join(","),
                    v.iter().map(|x| nine(*x)).collect::<Vec<_>>().join(",")
                );
            };
            for k in 0..=steps {
                row(k as f64 / rate);
            }
            if (steps as f64 / rate) < end {
                row(end);
            }
        }
        Format::RosJointTrajectory => {
            let _ = writeln!(out, "# kinoplan: {what}");
            let _ = writeln!(out, "# trajectory_msgs/JointTrajectory");
            let _ = writeln!(out, "header:\n  frame_id: base_link");
            let _ = writeln!(out, "joint_names: [{}]", t.joint_names.join(", "));
            let _ = writeln!(out, "points:");
            let mut last = f64::NEG_INFINITY;
            for p in &t.points {
                // A stop's arrival and departure are two points; equal
                // times (no dwell) would be one.
                if p.t_s <= last {
                    continue;
                }
                last = p.t_s;
                let sec = p.t_s.floor();
                let nanosec = ((p.t_s - sec) * 1e9).round().min(999_999_999.0);
                let _ = writeln!(out, "  - positions: [{}]", list(&p.positions));
                let _ = writeln!(out, "    velocities: [{}]", list(&p.velocities));
                let _ = writeln!(
                    out,
                    "    time_from_start: {{sec: {}, nanosec: {}}}",
                    sec as i64, nanosec as i64
                );
            }
        }
        Format::Json => {
            out = serde_json::to_string_pretty(t)? + "\n";
        }
    }
    Ok(out)
}
