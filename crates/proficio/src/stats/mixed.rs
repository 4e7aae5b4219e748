//! The linear mixed-effects model with one random intercept per group, fitted
//! by restricted maximum likelihood (REML), and its F tests with
//! Satterthwaite's denominator degrees of freedom: what lme4's
//! `lmer(y ~ x + (1 | group))` and lmerTest's `anova` give.
//!
//! # The model and its REML fit
//!
//! `y = X beta + Z b + e` with `b ~ N(0, sigma_b^2 I_g)` one intercept per
//! group and `e ~ N(0, sigma^2 I_n)`. With the ratio `theta = sigma_b / sigma`
//! (lme4's parameter) and `lambda = theta^2`, the covariance of `y` is `sigma^2
//! H` with `H = I + lambda Z Z'`, block diagonal: for a group of `n_j`
//! observations `H_j = I + lambda 1 1'`, `H_j^-1 = I - w_j 1 1'` with `w_j =
//! lambda / (1 + lambda n_j)`, and `|H_j| = 1 + lambda n_j`. So every quantity
//! below is a sum over groups of the group's size `n_j`, its column sums `s_j
//! = X_j' 1` and its sum of `y`, besides `X'X` and `X'y`:
//!
//! - `M(lambda) = X' H^-1 X = X'X - sum_j w_j s_j s_j'`,
//! - `beta(lambda) = M^-1 X' H^-1 y`, the generalized least squares estimate,
//! - `r^2(lambda) = (y - X beta)' H^-1 (y - X beta) = |e|^2 - sum_j w_j E_j^2`
//!   with `e = y - X beta` and `E_j` its sum over group `j`.
//!
//! The REML deviance (minus twice the restricted log-likelihood) in `(theta,
//! sigma)` is
//!
//! `D(theta, sigma) = sum_j ln(1 + lambda n_j) + ln |M| + (n - p) ln(2 pi sigma^2) + r^2 / sigma^2`,
//!
//! minimised over `sigma` at `sigma^2 = r^2 / (n - p)`, which leaves the
//! profiled deviance `d(theta) = sum_j ln(1 + lambda n_j) + ln |M| + (n - p)
//! (1 + ln(2 pi r^2 / (n - p)))`, lme4's "REML criterion" (Bates, Maechler,
//! Bolker and Walker 2015, section 3.4). It is one-dimensional and even in
//! `theta`: a grid over `theta` in {0} and 10^-4 to 10^4 brackets the best
//! point, and Brent's minimiser refines it within the bracket, down to the
//! boundary `theta = 0` where `sigma_b` is exactly 0. The fixed effects'
//! covariance is `sigma^2 M^-1`; the group effects are the BLUPs `b_j = w_j
//! E_j`, and the residuals are conditional on them, as lme4's `residuals()`.
//!
//! # Satterthwaite's degrees of freedom
//!
//! As lmerTest does it (Kuznetsova, Brockhoff and Christensen 2017, sections
//! 3.2 and 3.3), for a contrast `l` with variance `v = l' C l`, `C = sigma^2
//! M^-1`, the degrees of freedom are `nu = 2 v^2 / (g' A g)`, with `g` the
//! gradient of `v` in the variance parameters `(theta, sigma)` and `A = 2
//! H_D^-1` their asymptotic covariance, `H_D` the Hessian of the REML deviance
//! `D` at the fit. lmerTest takes both by numerical differentiation; here they
//! are in closed form. With primes for derivatives in `lambda`, `w_j' = 1 / (1
//! + lambda n_j)^2` and `w_j'' = -2 n_j / (1 + lambda n_j)^3`:
//!
//! - `M' = -sum_j w_j' s_j s_j'` and `M'' = -sum_j w_j'' s_j s_j'`;
//! - `(r^2)' = -sum_j w_j' E_j^2` (beta is optimal, so only `H^-1` moves), and
//!   `(r^2)'' = -sum_j w_j'' E_j^2 - 2 u' M^-1 u` with `u = -sum_j w_j' s_j E_j`
//!   (the envelope theorem once more, with beta's own response);
//! - for `G(lambda) = sum_j ln(1 + lambda n_j) + ln |M| + r^2 / sigma^2`,
//!   `G' = sum_j n_j / (1 + lambda n_j) + tr(M^-1 M') + (r^2)' / sigma^2` and
//!   `G'' = -sum_j n_j^2 / (1 + lambda n_j)^2 + tr(M^-1 M'') - tr(M^-1 M' M^-1 M') + (r^2)'' / sigma^2`;
//! - with `lambda = theta^2`: `D_theta,theta = 2 G' + 4 lambda G''`,
//!   `D_theta,sigma = -4 theta (r^2)' / sigma^3` and
//!   `D_sigma,sigma = -2 (n - p) / sigma^2 + 6 r^2 / sigma^4`;
//! - `dC / dsigma = 2 sigma M^-1` and `dC / dtheta = -2 theta sigma^2 M^-1 M' M^-1`.
//!
//! At the boundary `theta = 0` the Hessian is still that of `D` in `theta`
//! (which is even there), as lmerTest's central differences see it, and `dC /
//! dtheta` vanishes, so the degrees of freedom are `n - p`. The tests check
//! the Hessian against finite differences of `D`.
//!
//! A test of several coefficients at once, `H0: L beta = 0` with `q` rows, is
//! lmerTest's `contestMD`: with `L C L' = P diag(d) P'`, `F = sum_m (P_m' L
//! beta)^2 / d_m / q` over the eigenvalues above `sqrt(eps) d_1`, one
//! Satterthwaite `nu_m` per eigen-direction `P_m' L`, and the denominator
//! degrees of freedom `2 E / (E - q)` with `E = sum_m nu_m / (nu_m - 2)`; as in
//! lmerTest's `get_Fstat_ddf`, a single direction gives its `nu`, directions
//! within 1e-8 of each other their mean, and any `nu_m <= 2` gives 2.
//!
//! # References
//!
//! - D. Bates, M. Maechler, B. Bolker and S. Walker (2015), "Fitting linear
//!   mixed-effects models using lme4", *Journal of Statistical Software* 67(1).
//! - A. Kuznetsova, P. B. Brockhoff and R. H. B. Christensen (2017), "lmerTest
//!   package: tests in linear mixed effects models", *Journal of Statistical
//!   Software* 82(13).
//! - F. E. Satterthwaite (1946), "An approximate distribution of estimates of
//!   variance components", *Biometrics Bulletin* 2, 110-114.
//! - A. H.-T. Fai and P. L. Cornelius (1996), "Approximate F-tests of multiple
//!   degree of freedom hypotheses in generalized least squares analyses of
//!   unbalanced split-plot experiments", *Journal of Statistical Computation and
//!   Simulation* 54, 363-378 (the combination of the directions' `nu`).
//! - R. P. Brent (1973), *Algorithms for Minimization without Derivatives*,
//!   chapter 5 (the minimiser).

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::Serialize;

use super::{StatsError, check_finite, f_sf};

const MODEL: &str = "the random-intercept model";

/// A random-intercept model fitted by REML ([`random_intercept_reml`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MixedFit {
    /// The fixed effects, one per column of the design matrix.
    pub beta: Vec<f64>,
    /// Their standard errors.
    pub se: Vec<f64>,
    /// Their covariance (`p x p`).
    pub cov_beta: Vec<Vec<f64>>,
    /// The standard deviation of the group intercepts (0 at the boundary).
    pub group_sd: f64,
    /// The residual standard deviation.
    pub residual_sd: f64,
    /// `y - X beta - b_group`: conditional on the group effects, as lme4's `residuals()`.
    pub residuals: Vec<f64>,
    /// The group effects' best linear unbiased predictions, one per group.
    pub group_effects: Vec<f64>,
    /// Minus twice the restricted log-likelihood at the fit: lme4's "REML
    /// criterion at convergence".
    pub reml_criterion: f64,
    /// Number of groups.
    pub groups: usize,
    /// Number of observations.
    pub observations: usize,
    /// The asymptotic covariance of the variance parameters `(theta, sigma)`,
    /// `theta = group_sd / residual_sd`: twice the inverse Hessian of the REML
    /// deviance (NaN where the Hessian is not positive definite).
    pub variance_parameter_cov: [[f64; 2]; 2],
    /// The derivatives of `cov_beta` with respect to `theta` and `sigma`.
    pub cov_beta_gradient: [Vec<Vec<f64>>; 2],
}

/// An F test of fixed effects ([`MixedFit::f_test`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FTest {
    /// The Wald F statistic.
    pub f: f64,
    /// Numerator degrees of freedom: the rank of the hypothesis.
    pub df1: f64,
    /// Satterthwaite's denominator degrees of freedom.
    pub df2: f64,
    /// `P(F > f)`.
    pub p: f64,
}

/// What the REML deviance needs, summed over each group once.
///
/// `H_j^-1 = (I - 1 1' / n_j) + v_j 1 1'` with `v_j = 1 / (n_j (1 + lambda
/// n_j))`, so `M = W + sum_j v_j s_j s_j'` with `W` the within-group (centred)
/// cross products: a sum of positive semi-definite terms, which keeps `M`
/// accurate however large `lambda` is (the form `X'X - sum_j w_j s_j s_j'`
/// would cancel there). Likewise `X' H^-1 y` and `r^2`.
struct Sufficient {
    n: usize,
    p: usize,
    /// `W = sum_j X_j' (I - 1 1' / n_j) X_j`.
    within_xx: DMatrix<f64>,
    /// `sum_j X_j' (I - 1 1' / n_j) y_j`.
    within_xy: DVector<f64>,
    /// Each group's size.
    sizes: Vec<f64>,
    /// Each group's column sums `s_j`, one column per group (`p x g`).
    column_sums: DMatrix<f64>,
    /// Each group's sum of `y`.
    y_sums: DVector<f64>,
}

/// The profiled fit at one `lambda`.
struct Profile {
    beta: DVector<f64>,
    /// `M^-1`.
    m_inv: DMatrix<f64>,
    /// `ln |M|`.
    ln_det_m: f64,
    /// `y - X beta`.
    e: Vec<f64>,
    /// `e` summed by group (`E_j`).
    group_sums: Vec<f64>,
    /// `r^2`.
    r2: f64,
}

/// `w_j = lambda / (1 + lambda n_j)` per group.
fn weights(lambda: f64, sizes: &[f64]) -> Vec<f64> {
    sizes.iter().map(|&n| lambda / (1.0 + lambda * n)).collect()
}

/// `v_j = 1 / (n_j (1 + lambda n_j)) = 1 / n_j - w_j` per group.
fn between_weights(lambda: f64, sizes: &[f64]) -> Vec<f64> {
    sizes
        .iter()
        .map(|&n| 1.0 / (n * (1.0 + lambda * n)))
        .collect()
}

/// `sum_j c_j s_j s_j'`.
fn weighted_outer(stats: &Sufficient, c: &[f64]) -> DMatrix<f64> {
    let scaled = DMatrix::from_fn(stats.p, c.len(), |i, j| stats.column_sums[(i, j)] * c[j]);
    &scaled * stats.column_sums.transpose()
}

impl Sufficient {
    fn new(y: &[f64], x: &DMatrix<f64>, group: &[usize], groups: usize) -> Self {
        let (n, p) = x.shape();
        let mut sizes = vec![0.0; groups];
        let mut column_sums = DMatrix::zeros(p, groups);
        let mut y_sums = DVector::zeros(groups);
        for (i, &j) in group.iter().enumerate() {
            sizes[j] += 1.0;
            y_sums[j] += y[i];
            for c in 0..p {
                column_sums[(c, j)] += x[(i, c)];
            }
        }
        // The rows centred on their group's means.
        let centred_x = DMatrix::from_fn(n, p, |i, c| {
            x[(i, c)] - column_sums[(c, group[i])] / sizes[group[i]]
        });
        let centred_y = DVector::from_fn(n, |i, _| y[i] - y_sums[group[i]] / sizes[group[i]]);
        Sufficient {
            n,
            p,
            within_xx: centred_x.transpose() * &centred_x,
            within_xy: centred_x.transpose() * centred_y,
            sizes,
            column_sums,
            y_sums,
        }
    }

    /// The generalized least squares fit at `lambda`; `None` if `M` is not
    /// numerically positive definite there.
    fn profile(
        &self,
        lambda: f64,
        y: &[f64],
        x: &DMatrix<f64>,
        group: &[usize],
    ) -> Option<Profile> {
        let v = between_weights(lambda, &self.sizes);
        let m = &self.within_xx + weighted_outer(self, &v);
        let vy = DVector::from_iterator(
            v.len(),
            v.iter().zip(self.y_sums.iter()).map(|(v, s)| v * s),
        );
        let c = &self.within_xy + &self.column_sums * vy;
        let cholesky = m.cholesky()?;
        let ln_det_m = 2.0 * cholesky.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
        let beta = cholesky.solve(&c);
        let m_inv = cholesky.inverse();
        let fitted = x * &beta;
        let e: Vec<f64> = y.iter().zip(fitted.iter()).map(|(a, b)| a - b).collect();
        let mut group_sums = vec![0.0; self.sizes.len()];
        for (ei, &j) in e.iter().zip(group) {
            group_sums[j] += ei;
        }
        // r^2 = sum of squares of e within groups + sum_j v_j E_j^2.
        let within: f64 = e
            .iter()
            .zip(group)
            .map(|(ei, &j)| {
                let d = ei - group_sums[j] / self.sizes[j];
                d * d
            })
            .sum();
        let r2 = within
            + v.iter()
                .zip(&group_sums)
                .map(|(v, s)| v * s * s)
                .sum::<f64>();
        Some(Profile {
            beta,
            m_inv,
            ln_det_m,
            e,
            group_sums,
            r2,
        })
    }

    /// `sum_j ln(1 + lambda n_j)`.
    fn ln_det_h(&self, lambda: f64) -> f64 {
        self.sizes.iter().map(|n| (lambda * n).ln_1p()).sum()
    }

    /// The profiled REML deviance `d(theta)`.
    fn criterion(&self, profile: &Profile, lambda: f64) -> f64 {
        let dof = (self.n - self.p) as f64;
        self.ln_det_h(lambda)
            + profile.ln_det_m
            + dof * (1.0 + (2.0 * std::f64::consts::PI * profile.r2 / dof).ln())
    }

    /// The REML deviance `D(theta, sigma)` before profiling out `sigma`.
    #[cfg(test)]
    fn deviance(
        &self,
        theta: f64,
        sigma: f64,
        y: &[f64],
        x: &DMatrix<f64>,
        group: &[usize],
    ) -> f64 {
        let lambda = theta * theta;
        let profile = self
            .profile(lambda, y, x, group)
            .expect("positive definite");
        let dof = (self.n - self.p) as f64;
        self.ln_det_h(lambda)
            + profile.ln_det_m
            + dof * (2.0 * std::f64::consts::PI * sigma * sigma).ln()
            + profile.r2 / (sigma * sigma)
    }
}

/// Checks the inputs and returns the design matrix and the number of groups.
fn check_inputs(
    y: &[f64],
    x: &[Vec<f64>],
    group: &[usize],
) -> Result<(DMatrix<f64>, usize), StatsError> {
    let n = y.len();
    if x.len() != n {
        return Err(StatsError::LengthMismatch {
            test: MODEL,
            what: "the design matrix",
            expected: n,
            found: x.len(),
        });
    }
    if group.len() != n {
        return Err(StatsError::LengthMismatch {
            test: MODEL,
            what: "the group list",
            expected: n,
            found: group.len(),
        });
    }
    let p = x.first().map_or(0, Vec::len);
    if let Some(row) = x.iter().find(|row| row.len() != p) {
        return Err(StatsError::LengthMismatch {
            test: MODEL,
            what: "a row of the design matrix",
            expected: p,
            found: row.len(),
        });
    }
    if n > 0 && p == 0 {
        return Err(StatsError::OutOfRange {
            test: MODEL,
            what: "the number of fixed effects",
            value: 0.0,
        });
    }
    check_finite(MODEL, y)?;
    let flat: Vec<f64> = x.iter().flatten().copied().collect();
    check_finite(MODEL, &flat)?;
    let groups = group.iter().max().map_or(0, |g| g + 1);
    let mut sizes = vec![0usize; groups];
    for &j in group {
        sizes[j] += 1;
    }
    if let Some(empty) = sizes.iter().position(|&s| s == 0) {
        return Err(StatsError::EmptyGroup {
            test: MODEL,
            group: empty,
        });
    }
    let needed = p.max(groups) + 1;
    if n < needed {
        return Err(StatsError::TooFew {
            test: MODEL,
            needed,
            found: n,
        });
    }
    if groups < 2 {
        return Err(StatsError::TooFewGroups {
            test: MODEL,
            needed: 2,
            found: groups,
        });
    }
    let design = DMatrix::from_fn(n, p, |i, j| x[i][j]);
    if let Some(column) = dependent_column(&design) {
        return Err(StatsError::RankDeficient {
            test: MODEL,
            column,
        });
    }
    Ok((design, groups))
}

/// The first column that is (to 1e-7 of its length) a linear combination of
/// the columns before it, by modified Gram-Schmidt in column order. The
/// threshold keeps the condition number of `X'X` below about 1e14, so that its
/// Cholesky factorization succeeds.
fn dependent_column(x: &DMatrix<f64>) -> Option<usize> {
    let mut basis: Vec<DVector<f64>> = Vec::new();
    for j in 0..x.ncols() {
        let original = x.column(j).into_owned();
        let length = original.norm();
        let mut v = original;
        for q in &basis {
            let along = q.dot(&v);
            v -= q * along;
        }
        let left = v.norm();
        if length == 0.0 || left <= 1e-7 * length {
            return Some(j);
        }
        basis.push(v / left);
    }
    None
}

/// The minimum of `f` on `[a, b]` by Brent's (1973, chapter 5) method: golden
/// section steps, and parabolic ones where they make progress; to `tolerance`
/// relative in the argument (plus a tiny absolute floor).
fn brent_minimum(f: impl Fn(f64) -> f64, a: f64, b: f64, tolerance: f64) -> (f64, f64) {
    const GOLDEN: f64 = 0.381_966_011_250_105; // (3 - sqrt 5) / 2
    let (mut a, mut b) = (a, b);
    let mut x = a + GOLDEN * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..500 {
        let m = 0.5 * (a + b);
        let tol1 = tolerance * x.abs() + 1e-12;
        let tol2 = 2.0 * tol1;
        if (x - m).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            // A parabola through x, w and v.
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            if p.abs() < (0.5 * q * e).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(m - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x < m { b - x } else { a - x };
            d = GOLDEN * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u < x {
                b = x;
            } else {
                a = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x, fx)
}

/// Fits `y = X beta + b_group + e` by REML: one random intercept per group,
/// `x` the `n` rows of the design matrix (`p` columns, the intercept column
/// included by the caller) and `group[i]` observation `i`'s group, `0..g`.
/// lme4's `lmer(y ~ X + (1 | group), REML = TRUE)`; the method is in the
/// module documentation.
///
/// Errors: `x` or `group` not as long as `y`, rows of different lengths, no
/// columns, a value that is not finite, a group index with no observation,
/// fewer than two groups, no more observations than columns or groups, or a
/// design matrix without full column rank ([`StatsError::RankDeficient`] names
/// the first column that depends on the ones before it).
pub fn random_intercept_reml(
    y: &[f64],
    x: &[Vec<f64>],
    group: &[usize],
) -> Result<MixedFit, StatsError> {
    let (design, groups) = check_inputs(y, x, group)?;
    let (n, p) = design.shape();
    let stats = Sufficient::new(y, &design, group, groups);
    let deviance = |theta: f64| {
        let lambda = theta * theta;
        stats
            .profile(lambda, y, &design, group)
            .map_or(f64::INFINITY, |profile| stats.criterion(&profile, lambda))
    };

    // Bracket the minimum on a grid of theta (0, then 10^-4 to 10^4 in steps
    // of 10^(1/4)), then refine it between the best point's neighbours.
    let mut grid = vec![0.0];
    grid.extend((0..=32).map(|k| 10f64.powf(-4.0 + 0.25 * f64::from(k))));
    let values: Vec<f64> = grid.iter().map(|&t| deviance(t)).collect();
    let best = (0..grid.len())
        .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        .expect("the grid is not empty");
    let lo = grid[best.saturating_sub(1)];
    let hi = grid[(best + 1).min(grid.len() - 1)];
    let (mut theta, mut criterion) = brent_minimum(deviance, lo, hi, 1e-10);
    if values[best] < criterion {
        (theta, criterion) = (grid[best], values[best]);
    }
    // The profile is flat at the boundary: take theta = 0 when it is no worse.
    let at_zero = values[0];
    if at_zero <= criterion {
        (theta, criterion) = (0.0, at_zero);
    }

    if theta > 0.0 {
        let profile_at = |lambda: f64| stats.profile(lambda, y, &design, group);
        (theta, criterion) = polish(&stats, deviance, profile_at, theta, criterion);
    }
    let lambda = theta * theta;
    // The profile at theta was computed in the search, where its deviance was
    // finite (at least that of theta = 0, where M = X'X has full rank).
    let profile = stats
        .profile(lambda, y, &design, group)
        .expect("the profile at the minimum was computed in the search");
    let dof = (n - p) as f64;
    let sigma2 = profile.r2 / dof;
    let sigma = sigma2.sqrt();
    let cov = &profile.m_inv * sigma2;
    let w = weights(lambda, &stats.sizes);
    let group_effects: Vec<f64> = profile
        .group_sums
        .iter()
        .zip(&w)
        .map(|(s, w)| w * s)
        .collect();
    let residuals: Vec<f64> = profile
        .e
        .iter()
        .zip(group)
        .map(|(e, &j)| e - group_effects[j])
        .collect();
    let (hessian, gradient) = satterthwaite_parts(&stats, &profile, theta, sigma);
    let variance_parameter_cov = asymptotic_covariance(hessian);
    let to_rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect())
            .collect()
    };
    Ok(MixedFit {
        beta: profile.beta.iter().copied().collect(),
        se: (0..p).map(|i| cov[(i, i)].sqrt()).collect(),
        cov_beta: to_rows(&cov),
        group_sd: theta * sigma,
        residual_sd: sigma,
        residuals,
        group_effects,
        reml_criterion: criterion,
        groups,
        observations: n,
        variance_parameter_cov,
        cov_beta_gradient: [to_rows(&gradient[0]), to_rows(&gradient[1])],
    })
}

/// The derivatives in `lambda` at one profile (the formulas are in the module
/// documentation).
struct Derivatives {
    /// `M'`.
    m1: DMatrix<f64>,
    /// `(sum_j ln(1 + lambda n_j) + ln |M|)'`.
    ln_det_1: f64,
    /// Its second derivative.
    ln_det_2: f64,
    /// `(r^2)'`.
    r2_1: f64,
    /// `(r^2)''`.
    r2_2: f64,
}

impl Derivatives {
    fn new(stats: &Sufficient, profile: &Profile, lambda: f64) -> Self {
        let spread: Vec<f64> = stats.sizes.iter().map(|n| 1.0 + lambda * n).collect();
        let w1: Vec<f64> = spread.iter().map(|s| 1.0 / (s * s)).collect();
        let w2: Vec<f64> = stats
            .sizes
            .iter()
            .zip(&spread)
            .map(|(n, s)| -2.0 * n / (s * s * s))
            .collect();
        let m1 = -weighted_outer(stats, &w1);
        let m2 = -weighted_outer(stats, &w2);
        let sums = &profile.group_sums;
        let r2_1 = -w1.iter().zip(sums).map(|(w, s)| w * s * s).sum::<f64>();
        let weighted_sums =
            DVector::from_iterator(sums.len(), w1.iter().zip(sums).map(|(w, s)| w * s));
        let u = -(&stats.column_sums * weighted_sums);
        let r2_2 = -w2.iter().zip(sums).map(|(w, s)| w * s * s).sum::<f64>()
            - 2.0 * (u.transpose() * &profile.m_inv * &u)[(0, 0)];
        let a1 = &profile.m_inv * &m1;
        let ln_det_1 = stats
            .sizes
            .iter()
            .zip(&spread)
            .map(|(n, s)| n / s)
            .sum::<f64>()
            + a1.trace();
        let ln_det_2 = -stats
            .sizes
            .iter()
            .zip(&spread)
            .map(|(n, s)| n * n / (s * s))
            .sum::<f64>()
            + (&profile.m_inv * &m2).trace()
            - (&a1 * &a1).trace();
        Derivatives {
            m1,
            ln_det_1,
            ln_det_2,
            r2_1,
            r2_2,
        }
    }

    /// The first and second derivatives of the profiled criterion `d` in `lambda`.
    fn profiled(&self, stats: &Sufficient, profile: &Profile) -> (f64, f64) {
        let dof = (stats.n - stats.p) as f64;
        let ratio = self.r2_1 / profile.r2;
        (
            self.ln_det_1 + dof * ratio,
            self.ln_det_2 + dof * (self.r2_2 / profile.r2 - ratio * ratio),
        )
    }
}

/// The Hessian of the REML deviance `D(theta, sigma)` at the fit and the
/// derivatives of the fixed effects' covariance in `theta` and `sigma`, in
/// closed form (the formulas are in the module documentation).
fn satterthwaite_parts(
    stats: &Sufficient,
    profile: &Profile,
    theta: f64,
    sigma: f64,
) -> ([[f64; 2]; 2], [DMatrix<f64>; 2]) {
    let lambda = theta * theta;
    let sigma2 = sigma * sigma;
    let dof = (stats.n - stats.p) as f64;
    let derivatives = Derivatives::new(stats, profile, lambda);
    let g1 = derivatives.ln_det_1 + derivatives.r2_1 / sigma2;
    let g2 = derivatives.ln_det_2 + derivatives.r2_2 / sigma2;
    let d_tt = 2.0 * g1 + 4.0 * lambda * g2;
    let d_ts = -4.0 * theta * derivatives.r2_1 / (sigma2 * sigma);
    let d_ss = -2.0 * dof / sigma2 + 6.0 * profile.r2 / (sigma2 * sigma2);
    let d_theta = &profile.m_inv * &derivatives.m1 * &profile.m_inv * (-2.0 * theta * sigma2);
    let d_sigma = &profile.m_inv * (2.0 * sigma);
    ([[d_tt, d_ts], [d_ts, d_ss]], [d_theta, d_sigma])
}

/// Newton's method on the profiled criterion's derivative in `lambda`, from
/// an interior minimum found by Brent's method: the criterion is flat there,
/// so Brent's method places `theta` to about 1e-8 relative, while the
/// Satterthwaite degrees of freedom (exact at the minimum) want it to rounding.
/// A step is kept only while it stays inside and does not raise the criterion.
fn polish(
    stats: &Sufficient,
    deviance: impl Fn(f64) -> f64,
    profile_at: impl Fn(f64) -> Option<Profile>,
    theta: f64,
    criterion: f64,
) -> (f64, f64) {
    let (mut lambda, mut criterion) = (theta * theta, criterion);
    for _ in 0..10 {
        let Some(profile) = profile_at(lambda) else {
            break;
        };
        let (d1, d2) = Derivatives::new(stats, &profile, lambda).profiled(stats, &profile);
        if d2.is_nan() || d2 <= 0.0 {
            break;
        }
        let next = lambda - d1 / d2;
        if next.is_nan() || next <= 0.0 {
            break;
        }
        let value = deviance(next.sqrt());
        if value > criterion + 1e-12 * criterion.abs() {
            break;
        }
        let done = (next - lambda).abs() <= 1e-15 * lambda;
        (lambda, criterion) = (next, value);
        if done {
            break;
        }
    }
    (lambda.sqrt(), criterion)
}

/// `2 H^-1` for a positive definite 2x2 Hessian, NaN otherwise.
fn asymptotic_covariance(h: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let det = h[0][0] * h[1][1] - h[0][1] * h[1][0];
    if !(h[0][0] > 0.0 && det > 0.0) {
        return [[f64::NAN; 2]; 2];
    }
    let s = 2.0 / det;
    [[s * h[1][1], -s * h[0][1]], [-s * h[1][0], s * h[0][0]]]
}

/// lmerTest's `get_Fstat_ddf`: the denominator degrees of freedom of an F
/// statistic that is the mean of `q` squared t statistics with `nu`.
fn combined_ddf(nu: &[f64]) -> f64 {
    if nu.len() == 1 {
        return nu[0];
    }
    if nu.windows(2).all(|w| (w[1] - w[0]).abs() < 1e-8) {
        return nu.iter().sum::<f64>() / nu.len() as f64;
    }
    // A NaN nu (a Hessian that is not positive definite) is not above 2 either.
    if nu.iter().any(|v| v.is_nan() || *v <= 2.0) {
        return if nu.iter().any(|v| v.is_nan()) {
            f64::NAN
        } else {
            2.0
        };
    }
    let e: f64 = nu.iter().map(|v| v / (v - 2.0)).sum();
    2.0 * e / (e - nu.len() as f64)
}

impl MixedFit {
    /// The F test of `H0: beta[c] = 0` for every `c` in `columns`, with
    /// Satterthwaite's denominator degrees of freedom, as lmerTest's `anova`
    /// (its `contestMD`, one row of the identity per column; the method is in
    /// the module documentation). A repeated column counts once (the
    /// hypothesis' rank is the numerator degrees of freedom).
    ///
    /// # Panics
    ///
    /// If `columns` is empty or names a column the fit does not have.
    pub fn f_test(&self, columns: &[usize]) -> FTest {
        let p = self.beta.len();
        assert!(!columns.is_empty(), "an F test needs at least one column");
        assert!(
            columns.iter().all(|&c| c < p),
            "the fit has {p} fixed effects, not {columns:?}"
        );
        let q = columns.len();
        let cov = DMatrix::from_fn(p, p, |i, j| self.cov_beta[i][j]);
        let l = DMatrix::from_fn(q, p, |r, c| if columns[r] == c { 1.0 } else { 0.0 });
        let vl = &l * &cov * l.transpose();
        let eigen = SymmetricEigen::new(vl);
        let mut order: Vec<usize> = (0..q).collect();
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let largest = eigen.eigenvalues[order[0]];
        let tolerance = (f64::EPSILON.sqrt() * largest).max(0.0);
        let beta = DVector::from_column_slice(&self.beta);
        let jacobian = self
            .cov_beta_gradient
            .each_ref()
            .map(|m| DMatrix::from_fn(p, p, |i, j| m[i][j]));
        let a = &self.variance_parameter_cov;
        let mut sum_t2 = 0.0;
        let mut nu = Vec::new();
        for &m in order.iter().filter(|&&m| eigen.eigenvalues[m] > tolerance) {
            let d = eigen.eigenvalues[m];
            // The direction P_m' L as a row over the coefficients.
            let direction = eigen.eigenvectors.column(m).transpose() * &l;
            let estimate = (&direction * &beta)[(0, 0)];
            sum_t2 += estimate * estimate / d;
            let g = jacobian
                .each_ref()
                .map(|j| (&direction * j * direction.transpose())[(0, 0)]);
            let denominator =
                g[0] * (a[0][0] * g[0] + a[0][1] * g[1]) + g[1] * (a[1][0] * g[0] + a[1][1] * g[1]);
            nu.push(2.0 * d * d / denominator);
        }
        let df1 = nu.len() as f64;
        let f = sum_t2 / df1;
        let df2 = combined_ddf(&nu);
        FTest {
            f,
            df1,
            df2,
            p: f_sf(f, df1, df2),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::check::{close, close_rel};
    use super::*;

    /// lme4's `sleepstudy`: reaction time (ms) of 18 subjects (308 to 372, in
    /// R's order) on days 0 to 9 of sleep deprivation, one row per subject.
    /// Data as distributed with lme4, copied from a public `sleepstudy.csv`
    /// (SamChen/VariantionPlayground; yvonnicknoel/datasets has the same values).
    const REACTION: [[f64; 10]; 18] = [
        [
            249.5600, 258.7047, 250.8006, 321.4398, 356.8519, 414.6901, 382.2038, 290.1486,
            430.5853, 466.3535,
        ], // 308
        [
            222.7339, 205.2658, 202.9778, 204.7070, 207.7161, 215.9618, 213.6303, 217.7272,
            224.2957, 237.3142,
        ], // 309
        [
            199.0539, 194.3322, 234.3200, 232.8416, 229.3074, 220.4579, 235.4208, 255.7511,
            261.0125, 247.5153,
        ], // 310
        [
            321.5426, 300.4002, 283.8565, 285.1330, 285.7973, 297.5855, 280.2396, 318.2613,
            305.3495, 354.0487,
        ], // 330
        [
            287.6079, 285.0000, 301.8206, 320.1153, 316.2773, 293.3187, 290.0750, 334.8177,
            293.7469, 371.5811,
        ], // 331
        [
            234.8606, 242.8118, 272.9613, 309.7688, 317.4629, 309.9976, 454.1619, 346.8311,
            330.3003, 253.8644,
        ], // 332
        [
            283.8424, 289.5550, 276.7693, 299.8097, 297.1710, 338.1665, 332.0265, 348.8399,
            333.3600, 362.0428,
        ], // 333
        [
            265.4731, 276.2012, 243.3647, 254.6723, 279.0244, 284.1912, 305.5248, 331.5229,
            335.7469, 377.2990,
        ], // 334
        [
            241.6083, 273.9472, 254.4907, 270.8021, 251.4519, 254.6362, 245.4523, 235.3110,
            235.7541, 237.2466,
        ], // 335
        [
            312.3666, 313.8058, 291.6112, 346.1222, 365.7324, 391.8385, 404.2601, 416.6923,
            455.8643, 458.9167,
        ], // 337
        [
            236.1032, 230.3167, 238.9256, 254.9220, 250.7103, 269.7744, 281.5648, 308.1020,
            336.2806, 351.6451,
        ], // 349
        [
            256.2968, 243.4543, 256.2046, 255.5271, 268.9165, 329.7247, 379.4445, 362.9184,
            394.4872, 389.0527,
        ], // 350
        [
            250.5265, 300.0576, 269.8939, 280.5891, 271.8274, 304.6336, 287.7466, 266.5955,
            321.5418, 347.5655,
        ], // 351
        [
            221.6771, 298.1939, 326.8785, 346.8555, 348.7402, 352.8287, 354.4266, 360.4326,
            375.6406, 388.5417,
        ], // 352
        [
            271.9235, 268.4369, 257.2424, 277.6566, 314.8222, 317.2135, 298.1353, 348.1229,
            340.2800, 366.5131,
        ], // 369
        [
            225.2640, 234.5235, 238.9008, 240.4730, 267.5373, 344.1937, 281.1481, 347.5855,
            365.1630, 372.2288,
        ], // 370
        [
            269.8804, 272.4428, 277.8989, 281.7895, 279.1705, 284.5120, 259.2658, 304.6306,
            350.7807, 369.4692,
        ], // 371
        [
            269.4117, 273.4740, 297.5968, 310.6316, 287.1726, 329.6076, 334.4818, 343.2199,
            369.1417, 364.1236,
        ], // 372
    ];

    /// `Reaction ~ Days + (1 | Subject)` as the fit's arguments.
    fn sleepstudy() -> (Vec<f64>, Vec<Vec<f64>>, Vec<usize>) {
        let mut y = Vec::new();
        let mut x = Vec::new();
        let mut group = Vec::new();
        for (subject, row) in REACTION.iter().enumerate() {
            for (day, reaction) in row.iter().enumerate() {
                y.push(*reaction);
                x.push(vec![1.0, day as f64]);
                group.push(subject);
            }
        }
        (y, x, group)
    }

    #[test]
    fn sleepstudy_matches_lme4_and_lmer_test() {
        // lmerTest's `summary(lmer(Reaction ~ Days + (1 | Subject), sleepstudy))`
        // as knitted into public R tutorials (three copies found by a code
        // search agree digit for digit; lme4's own summary prints the same
        // numbers without the df column):
        //   REML criterion at convergence: 1786.5
        //   Scaled residuals: Min -3.2257, 1Q -0.5529, Median 0.0109, 3Q 0.5188, Max 4.2506
        //   Subject (Intercept) Variance 1378.2 Std.Dev. 37.12; Residual 960.5, 30.99
        //   (Intercept) 251.4051, Std. Error 9.7467, df 22.8102, t 25.79
        //   Days         10.4673,            0.8042, df 161.0000, t 13.02
        //   Correlation of Fixed Effects: -0.371
        // Tolerances: half a unit of the last printed digit.
        let (y, x, group) = sleepstudy();
        let fit = random_intercept_reml(&y, &x, &group).unwrap();
        assert_eq!((fit.groups, fit.observations), (18, 180));
        close(fit.reml_criterion, 1786.5, 0.05, "REML criterion");
        close(fit.beta[0], 251.4051, 0.00005, "intercept");
        close(fit.beta[1], 10.4673, 0.00005, "Days");
        close(fit.se[0], 9.7467, 0.00005, "se intercept");
        close(fit.se[1], 0.8042, 0.00005, "se Days");
        close(fit.group_sd, 37.12, 0.005, "subject sd");
        close(fit.residual_sd, 30.99, 0.005, "residual sd");
        close(fit.group_sd.powi(2), 1378.2, 0.05, "subject variance");
        close(fit.residual_sd.powi(2), 960.5, 0.05, "residual variance");
        close(fit.beta[0] / fit.se[0], 25.79, 0.005, "t intercept");
        close(fit.beta[1] / fit.se[1], 13.02, 0.005, "t Days");
        let correlation = fit.cov_beta[0][1] / (fit.se[0] * fit.se[1]);
        close(correlation, -0.371, 0.0005, "correlation");
        let scaled: Vec<f64> = fit.residuals.iter().map(|r| r / fit.residual_sd).collect();
        for (q, expected) in [
            (0.0, -3.2257),
            (0.25, -0.5529),
            (0.5, 0.0109),
            (0.75, 0.5188),
            (1.0, 4.2506),
        ] {
            close(
                super::super::percentile(&scaled, q),
                expected,
                0.00005,
                "scaled residual",
            );
        }
        // The same tutorial's `ranef(lmm1)`, printed to 6 decimals: subjects
        // 308, 309, 310, 337 and 372. lme4's optimiser stops short of full
        // precision, so the check is to 1e-4.
        for (subject, expected) in [
            (0, 40.783710),
            (1, -77.849554),
            (2, -63.108567),
            (9, 72.182686),
            (17, 18.115747),
        ] {
            close(fit.group_effects[subject], expected, 1e-4, "BLUP");
        }
        // Satterthwaite: Days varies within subjects only, so its df is exact,
        // 180 - 2 - 17 = 161; the intercept's is lmerTest's 22.8102.
        let days = fit.f_test(&[1]);
        close(days.df2, 161.0, 1e-6, "df Days");
        assert_eq!(days.df1, 1.0);
        close(days.f.sqrt(), 13.02, 0.005, "sqrt F Days");
        let intercept = fit.f_test(&[0]);
        close(intercept.df2, 22.8102, 0.00005, "df intercept");
        close(
            intercept.p,
            t_two_sided(fit.beta[0] / fit.se[0], intercept.df2),
            1e-12,
            "p",
        );
        // SciPy-free cross-check from statsmodels 0.15.0 `MixedLM(Reaction,
        // [1, Days], groups = Subject).fit(reml = True, method = "bfgs")`:
        // fe 251.40510484848454, 10.467285959595964; bse 9.74671625420914,
        // 0.8042214290994326; sd 37.123826694166425 and 30.99123390458597;
        // -2 llf 1786.465085394921 (its optimiser stops near 1e-6 relative).
        close_rel(
            fit.beta[0],
            251.40510484848454,
            1e-10,
            "statsmodels intercept",
        );
        close_rel(fit.beta[1], 10.467285959595964, 1e-10, "statsmodels Days");
        close_rel(
            fit.se[0],
            9.74671625420914,
            1e-5,
            "statsmodels se intercept",
        );
        close_rel(fit.se[1], 0.8042214290994326, 1e-5, "statsmodels se Days");
        close_rel(
            fit.group_sd,
            37.123826694166425,
            1e-5,
            "statsmodels subject sd",
        );
        close_rel(
            fit.residual_sd,
            30.99123390458597,
            1e-5,
            "statsmodels residual sd",
        );
        close_rel(
            fit.reml_criterion,
            1786.465085394921,
            1e-8,
            "statsmodels -2 llf",
        );
    }

    fn t_two_sided(t: f64, df: f64) -> f64 {
        super::super::t_sf_two_sided(t, df)
    }

    // A small unbalanced data set of our making: seven groups of 3, 5, 2, 4,
    // 6, 3 and 4, y = 2 + 0.6 x + a group effect (sd 1.5) + noise (sd 1),
    // drawn by numpy (seed 20261222) and rounded.
    const SMALL_GROUP: [usize; 27] = [
        0, 0, 0, 1, 1, 1, 1, 1, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 4, 4, 5, 5, 5, 6, 6, 6, 6,
    ];
    const SMALL_X: [f64; 27] = [
        5.8, 8.3, 2.0, 6.1, 8.5, 9.0, 9.6, 1.9, 6.7, 3.9, 0.7, 7.5, 8.5, 4.7, 8.8, 1.7, 4.9, 7.8,
        7.9, 4.5, 9.5, 1.5, 4.8, 0.2, 7.6, 2.5, 3.7,
    ];
    const SMALL_Y: [f64; 27] = [
        5.92, 9.57, 5.44, 5.87, 8.64, 7.61, 7.01, 3.69, 4.32, 4.97, 1.34, 6.25, 7.24, 3.99, 10.19,
        6.39, 8.97, 8.63, 10.63, 7.41, 6.26, 3.52, 4.9, 2.37, 8.99, 4.87, 4.61,
    ];

    fn small() -> (Vec<f64>, Vec<Vec<f64>>, Vec<usize>) {
        let x = SMALL_X.iter().map(|&v| vec![1.0, v]).collect();
        (SMALL_Y.to_vec(), x, SMALL_GROUP.to_vec())
    }

    #[test]
    fn unbalanced_fit_matches_statsmodels() {
        // statsmodels 0.15.0 `MixedLM(y, [1, x], groups).fit(reml = True,
        // method = "bfgs", gtol = 1e-12)`: fe_params, bse_fe, cov_re, scale,
        // llf and random_effects. Its L-BFGS and Nelder-Mead fits agree with
        // these to 2e-6 and 5e-5 only, so the checks are to 1e-6 although this
        // fit agrees with the BFGS one to about 1e-14.
        let (y, x, group) = small();
        let fit = random_intercept_reml(&y, &x, &group).unwrap();
        close_rel(fit.beta[0], 2.83357809896138, 1e-6, "intercept");
        close_rel(fit.beta[1], 0.585321980860705, 1e-6, "slope");
        // statsmodels' `bse_fe` (0.6408670533000017, 0.06709070812182213) come
        // from the inverse Hessian of its whole objective, 4e-4 above the
        // GLS covariance sigma^2 (X' V^-1 X)^-1 that lme4's `vcov` and this fit
        // report; the GLS form computed with numpy from statsmodels' variance
        // estimates gives these.
        close_rel(fit.se[0], 0.6406319225121445, 1e-6, "se intercept");
        close_rel(fit.se[1], 0.06708816136006714, 1e-6, "se slope");
        close_rel(
            fit.group_sd.powi(2),
            1.6945969209673364,
            1e-6,
            "group variance",
        );
        close_rel(
            fit.residual_sd.powi(2),
            0.9058709834258474,
            1e-6,
            "residual variance",
        );
        close_rel(
            fit.reml_criterion,
            -2.0 * -44.704231848453745,
            1e-8,
            "-2 llf",
        );
        close_rel(
            fit.cov_beta[0][1],
            -0.024313880596110303,
            1e-6,
            "covariance (GLS)",
        );
        let blups = [
            0.8503401191555889,
            -0.34197669900782696,
            -1.0185455603274316,
            -1.1115076277958515,
            2.200769365906198,
            -0.8682319378381772,
            0.28915233990749045,
        ];
        for (ours, theirs) in fit.group_effects.iter().zip(blups) {
            close_rel(*ours, theirs, 1e-6, "BLUP");
        }
        // Conditional residuals: y - X beta - b.
        for i in 0..y.len() {
            let fitted = fit.beta[0] + fit.beta[1] * x[i][1] + fit.group_effects[group[i]];
            close(fit.residuals[i], y[i] - fitted, 1e-12, "residual");
        }
    }

    #[test]
    fn the_hessian_and_gradient_match_finite_differences() {
        let (y, x, group) = small();
        let fit = random_intercept_reml(&y, &x, &group).unwrap();
        let design = DMatrix::from_fn(y.len(), 2, |i, j| x[i][j]);
        let stats = Sufficient::new(&y, &design, &group, fit.groups);
        let (theta, sigma) = (fit.group_sd / fit.residual_sd, fit.residual_sd);
        let profile = stats.profile(theta * theta, &y, &design, &group).unwrap();
        let (hessian, gradient) = satterthwaite_parts(&stats, &profile, theta, sigma);
        let d = |t: f64, s: f64| stats.deviance(t, s, &y, &design, &group);
        let (ht, hs) = (1e-4 * theta, 1e-4 * sigma);
        let d_tt =
            (d(theta + ht, sigma) - 2.0 * d(theta, sigma) + d(theta - ht, sigma)) / (ht * ht);
        let d_ss =
            (d(theta, sigma + hs) - 2.0 * d(theta, sigma) + d(theta, sigma - hs)) / (hs * hs);
        let d_ts =
            (d(theta + ht, sigma + hs) - d(theta + ht, sigma - hs) - d(theta - ht, sigma + hs)
                + d(theta - ht, sigma - hs))
                / (4.0 * ht * hs);
        close_rel(hessian[0][0], d_tt, 1e-5, "D_tt");
        close_rel(hessian[1][1], d_ss, 1e-5, "D_ss");
        close_rel(hessian[0][1], d_ts, 1e-5, "D_ts");
        // The fit is the deviance's minimum: its gradient vanishes there.
        let g_t = (d(theta + ht, sigma) - d(theta - ht, sigma)) / (2.0 * ht);
        let g_s = (d(theta, sigma + hs) - d(theta, sigma - hs)) / (2.0 * hs);
        assert!(g_t.abs() < 1e-5 && g_s.abs() < 1e-5, "{g_t} {g_s}");
        // dC/dtheta and dC/dsigma against differences of sigma^2 M^-1.
        let cov =
            |t: f64, s: f64| stats.profile(t * t, &y, &design, &group).unwrap().m_inv * (s * s);
        let dc_t = (cov(theta + ht, sigma) - cov(theta - ht, sigma)) / (2.0 * ht);
        let dc_s = (cov(theta, sigma + hs) - cov(theta, sigma - hs)) / (2.0 * hs);
        for i in 0..2 {
            for j in 0..2 {
                close_rel(gradient[0][(i, j)], dc_t[(i, j)], 1e-6, "dC/dtheta");
                close_rel(gradient[1][(i, j)], dc_s[(i, j)], 1e-6, "dC/dsigma");
            }
        }
    }

    #[test]
    fn between_group_effects_get_exact_degrees_of_freedom() {
        // Eight groups of four; z varies only between groups. In a balanced
        // design the contrast's variance is a multiple of sigma^2 + n sigma_b^2,
        // estimated from the group means with g - 2 = 6 degrees of freedom, and
        // Satterthwaite's approximation is exact: 6 for z, the intercept and both.
        let offsets = [1.3, -0.8, 2.1, -1.9, 0.4, -0.2, 1.7, -2.4];
        let noise = [0.3, -0.5, 0.1, 0.2, -0.4, 0.6, -0.1, 0.05];
        let (mut y, mut x, mut group) = (Vec::new(), Vec::new(), Vec::new());
        for (j, offset) in offsets.iter().enumerate() {
            let z = j as f64 * 0.5;
            for i in 0..4 {
                let e = noise[(i * 3 + j) % 8] * (1.0 + 0.1 * i as f64);
                y.push(1.0 + 0.7 * z + offset + e);
                x.push(vec![1.0, z]);
                group.push(j);
            }
        }
        let fit = random_intercept_reml(&y, &x, &group).unwrap();
        assert!(fit.group_sd > 0.5, "{fit:?}");
        close(fit.f_test(&[1]).df2, 6.0, 1e-6, "df z");
        close(fit.f_test(&[0]).df2, 6.0, 1e-6, "df intercept");
        let both = fit.f_test(&[0, 1]);
        assert_eq!(both.df1, 2.0);
        close(both.df2, 6.0, 1e-6, "df both");
        // The joint F is the Wald statistic over 2.
        let c = &fit.cov_beta;
        let det = c[0][0] * c[1][1] - c[0][1] * c[1][0];
        let (b0, b1) = (fit.beta[0], fit.beta[1]);
        let wald = (c[1][1] * b0 * b0 - 2.0 * c[0][1] * b0 * b1 + c[0][0] * b1 * b1) / det;
        close_rel(both.f, wald / 2.0, 1e-10, "joint F");
        // A repeated column counts once.
        let repeated = fit.f_test(&[1, 1]);
        assert_eq!(repeated.df1, 1.0);
        close_rel(repeated.f, fit.f_test(&[1]).f, 1e-10, "repeated");
    }

    #[test]
    fn print_report_tmp() {
        let (y, x, group) = sleepstudy();
        let fit = random_intercept_reml(&y, &x, &group).unwrap();
        println!(
            "REPORT sleep beta {:?} se {:?} sd {} {} crit {} theta {}",
            fit.beta,
            fit.se,
            fit.group_sd,
            fit.residual_sd,
            fit.reml_criterion,
            fit.group_sd / fit.residual_sd
        );
        println!(
            "REPORT sleep days {:?} intercept {:?} both {:?}",
            fit.f_test(&[1]),
            fit.f_test(&[0]),
            fit.f_test(&[0, 1])
        );
        let scaled: Vec<f64> = fit.residuals.iter().map(|r| r / fit.residual_sd).collect();
        println!(
            "REPORT q {:?}",
            [0.0, 0.25, 0.5, 0.75, 1.0].map(|q| super::super::percentile(&scaled, q))
        );
        let (y, x, group) = small();
        let fit = random_intercept_reml(&y, &x, &group).unwrap();
        println!(
            "REPORT small beta {:?} se {:?} var {} {} crit {} blup {:?} cov01 {}",
            fit.beta,
            fit.se,
            fit.group_sd.powi(2),
            fit.residual_sd.powi(2),
            fit.reml_criterion,
            fit.group_effects,
            fit.cov_beta[0][1]
        );
        println!(
            "REPORT small x {:?} both {:?}",
            fit.f_test(&[1]),
            fit.f_test(&[0, 1])
        );
    }

    #[test]
    fn joint_degrees_of_freedom_combine_as_lmer_test() {
        assert_eq!(combined_ddf(&[7.5]), 7.5);
        assert_eq!(combined_ddf(&[10.0, 10.0]), 10.0);
        assert_eq!(combined_ddf(&[10.0, 1.5]), 2.0);
        // E = 10 / 8 + 20 / 18 = 2.3611..., 2 E / (E - 2) = 13.0769...
        let e = 10.0 / 8.0 + 20.0 / 18.0;
        close_rel(combined_ddf(&[10.0, 20.0]), 2.0 * e / (e - 2.0), 1e-15, "E");
    }

    #[test]
    fn equal_group_means_put_the_group_sd_on_the_boundary() {
        // Each group holds the same values, so the group means agree exactly and
        // REML puts sigma_b at 0: the fit is ordinary least squares, and the
        // Satterthwaite df is n - p = 8.
        let y = [1.0, 2.0, 3.0, 3.0, 1.0, 2.0, 2.0, 3.0, 1.0];
        let x = vec![vec![1.0]; 9];
        let group = [0, 0, 0, 1, 1, 1, 2, 2, 2];
        let fit = random_intercept_reml(&y, &x, &group).unwrap();
        assert_eq!(fit.group_sd, 0.0);
        close(fit.beta[0], 2.0, 1e-12, "mean");
        // Deviations -1, 0, 1 in each group: sigma^2 = 6 / (9 - 1).
        close(fit.residual_sd, 0.75f64.sqrt(), 1e-12, "sd");
        close(fit.f_test(&[0]).df2, 8.0, 1e-9, "df");
        assert!(fit.group_effects.iter().all(|b| *b == 0.0));
    }

    #[test]
    fn bad_inputs_are_named() {
        let (y, x, group) = small();
        let err =
            |y: &[f64], x: &[Vec<f64>], g: &[usize]| random_intercept_reml(y, x, g).unwrap_err();
        assert!(matches!(
            err(&y[1..], &x, &group),
            StatsError::LengthMismatch {
                what: "the design matrix",
                ..
            }
        ));
        assert!(matches!(
            err(&y, &x, &group[1..]),
            StatsError::LengthMismatch {
                what: "the group list",
                ..
            }
        ));
        let mut ragged = x.clone();
        ragged[3].push(1.0);
        assert!(matches!(
            err(&y, &ragged, &group),
            StatsError::LengthMismatch {
                what: "a row of the design matrix",
                expected: 2,
                found: 3,
                ..
            }
        ));
        let empty_rows = vec![Vec::new(); y.len()];
        assert!(matches!(
            err(&y, &empty_rows, &group),
            StatsError::OutOfRange { .. }
        ));
        let mut bad = y.clone();
        bad[4] = f64::NAN;
        assert!(matches!(
            err(&bad, &x, &group),
            StatsError::NonFinite { index: 4, .. }
        ));
        let mut gap = group.clone();
        gap.iter_mut().filter(|g| **g == 2).for_each(|g| *g = 7);
        assert!(matches!(
            err(&y, &x, &gap),
            StatsError::EmptyGroup { group: 2, .. }
        ));
        assert!(matches!(
            err(&y, &x, &vec![0; y.len()]),
            StatsError::TooFewGroups { found: 1, .. }
        ));
        assert!(matches!(
            err(&y[..3], &x[..3], &[0, 1, 2]),
            StatsError::TooFew {
                needed: 4,
                found: 3,
                ..
            }
        ));
        // A third column twice the second, then one equal to the intercept.
        let doubled: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0], r[1], 2.0 * r[1]]).collect();
        let message = err(&y, &doubled, &group).to_string();
        assert_eq!(
            message,
            "the random-intercept model: column 2 of the design matrix is a linear combination of the columns before it"
        );
        let constant: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0], r[1], 1.0]).collect();
        assert!(matches!(
            err(&y, &constant, &group),
            StatsError::RankDeficient { column: 2, .. }
        ));
    }
}
