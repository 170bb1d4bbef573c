//! A strictly convex quadratic program solver (dense G, sparse constraint
//! normals): Goldfarb and Idnani's dual active-set method (D. Goldfarb,
//! A. Idnani, "A numerically stable dual method for solving strictly convex
//! quadratic programs", Mathematical Programming 27, 1983), written from the
//! paper for the small programs of the arm's SQP optimiser (tens of
//! variables, a few hundred constraints of a few nonzeros each).
//!
//! The program is
//!
//! ```text
//! minimise  ½ xᵀ G x + aᵀ x   subject to  cᵢᵀ x ≥ bᵢ,  i = 1..m,
//! ```
//!
//! with G symmetric positive definite. The method starts from the
//! unconstrained minimum −G⁻¹a and adds the most violated constraint at a
//! time, dropping active ones whose multiplier would turn negative, so every
//! iterate is optimal for the constraints it holds (dual feasible) and the
//! first primal-feasible one is the solution. The active set is kept through
//! J = L⁻ᵀQ (G = LLᵀ) and an upper triangular R with J₁ᵀN = R, J₂ᵀN = 0 for
//! the active normals N, updated by Givens rotations.

use std::fmt;

/// Why [`solve`] found no solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpError {
    /// G is not (numerically) positive definite.
    NotPositiveDefinite,
    /// The constraints admit no point.
    Infeasible,
    /// The active-set iterations did not settle within their bound (a
    /// degenerate program cycling on round-off).
    NoConvergence,
    /// The caller's stop condition held before the iterations settled
    /// ([`solve_until`]).
    Stopped,
}

impl fmt::Display for QpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NotPositiveDefinite => "the quadratic term is not positive definite",
            Self::Infeasible => "the constraints are inconsistent",
            Self::NoConvergence => "the active set did not settle",
            Self::Stopped => "stopped before the active set settled",
        })
    }
}

impl std::error::Error for QpError {}

/// The solution of a quadratic program.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// The minimiser.
    pub x: Vec<f64>,
    /// The multiplier of every constraint, in the order given (zero for the
    /// inactive ones): G x + a = Σ λᵢ cᵢ, λ ≥ 0.
    pub multipliers: Vec<f64>,
}

/// A linear inequality cᵀx ≥ b, its normal c stored sparse: the SQP's rows
/// touch one or two waypoints of many (a cut has 13 nonzeros of ~50, a
/// bound one), so the solver's scans and products cost what the nonzeros
/// cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Inequality {
    /// The normal's entries that may be nonzero, as (variable index,
    /// coefficient), indices strictly ascending and below the number of
    /// variables; the others are zero.
    pub terms: Vec<(usize, f64)>,
    /// The bound b.
    pub bound: f64,
}

impl Inequality {
    /// The inequality `normal`ᵀx ≥ `bound` from a dense normal (its zero
    /// entries dropped).
    pub fn dense(normal: &[f64], bound: f64) -> Self {
        Self {
            terms: normal
                .iter()
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(i, &v)| (i, v))
                .collect(),
            bound,
        }
    }

    /// cᵀv. The nonzeros are summed in index order, so the value equals the
    /// dense product's (its zero terms add nothing).
    pub fn dot(&self, v: &[f64]) -> f64 {
        self.terms.iter().map(|&(i, c)| c * v[i]).sum()
    }
}

/// Solve the program of the module documentation: `g` is G row-major
/// (n × n), `a` the linear term (n), `constraints` the inequalities.
pub fn solve(g: &[f64], a: &[f64], constraints: &[Inequality]) -> Result<QpSolution, QpError> {
    solve_until(g, a, constraints, &|| false)
}

/// [`solve`], asking `stop` before each constraint it adds (each such
/// iteration scans every constraint, O(m·nonzeros + n²)) and every
/// [`STOP_EVERY`] rows of the two factorisations that come first (O(n³) in
/// all); it ends with [`QpError::Stopped`] when `stop` says so: how a
/// planner's time limit reaches inside a large program.
pub fn solve_until(
    g: &[f64],
    a: &[f64],
    constraints: &[Inequality],
    stop: &dyn Fn() -> bool,
) -> Result<QpSolution, QpError> {
    let n = a.len();
    assert_eq!(g.len(), n * n, "G is n × n");
    let m = constraints.len();
    assert!(
        constraints
            .iter()
            .all(|c| c.terms.windows(2).all(|w| w[0].0 < w[1].0)
                && c.terms.last().is_none_or(|t| t.0 < n)),
        "terms ascending, below n"
    );
    // G = L Lᵀ; J = L⁻ᵀ (upper triangular), so that G⁻¹ = J Jᵀ.
    let l = match cholesky(g, n, stop) {
        Factor::Done(l) => l,
        Factor::NotPositiveDefinite => return Err(QpError::NotPositiveDefinite),
        Factor::Stopped => return Err(QpError::Stopped),
    };
    // Lᵀ row-major (row i is L's column i), so the substitution reads rows.
    let mut lt = vec![0.0; n * n];
    for r in 0..n {
        for i in 0..=r {
            lt[i * n + r] = l[r * n + i];
        }
    }
    let mut j = vec![0.0; n * n]; // column-major: column k at j[k*n..(k+1)*n]
    for k in 0..n {
        if k % STOP_EVERY == STOP_EVERY - 1 && stop() {
            return Err(QpError::Stopped);
        }
        // Solve Lᵀ y = e_k (back substitution): column k of L⁻ᵀ, upper
        // triangular, so its entries below row k are zero and the
        // substitution starts at row k (the zero products it skips would
        // leave every sum unchanged: a sum that starts at +0 or 1 is never −0).
        let col = &mut j[k * n..(k + 1) * n];
        for i in (0..=k).rev() {
            let mut s = if i == k { 1.0 } else { 0.0 };
            for (lv, cv) in lt[i * n + i + 1..i * n + k + 1].iter().zip(&col[i + 1..=k]) {
                s -= lv * cv;
            }
            col[i] = s / lt[i * n + i];
        }
    }
    // x = −G⁻¹ a = −J (Jᵀ a).
    let mut x = vec![0.0; n];
    {
        let jta: Vec<f64> = (0..n).map(|k| dot(&j[k * n..(k + 1) * n], a)).collect();
        for (k, &v) in jta.iter().enumerate() {
            axpy(&mut x, -v, &j[k * n..(k + 1) * n]);
        }
    }
    let scale: Vec<f64> = constraints
        .iter()
        .map(|c| {
            c.terms
                .iter()
                .map(|t| t.1 * t.1)
                .sum::<f64>()
                .sqrt()
                .max(f64::MIN_POSITIVE)
        })
        .collect();
    let tol = 1e-12;
    // Active set: constraint indices, multipliers, and R (column-major,
    // column k holds its k+1 leading entries at r[k*n..]).
    let mut active: Vec<usize> = Vec::with_capacity(n);
    let mut is_active = vec![false; m];
    let mut u: Vec<f64> = Vec::with_capacity(n);
    let mut r = vec![0.0; n * n];
    let mut d = vec![0.0; n];
    let mut z = vec![0.0; n];
    let mut rv = vec![0.0; n];
    let max_steps = 10 * (m + n) + 100;
    let mut steps = 0;
    loop {
        if stop() {
            return Err(QpError::Stopped);
        }
        // Step 1: the most violated constraint (relative to its normal).
        let mut p = None;
        let mut worst = -tol;
        for (i, c) in constraints.iter().enumerate() {
            if is_active[i] {
                continue;
            }
            // Satisfied constraints (most of them) skip the division.
            let v = c.dot(&x) - c.bound;
            if v >= 0.0 {
                continue;
            }
            let s = v / scale[i];
            if s < worst {
                worst = s;
                p = Some(i);
            }
        }
        let Some(p) = p else {
            let mut multipliers = vec![0.0; m];
            for (k, &i) in active.iter().enumerate() {
                multipliers[i] = u[k];
            }
            return Ok(QpSolution { x, multipliers });
        };
        let np = &constraints[p];
        let mut up = 0.0; // the multiplier of p while it is being added
        // Step 2: move towards satisfying p, dropping constraints as needed.
        loop {
            steps += 1;
            if steps > max_steps {
                return Err(QpError::NoConvergence);
            }
            let q = active.len();
            for k in 0..n {
                d[k] = np.dot(&j[k * n..(k + 1) * n]);
            }
            // z = J₂ d₂ (the primal direction), r = R⁻¹ d₁ (the dual one).
            z.iter_mut().for_each(|v| *v = 0.0);
            for k in q..n {
                axpy(&mut z, d[k], &j[k * n..(k + 1) * n]);
            }
            for i in (0..q).rev() {
                let mut s = d[i];
                for k in i + 1..q {
                    s -= r[k * n + i] * rv[k];
                }
                rv[i] = s / r[i * n + i];
            }
            // Partial step: the first active multiplier to reach zero.
            let mut t1 = f64::INFINITY;
            let mut drop = None;
            for k in 0..q {
                if rv[k] > 0.0 {
                    let t = u[k] / rv[k];
                    if t < t1 {
                        t1 = t;
                        drop = Some(k);
                    }
                }
            }
            // Full step: p becomes satisfied.
            let zn = np.dot(&z);
            let s = np.dot(&x) - np.bound;
            let t2 = if norm(&z) <= 1e-14 * scale[p] || zn <= 0.0 {
                f64::INFINITY
            } else {
                -s / zn
            };
            let t = t1.min(t2);
            if t.is_infinite() {
                return Err(QpError::Infeasible);
            }
            for k in 0..q {
                u[k] -= t * rv[k];
            }
            up += t;
            if t2.is_finite() {
                axpy(&mut x, t, &z);
            }
            if t2 <= t1 {
                // Add p: rotate d's tail into d[q], applying the rotations to
                // J's columns; R gains the column d[0..=q].
                for k in (q + 1..n).rev() {
                    if d[k] == 0.0 {
                        continue;
                    }
                    let h = d[k - 1].hypot(d[k]);
                    let (c, sn) = (d[k - 1] / h, d[k] / h);
                    d[k - 1] = h;
                    d[k] = 0.0;
                    rotate_columns(&mut j, n, k - 1, k, c, sn);
                }
                if d[q].abs() <= 1e-14 * scale[p] {
                    // p is (numerically) dependent on the active normals.
                    return Err(QpError::Infeasible);
                }
                r[q * n..q * n + q + 1].copy_from_slice(&d[..=q]);
                active.push(p);
                is_active[p] = true;
                u.push(up);
                break;
            }
            // Drop the active constraint whose multiplier reached zero, and
            // restore R's triangle (rows k, k+1 rotated, with J's columns).
            let l = drop.expect("a partial step drops a constraint");
            is_active[active[l]] = false;
            active.remove(l);
            u.remove(l);
            for k in l..q - 1 {
                let src = (k + 1) * n;
                r.copy_within(src..src + k + 2, k * n);
            }
            for k in l..q - 1 {
                let a0 = r[k * n + k];
                let b0 = r[k * n + k + 1];
                if b0 == 0.0 {
                    continue;
                }
                let h = a0.hypot(b0);
                let (c, sn) = (a0 / h, b0 / h);
                for col in k..q - 1 {
                    let (ra, rb) = (r[col * n + k], r[col * n + k + 1]);
                    r[col * n + k] = c * ra + sn * rb;
                    r[col * n + k + 1] = -sn * ra + c * rb;
                }
                rotate_columns(&mut j, n, k, k + 1, c, sn);
            }
        }
    }
}

/// Columns i, k of the column-major n × n matrix `j` become
/// (c·Jᵢ + s·Jₖ, −s·Jᵢ + c·Jₖ).
fn rotate_columns(j: &mut [f64], n: usize, i: usize, k: usize, c: f64, s: f64) {
    debug_assert!(i < k);
    // Two disjoint column slices, so the loop has no bounds checks and
    // vectorises; the same operations per entry.
    let (head, tail) = j.split_at_mut(k * n);
    let (ci, ck) = (&mut head[i * n..(i + 1) * n], &mut tail[..n]);
    for (a, b) in ci.iter_mut().zip(ck.iter_mut()) {
        let (x, y) = (*a, *b);
        *a = c * x + s * y;
        *b = -s * x + c * y;
    }
}

/// The rows of a factorisation [`solve_until`] computes between two
/// questions to its `stop` (at most ~32·n² multiplications: ~10 ms at the
/// optimiser's largest programs, n = 601).
pub const STOP_EVERY: usize = 64;

/// What [`cholesky`] came to.
enum Factor {
    /// The lower triangular factor, row-major.
    Done(Vec<f64>),
    /// `g` is not positive definite.
    NotPositiveDefinite,
    /// `stop` said so.
    Stopped,
}

/// The lower triangular Cholesky factor of the row-major n × n `g`, asking
/// `stop` every [`STOP_EVERY`] rows.
fn cholesky(g: &[f64], n: usize, stop: &dyn Fn() -> bool) -> Factor {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        if i % STOP_EVERY == STOP_EVERY - 1 && stop() {
            return Factor::Stopped;
        }
        for k in 0..=i {
            let mut s = g[i * n + k];
            let (ri, rk) = (&l[i * n..i * n + k], &l[k * n..k * n + k]);
            for (a, b) in ri.iter().zip(rk) {
                s -= a * b;
            }
            if i == k {
                if s.is_nan() || s <= 0.0 || s.is_infinite() {
                    return Factor::NotPositiveDefinite;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + k] = s / l[k * n + k];
            }
        }
    }
    Factor::Done(l)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ineq(normal: &[f64], bound: f64) -> Inequality {
        Inequality::dense(normal, bound)
    }

    #[test]
    fn solves_a_small_program_by_hand() {
        // min ½(x² + y²) + x  s.t.  x + 2y ≥ 1: x = -0.6, y = 0.8, λ = 0.4.
        let s = solve(
            &[1.0, 0.0, 0.0, 1.0],
            &[1.0, 0.0],
            &[ineq(&[1.0, 2.0], 1.0)],
        )
        .unwrap();
        assert!((s.x[0] + 0.6).abs() < 1e-12 && (s.x[1] - 0.8).abs() < 1e-12);
        assert!((s.multipliers[0] - 0.4).abs() < 1e-12);
    }

    /// The stop condition is asked before each constraint is added: the
    /// program of the test above (one constraint to add) stops when the
    /// condition holds at the second question, and solves as [`solve`] when
    /// it never does.
    #[test]
    fn solve_until_stops_when_asked() {
        let (g, a, c) = ([1.0, 0.0, 0.0, 1.0], [1.0, 0.0], [ineq(&[1.0, 2.0], 1.0)]);
        let asked = std::cell::Cell::new(0);
        let second = || {
            asked.set(asked.get() + 1);
            asked.get() >= 2
        };
        assert_eq!(solve_until(&g, &a, &c, &second), Err(QpError::Stopped));
        assert_eq!(asked.get(), 2);
        assert_eq!(solve_until(&g, &a, &c, &|| false), solve(&g, &a, &c));
    }

    /// A large program asks during its factorisations too, every
    /// [`STOP_EVERY`] rows of each (the Cholesky factor and J), before the
    /// first constraint; and stops there when told to.
    #[test]
    fn solve_until_asks_inside_the_factorisations() {
        let n = 200;
        let mut g = vec![0.0; n * n];
        for i in 0..n {
            g[i * n + i] = 1.0;
        }
        let a = vec![0.0; n];
        let asked = std::cell::Cell::new(0);
        let never = || {
            asked.set(asked.get() + 1);
            false
        };
        assert!(solve_until(&g, &a, &[], &never).is_ok());
        // Rows 63, 127 and 191 of each factorisation, then the one question
        // before the (empty) search for a violated constraint.
        assert_eq!(asked.get(), 2 * (n / STOP_EVERY) + 1);
        asked.set(0);
        let first = || {
            asked.set(asked.get() + 1);
            true
        };
        assert_eq!(solve_until(&g, &a, &[], &first), Err(QpError::Stopped));
        assert_eq!(asked.get(), 1);
    }

    #[test]
    fn reports_inconsistent_constraints() {
        let c = [ineq(&[1.0, 0.0], 1.0), ineq(&[-1.0, 0.0], 0.0)];
        assert_eq!(
            solve(&[1.0, 0.0, 0.0, 1.0], &[0.0, 0.0], &c),
            Err(QpError::Infeasible)
        );
        assert_eq!(
            solve(&[1.0, 2.0, 2.0, 1.0], &[0.0, 0.0], &[]),
            Err(QpError::NotPositiveDefinite)
        );
    }

    /// A random program: G = MᵀM + I, constraints through a known feasible
    /// point so the program is feasible.
    fn program() -> impl Strategy<Value = (usize, Vec<f64>, Vec<f64>, Vec<Inequality>)> {
        (1usize..9, 0usize..25).prop_flat_map(|(n, m)| {
            (
                proptest::collection::vec(-2.0..2.0f64, n * n),
                proptest::collection::vec(-3.0..3.0f64, n),
                proptest::collection::vec(-3.0..3.0f64, n),
                proptest::collection::vec(
                    // Sparse normals, as the SQP's rows are: a third of the
                    // entries zero.
                    (
                        proptest::collection::vec(
                            prop_oneof![1 => Just(0.0), 2 => -1.0..1.0f64],
                            n,
                        ),
                        0.0..2.0f64,
                    ),
                    m,
                ),
            )
                .prop_map(move |(mm, a, x0, cs)| {
                    let mut g = vec![0.0; n * n];
                    for i in 0..n {
                        for k in 0..n {
                            g[i * n + k] =
                                (0..n).map(|p| mm[p * n + i] * mm[p * n + k]).sum::<f64>()
                                    + if i == k { 1.0 } else { 0.0 };
                        }
                    }
                    let cons = cs
                        .into_iter()
                        .map(|(c, slack)| {
                            let b = dot(&c, &x0) - slack;
                            Inequality::dense(&c, b)
                        })
                        .collect();
                    (n, g, a, cons)
                })
        })
    }

    proptest! {
        #![proptest_config(kinoplan_testkit::proptest_config(400))]

        /// The solution satisfies the KKT conditions, which for a strictly
        /// convex program characterise the unique minimiser: primal and dual
        /// feasibility, stationarity and complementary slackness.
        #[test]
        fn solutions_satisfy_the_kkt_conditions((n, g, a, cons) in program()) {
            let s = solve(&g, &a, &cons).unwrap();
            for (c, &l) in cons.iter().zip(&s.multipliers) {
                let slack = c.dot(&s.x) - c.bound;
                prop_assert!(slack >= -1e-8, "violated by {slack}");
                prop_assert!(l >= -1e-10, "negative multiplier {l}");
                prop_assert!((l * slack).abs() <= 1e-7, "complementarity {l} × {slack}");
            }
            for i in 0..n {
                let grad = (0..n).map(|k| g[i * n + k] * s.x[k]).sum::<f64>() + a[i];
                let pull: f64 = cons
                    .iter()
                    .zip(&s.multipliers)
                    .map(|(c, l)| l * c.terms.iter().find(|t| t.0 == i).map_or(0.0, |t| t.1))
                    .sum();
                prop_assert!((grad - pull).abs() <= 1e-7 * (1.0 + grad.abs()), "stationarity {grad} vs {pull}");
            }
        }
    }
}
