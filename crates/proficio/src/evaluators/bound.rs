//! The Gaussian upper bound with a risk budget (`--method bound`, the default).
//!
//! Every start and finish time is represented by one Gaussian `G_j`, computed
//! in one topological pass, together with a small probability `C_j` (the
//! *charge*) such that for every `t`
//!
//! ```text
//! P(F_j > t) <= P(G_j > t) + C_j.
//! ```
//!
//! A deadline's miss probability is then bounded by `sf_G(by) + C`, and the
//! makespan's `1 - risk` quantile by the `1 - (risk - C)` quantile of its
//! Gaussian. The charges are kept below `budget * risk / n_deadlines` in total
//! (see [`BoundConfig`]), so they cost a sliver of each deadline's share.
//!
//! # The construction
//!
//! **Sums** are exact: a finish is its start plus an independent duration, so
//! means and variances add. A duration `clamp(N(m, s^2), lo, hi)` is at most
//! `max(N, lo)` (the upper clamp only shortens it). The modified system below
//! takes `N + delta` for the smallest `delta >= 0` such that
//! `P(N + delta < lo) <= eta`: that is never shorter than the true duration
//! except on that event, which is charged (for most jobs `delta = 0` and the
//! charge is the clamped mass itself). Constant inputs of a max are handled the
//! same way, as a floor under the max of the random inputs.
//!
//! **Maxes.** A start is `Y = max_i X_i` over the agent's previous finish and
//! the precedences' releases. Finish times are non-decreasing functions of
//! independent durations, hence associated (Esary, Proschan and Walkup 1967),
//! so `P(Y <= y) >= prod_i P(X_i <= y)`: treating the inputs as independent is
//! conservative. Let `p(y) = prod_i Phi((y - mu_i) / sigma_i)` be the product
//! of the inputs' Gaussians. By Ehrhard's inequality, `z(y) = Phi^-1(p(y))` is
//! concave in `y` (the event `{max <= y}` is an orthant translated linearly in
//! `y`), so the quantile curve `y(z)` is convex in probit coordinates. No one
//! Gaussian dominates it over the whole line (the upper tail needs
//! `sigma >= max sigma_i`, the lower one `1/sigma^2 >= sum 1/sigma_i^2`), but
//! on an interval `[z_a, z_b]` the chord through `(z_a, y(z_a))` and
//! `(z_b, y(z_b))` lies above the convex curve: the Gaussian `G` with those two
//! quantiles satisfies `Phi_G(y) <= p(y)` for `y` in `[y_a, y_b]`. For a given
//! sigma the smallest valid mean is `mu*(sigma) = sup (y(z) - sigma z)` over the
//! interval, attained at an end by convexity; the chord is the best line for
//! every level inside the interval at once, so no line search is needed.
//!
//! **The budget.** Outside `[y_a, y_b]` the Gaussian may fall below the max.
//! Consider the modified system `M` in which each max is replaced by
//! `T(Y) = -inf` for `Y < y_a`, `Y` on `[y_a, y_b]`, `y_b` above, and each
//! duration by `min(N, hi)`. `T` is non-decreasing, so `M` is still associated
//! and, by induction over the slots, `P(F^M_j <= y) >= Phi_{G_j}(y)` exactly
//! for all `y`. `M` is never later than the true system, and equals it unless
//! some slot at or before `j` *triggers*: a duration below its `lo`, or a max
//! outside its interval. At the first trigger the two systems still agree on
//! the inputs, so an upper trigger has probability at most
//! `P(max^M > y_b) <= 1 - p(y_b)`, and a lower one at most
//! `P(max < y_a) <= P(S < y_a)` for any path sum `S` of true durations into
//! the max (a *lower path*, tracked per slot as a Gaussian plus the mass of
//! its upper clamps). Hence `P(F_j > t) <= P(G_j > t) + sum of those trigger
//! probabilities over slots up to j`: the charge is a sum over slots, not over
//! paths, so reconvergent paths cost nothing extra.
//!
//! With `eta` the budget per max, `y_b` solves `p(y_b) = 1 - eta` and `y_a` is
//! the `eta` quantile of the best lower path, so each max costs at most about
//! `2 eta`; the charges actually incurred are what is added.
//!
//! **Fast path.** Most maxes have one input far ahead. If the leader's lower
//! path exceeds a level `c` except with probability `a`, and every other input
//! exceeds `c` with probability at most `b_i` (read off its Gaussian in `M`),
//! the max can be replaced by the leader at a charge of `a + sum b_i` (the
//! trigger is "another input is later than the leader"). When that is within
//! `eta` the leader's Gaussian is taken as is: exact, and a few `erfc` calls.
//!
//! **Relative deadlines** `finish(to) - start(from) <= w` correlate their two
//! ends. For any `s`, `P(finish(to) - start(from) > w) <= P(finish(to) > s + w)
//! + P(start(from) < s)`; the first term is bounded as an absolute deadline and
//! the second by the lower path of `start(from)`, and `s` is optimised.
//!
//! **Moments.** `makespan.mean` and `makespan.sd` are upper bounds of the
//! makespan's own mean and standard deviation, read off the same guarantee,
//! not the moments of any one Gaussian (that Gaussian, the chord of the last
//! max, is reported as `dominating_gaussian`). For a makespan `M >= 0`,
//! `E[M] = int_0^inf P(M > t) dt`, and every pass gives
//! `P(M > t) <= 1 - prod Phi_sink(t) + C` for all `t`. The charge `C` alone
//! would make the integral diverge, so a cruder tail closes it: each random
//! duration is at most `max(N_j, lo_j)`, so if no standard deviate exceeds
//! `lambda >= 0` the makespan is at most `B + lambda S`, with `B` the longest
//! path (waits included) of the durations `max(m_j, lo_j)` and `S` the longest
//! path of the sds `s_j`; hence `P(M > B + lambda S) <= n sf(lambda)` by
//! Boole's inequality. The integrand `min(1, n sf, 1 - prod Phi_sink + C)` is
//! non-increasing, so its left Riemann sum on any partition is an upper bound
//! of the integral; the partition is refined where the left and right sums
//! differ most, and beyond its last point the crude tail is integrated in
//! closed form. The passes for the moments run at fixed risks
//! ([`Moments`]), so the moments do not depend on the problem's risk, and the
//! pointwise smallest survival bound is used. By default that is one pass at
//! 0.05, which is the evaluation's own for a problem at that risk.
//!
//! For the spread, `Var M <= E[(M - c)^2]` for every `c`, and
//! `E[(M - c)^2] = int_0^inf 2u (P(M > c + u) + P(M < c - u)) du`. The upper
//! tail is bounded as above; the lower one by the lower paths of the sinks:
//! `M` is at least every sink's finish, which is at least the sum of the true
//! durations and waits along any path into it, so `P(M < y) <=
//! min_sink P(S_sink < y)`. The bound is taken at `c` equal to the mean's
//! upper bound and at the midpoint between it and the makespan of nominal
//! durations (a guess of the mean from below; any centre gives a bound),
//! whichever is smaller.
//!
//! **Cost.** One pass is `O(jobs + precedences)` time (a few `erfc` calls per
//! max on the fast path, a short Newton iteration on the general one) and
//! `O(jobs)` memory (two Gaussians and two lower paths per slot, about 100
//! bytes). An evaluation runs up to two passes for the quantile and the
//! deadlines, and by default reuses them for the moments (two more at a
//! problem's risk other than 0.05), plus `O(FAST_MOMENT_NODES x sinks)` for
//! their integrals; [`Moments::Tight`] runs two for each of the
//! [`MOMENT_RISKS`] and `O(TIGHT_MOMENT_NODES x sinks)`.
//!
//! **Rounding.** The inner loops' normal tails come from
//! [`crate::normal::sf_upper`] and [`crate::normal::log_cdf_lower`], a
//! one-`exp` approximation within 1.25e-7 relative, always rounded in the
//! direction that keeps a bound a bound: survival functions and lower paths'
//! cdfs up, the logarithms of the maxes' cdfs down.
//!
//! References: C. W. Clark (1961) for the max of Gaussians as a statistical
//! timing primitive; J. D. Esary, F. Proschan, D. W. Walkup (1967), "Association
//! of random variables, with applications", Ann. Math. Statist. 38; A. Ehrhard
//! (1983), "Symetrisation dans l'espace de Gauss", Math. Scand. 53, and
//! C. Borell (2003) for its extension to all Borel sets.

use crate::estimate::{Estimate, GaussianSummary, MakespanSummary, QuantilePoint, REPORTED_LEVELS};
use crate::model::Problem;
use crate::normal::{cdf_upper, inverse_sf, log_cdf_lower, pdf, sf, sf_upper};
use crate::timing::{Plan, SlotDeadline};

/// Settings of the Gaussian bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundConfig {
    /// The share of the overall risk that the approximation may spend in total
    /// (the charge). Larger values make each max tighter and leave less of the
    /// risk to the deadlines and to the makespan's level.
    pub budget: f64,
    /// Whether to run the second pass that spreads the budget over the maxes
    /// that need it (tighter, twice the cost; a search may screen without it).
    pub refine: bool,
    /// How the makespan's mean and sd bounds are computed (not used by
    /// [`BoundWorkspace::run`], only by [`estimate`] and [`moment_bounds`]).
    pub moments: Moments,
}

impl Default for BoundConfig {
    fn default() -> Self {
        // Measured by `proficio experiment bound`: 0.05 to 0.8 of the risk all
        // give a mean conservatism within 0.5% of each other, least near 0.2-0.3.
        BoundConfig {
            budget: 0.25,
            refine: true,
            moments: Moments::Fast,
        }
    }
}

/// A Gaussian, by mean and variance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Gaussian {
    /// Mean.
    pub mean: f64,
    /// Variance.
    pub var: f64,
}

impl Gaussian {
    fn constant(value: f64) -> Gaussian {
        Gaussian {
            mean: value,
            var: 0.0,
        }
    }
    /// Standard deviation.
    pub fn sd(&self) -> f64 {
        self.var.sqrt()
    }
    /// `P(G > t)`.
    pub fn survival(&self, t: f64) -> f64 {
        self.tail(t, sf)
    }
    /// An upper bound of `P(G > t)` within [`crate::normal::FAST_SF_ERROR`]
    /// relative of it, at a third of the cost: the bound's miss probabilities.
    fn survival_upper(&self, t: f64) -> f64 {
        self.tail(t, sf_upper)
    }
    /// `P(G > t)` with the standard survival function `standard`.
    #[inline]
    fn tail(&self, t: f64, standard: fn(f64) -> f64) -> f64 {
        let sd = self.sd();
        if sd > 0.0 {
            standard((t - self.mean) / sd)
        } else if t < self.mean {
            1.0
        } else {
            0.0
        }
    }
}

/// A lower path: a sum of true durations and waits along one path into a slot,
/// so that `P(S < y) <= Phi((y - mean) / sd) + clamp_mass`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LowerPath {
    /// Mean of the unclamped sum.
    pub mean: f64,
    /// Variance of the unclamped sum.
    pub var: f64,
    /// Probability that some duration on the path was cut by its `max`.
    pub clamp_mass: f64,
}

impl LowerPath {
    fn constant(value: f64) -> LowerPath {
        LowerPath {
            mean: value,
            var: 0.0,
            clamp_mass: 0.0,
        }
    }
    /// An upper bound of `P(S < y)`.
    pub fn below(&self, y: f64) -> f64 {
        let sd = self.var.sqrt();
        let p = if sd > 0.0 {
            cdf_upper((y - self.mean) / sd)
        } else if y > self.mean {
            1.0
        } else {
            0.0
        };
        (p + self.clamp_mass).min(1.0)
    }
    fn quantile_low(&self, z: f64) -> f64 {
        self.mean + self.var.sqrt() * z
    }
}

/// One input of a max: a finish (or the origin) shifted by its wait.
#[derive(Clone, Copy, Debug)]
struct Input {
    mean: f64,
    sd: f64,
    low: LowerPath,
}

impl Input {
    /// An upper bound of `P(X > c)` for this input's Gaussian.
    fn survival(&self, c: f64) -> f64 {
        if self.sd > 0.0 {
            sf_upper((c - self.mean) / self.sd)
        } else if self.mean > c {
            1.0
        } else {
            0.0
        }
    }
    /// A lower bound of `ln P(X <= y)`, within about 1.3e-7 of it
    /// ([`log_cdf_lower`]): products of cdfs stay valid rounded down.
    fn log_cdf(&self, y: f64) -> f64 {
        if self.sd > 0.0 {
            log_cdf_lower((y - self.mean) / self.sd)
        } else if y >= self.mean {
            0.0
        } else {
            f64::NEG_INFINITY
        }
    }
}

impl Budget {
    fn new(eta: f64) -> Budget {
        Budget {
            general: std::cell::Cell::new(0),
            coarse: false,
            eta,
            z_low: -inverse_sf(eta),
            // A hair inside the level where the survival is `eta`, so that
            // rounding never rejects a level that the tails would accept.
            z_fast: inverse_sf(eta) - 1e-6,
            z_start: std::array::from_fn(|m| inverse_sf(eta / m.max(1) as f64)),
        }
    }
}

/// The per-max budgets, derived once per evaluation.
#[derive(Clone, Debug)]
struct Budget {
    /// How many maxes took the general construction (not the fast path).
    general: std::cell::Cell<usize>,
    /// Whether the pass only counts the maxes that take the general
    /// construction ([`BoundWorkspace::run`]'s first pass): their chords
    /// are then built from a few steering steps and the cheap tails, close
    /// enough to the exact ones for the later maxes to take the same paths,
    /// and its charges are not a bound.
    coarse: bool,
    /// Upper-tail probability allowed per max.
    eta: f64,
    /// `Phi^-1(eta)`, the level of the lower end of a max's interval.
    z_low: f64,
    /// Just below `Phi^-1(1 - eta)`: an input closer than this many of its
    /// sds under a fast-path level has a survival above `eta` there.
    z_fast: f64,
    /// `Phi^-1(1 - eta / m)` for `m` inputs (index `m`), where Newton starts.
    z_start: [f64; 6],
}

/// Levels `(z, Phi(z))` at which the fast path compares the leader's lower
/// path with the other inputs (Phi from 30-digit arithmetic).
const FAST_LEVELS: [(f64, f64); 2] = [
    (-6.0, 9.865_876_450_376_98e-10),
    (-4.0, 3.167_124_183_311_992_3e-5),
];

/// Bounds `max_i X_i`: its Gaussian, its lower path, and the charge incurred.
///
/// Constant inputs (deterministic finishes) are set aside: the max of the
/// Gaussian inputs is bounded first, then raised to the largest constant by
/// [`raise_to_floor`], because an atom at the bottom of a max cannot lie
/// inside a chord's interval (a Gaussian always has mass below it).
fn bound_max(inputs: &[Input], budget: &Budget) -> (Gaussian, LowerPath, f64) {
    debug_assert!(!inputs.is_empty());
    let c_max = inputs
        .iter()
        .filter(|x| x.sd == 0.0)
        .map(|x| x.mean)
        .fold(f64::NEG_INFINITY, f64::max);
    let random = inputs.iter().filter(|x| x.sd > 0.0).count();
    if random == 0 {
        return (Gaussian::constant(c_max), LowerPath::constant(c_max), 0.0);
    }
    let (g, low, charge) = if random == inputs.len() {
        bound_max_random(inputs, budget)
    } else {
        let random_inputs: Vec<Input> = inputs.iter().copied().filter(|x| x.sd > 0.0).collect();
        bound_max_random(&random_inputs, budget)
    };
    if c_max == f64::NEG_INFINITY {
        return (g, low, charge);
    }
    let (g, low, floor_charge) = raise_to_floor(g, low, c_max, budget);
    (g, low, charge + floor_charge)
}

/// Bounds `max(X, c)` for a bounded `X` (Gaussian `g`, lower path `low`) and a
/// constant floor `c`: the modified system keeps `X + delta`, which is never
/// later than the max unless `X + delta < c`, an event of probability at most
/// `P(S < c - delta)` for the lower path `S` (at the first trigger, the
/// modified `X` is at least the true one, which is at least `S`). The shift
/// `delta >= 0` is the smallest that keeps that probability within the budget.
/// The same serves for a duration `max(N, lo)` with its clamp `lo`.
fn raise_to_floor(
    g: Gaussian,
    low: LowerPath,
    floor: f64,
    budget: &Budget,
) -> (Gaussian, LowerPath, f64) {
    let (delta, charge) = floor_shift(&low, floor, budget, || low.below(floor));
    // The constant is itself a lower path; keep whichever is higher at the
    // budget's level.
    let low = if low.quantile_low(budget.z_low) >= floor {
        low
    } else {
        LowerPath::constant(floor)
    };
    (
        Gaussian {
            mean: g.mean + delta,
            var: g.var,
        },
        low,
        charge,
    )
}

/// The shift `delta` and the charge of [`raise_to_floor`], with `below`
/// giving `low.below(floor)` (read only when the floor lies under the lower
/// path's budget level), so that a pass can pass a tail computed once a run.
fn floor_shift(
    low: &LowerPath,
    floor: f64,
    budget: &Budget,
    below: impl FnOnce() -> f64,
) -> (f64, f64) {
    if low.var.sqrt() > 0.0 {
        let level = low.quantile_low(budget.z_low);
        if floor <= level {
            (0.0, below())
        } else {
            (floor - level, (budget.eta + low.clamp_mass).min(1.0))
        }
    } else if floor <= low.mean {
        (0.0, low.clamp_mass)
    } else {
        (floor - low.mean, low.clamp_mass)
    }
}

/// [`bound_max`] for inputs that all have a positive spread.
fn bound_max_random(inputs: &[Input], budget: &Budget) -> (Gaussian, LowerPath, f64) {
    let mut lead = 0;
    for (i, x) in inputs.iter().enumerate() {
        let l = &inputs[lead];
        if x.mean > l.mean || (x.mean == l.mean && x.sd > l.sd) {
            lead = i;
        }
    }
    let leader = inputs[lead];
    let as_leader = || {
        (
            Gaussian {
                mean: leader.mean,
                var: leader.sd * leader.sd,
            },
            leader.low,
        )
    };
    if inputs.len() == 1 {
        let (g, l) = as_leader();
        return (g, l, 0.0);
    }

    // Fast path: the leader is later than every other input except with a
    // probability that fits the budget.
    let low_sd = leader.low.var.sqrt();
    let mut best = f64::INFINITY;
    for (z, below_z) in FAST_LEVELS {
        let (c, below) = if low_sd > 0.0 {
            (leader.low.quantile_low(z), below_z)
        } else {
            (leader.low.mean, 0.0)
        };
        let mut charge = below + leader.low.clamp_mass;
        // A level fails once its charge exceeds the budget, and it does when
        // one input lies below `c` by less than `z_fast` of its sds (its
        // survival there is then above `eta`): neither needs the remaining
        // tails. A level that succeeds sums all of them in the same order, so
        // the charge taken is the same to the bit.
        for (i, x) in inputs.iter().enumerate() {
            if charge > budget.eta {
                break;
            }
            if i != lead {
                if x.sd > 0.0 && c - x.mean < budget.z_fast * x.sd {
                    charge = f64::INFINITY;
                    break;
                }
                charge += x.survival(c);
            }
        }
        best = best.min(charge);
        if best <= budget.eta || low_sd == 0.0 {
            break;
        }
    }
    if best <= budget.eta {
        let (g, l) = as_leader();
        return (g, l, best);
    }
    budget.general.set(budget.general.get() + 1);

    // General case: the chord of the convex quantile curve between y_a and y_b.
    let log_p = |y: f64| inputs.iter().map(|x| x.log_cdf(y)).sum::<f64>();
    let m = inputs.len() as f64;
    let z_start = budget
        .z_start
        .get(inputs.len())
        .copied()
        .unwrap_or_else(|| inverse_sf(budget.eta / m));
    let start = inputs
        .iter()
        .map(|x| x.mean + x.sd * z_start)
        .fold(f64::NEG_INFINITY, f64::max);
    let (y_b, log_pb) = if budget.coarse {
        coarse_upper_level(inputs, budget.eta, start)
    } else {
        upper_level(inputs, budget.eta, start)
    };
    let charge_high = (-log_pb.exp_m1()).clamp(0.0, 1.0);

    // The lower end: the best lower path's eta quantile.
    let mut low_index = 0;
    let mut y_a = f64::NEG_INFINITY;
    for (i, x) in inputs.iter().enumerate() {
        let level = x.low.quantile_low(budget.z_low);
        if level > y_a {
            y_a = level;
            low_index = i;
        }
    }
    let low = inputs[low_index].low;
    let spread = y_b - y_a;
    if spread.is_nan() || spread <= 1e-12 * (1.0 + y_b.abs()) {
        // Degenerate: fall back to the leader shifted to the upper level.
        return (
            Gaussian::constant(y_b),
            low,
            (charge_high + low.below(y_b)).min(1.0),
        );
    }
    let charge_low = low.below(y_a);
    // Probit coordinates rounded down keep the chord valid (each end then lies
    // on or above the max's quantile curve), so the quick quantiles suffice.
    let log_pa = if budget.coarse {
        coarse_log_p(inputs, y_a)
    } else {
        log_p(y_a)
    };
    let z_a = crate::normal::log_quantile_below(log_pa);
    let z_b = crate::normal::upper_quantile_below(charge_high.max(1e-300));
    let sigma = spread / (z_b - z_a);
    let mean = y_b - sigma * z_b;
    (
        Gaussian {
            mean,
            var: sigma * sigma,
        },
        low,
        charge_high + charge_low,
    )
}

/// The tails of a random duration `clamp(N(m, sd^2), lo, hi)` that a pass
/// charges: they depend on the job alone, not on the pass's budget, so a run
/// computes them once for its two passes (two `exp` per job saved).
#[derive(Clone, Copy, Debug, Default)]
struct DurationTails {
    /// `P(N < lo)`, rounded up (as [`LowerPath::below`] gives it).
    below_lo: f64,
    /// `P(N > hi)`, rounded up; 0 without an upper clamp.
    above_hi: f64,
}

/// A random duration's normal draw `N(m, sd^2)` as a lower path of its own.
fn duration_path(m: f64, sd: f64) -> LowerPath {
    LowerPath {
        mean: m,
        var: sd * sd,
        clamp_mass: 0.0,
    }
}

/// Reusable buffers, so that repeated evaluations (as in a search) allocate nothing.
#[derive(Clone, Debug, Default)]
pub struct BoundWorkspace {
    finish: Vec<Gaussian>,
    finish_low: Vec<LowerPath>,
    start_low: Vec<LowerPath>,
    inputs: Vec<Input>,
    /// Per slot, the two tails of its duration that every pass charges the
    /// same way: `P(N < lo)` and `P(N > hi)` rounded up ([`DurationTails`]);
    /// `None` for a duration without spread.
    tails: Vec<Option<DurationTails>>,
    /// The last jobs' finishes, the inputs of the makespan's max.
    sinks: Vec<Input>,
    /// Each deadline's miss probability in the modified system, after
    /// [`BoundWorkspace::run`]; the true one is at most this plus the charge.
    pub p_miss: Vec<f64>,
    /// Each deadline's margin in standard deviations of the modified system:
    /// `(by - mean) / sd` of the job's finish for an absolute deadline, and of
    /// the gap between the two jobs against `within` for a relative one. It
    /// keeps telling how far a deadline is missed where its miss probability
    /// has rounded to 1, which the search needs to find its way to a
    /// schedule that meets it ([`crate::search::objective::shortfall`]).
    pub margin: Vec<f64>,
}

/// The result of one pass of the bound.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoundSummary {
    /// A Gaussian that dominates the makespan on its central range (its mean
    /// and sd are reported; the quantiles come from the exact product over the
    /// last jobs, see [`BoundWorkspace::makespan_quantile`]).
    pub makespan: Gaussian,
    /// Total charge of the pass (every slot and the makespan's max).
    pub charge: f64,
    /// Upper bound of the makespan's `1 - risk` quantile (infinite if the charge
    /// exceeds the risk).
    pub quantile: f64,
}

/// The smallest `t` (to a relative 1e-12) with `prod_i Phi_i(t) >= 1 - tail`,
/// never below it: an upper bound of the `1 - tail` quantile of the max of
/// the Gaussians when they are independent or associated.
fn product_quantile(inputs: &[Input], tail: f64) -> f64 {
    if tail <= 0.0 {
        return f64::INFINITY;
    }
    if tail >= 1.0 {
        return f64::NEG_INFINITY;
    }
    let log_target = (-tail).ln_1p();
    let m = inputs.len() as f64;
    let z = inverse_sf(tail / m);
    // Each factor is at least 1 - tail/m at `hi`, so the product is at least 1 - tail.
    let mut hi = inputs
        .iter()
        .map(|x| x.mean + x.sd * z)
        .fold(f64::NEG_INFINITY, f64::max);
    let (t, log_p_t) = upper_level(inputs, tail, hi);
    if log_p_t >= log_target {
        return t;
    }
    // Newton lands on the root to rounding, often a hair short of it.
    let nudged = t + 1e-9 * (1.0 + t.abs());
    if inputs.iter().map(|x| x.log_cdf(nudged)).sum::<f64>() >= log_target {
        return nudged;
    }
    // Newton stopped a hair short: close the bracket [t, hi] by bisection,
    // keeping the end that satisfies the target.
    let mut lo = t;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        let log_p_mid: f64 = inputs.iter().map(|x| x.log_cdf(mid)).sum();
        if log_p_mid >= log_target {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo <= 1e-9 * (1.0 + hi.abs()) {
            break;
        }
    }
    hi
}

/// Solves `prod_i P(X_i <= y) = 1 - tail` for `y` in the upper tail, starting
/// from `start`, and returns `y` with the exact `ln p(y)` there.
///
/// Newton's method on `ln(-ln p(y)) = ln(-ln(1 - tail))`: in the upper tail
/// `-ln p` is close to a sum of normal survival functions, whose logarithm is
/// nearly quadratic, so the iteration converges in a few steps from either
/// side (plain Newton on `ln p`, which is flat there, crawls). The steps use
/// a cheap approximation of the normal tail; only the final point is
/// evaluated exactly, which is all the callers rely on: any `y` gives a valid
/// chord end or quantile bound once its own `ln p(y)` is known.
///
/// Newton converges quadratically here: for one input of spread `sd` at a
/// standard level `z > 0`, `g = ln sf` has `g''/(2 g') = lambda' / (2 lambda sd)`
/// with the inverse Mills ratio `lambda > z`, `0 < lambda' < 1`, so a step of
/// `e` leaves an error below `e^2 / sd` (for `z` above about 0.8, where every
/// level the callers ask for lies). Once a step is below
/// `sqrt(tolerance * sd_min)` the next one would be below the tolerance, and
/// the loop stops after taking it, which saves the evaluation that only
/// confirmed convergence.
fn upper_level(inputs: &[Input], tail: f64, start: f64) -> (f64, f64) {
    let target = (-(-tail).ln_1p()).ln();
    let (mut sd_max, mut sd_min) = (0.0f64, f64::INFINITY);
    for x in inputs.iter().filter(|x| x.sd > 0.0) {
        sd_max = sd_max.max(x.sd);
        sd_min = sd_min.min(x.sd);
    }
    // The level is needed to a small fraction of the spread, not to rounding.
    let tolerance = 1e-7 * sd_max + 1e-12 * start.abs();
    let settle = (tolerance * sd_min.min(sd_max)).sqrt();
    let mut y = start;
    for _ in 0..30 {
        let (l, slope) = steering(inputs, y);
        if l >= 0.0 || !l.is_finite() || slope.is_nan() || slope <= 0.0 {
            // p(y) = 1 to rounding (far above) or 0 (below a constant): step
            // towards the bulk by the largest spread and try again.
            if l == 0.0 {
                y -= sd_max.max(1e-9);
                continue;
            }
            break;
        }
        let step = ((-l).ln() - target) * l / slope;
        if step.abs() <= tolerance {
            break;
        }
        y -= step;
        if step.abs() <= settle {
            break;
        }
    }
    let log_p = inputs.iter().map(|x| x.log_cdf(y)).sum();
    (y, log_p)
}

/// How many maxes and clamps could take a charge: every slot with two or more
/// inputs, every clamp that is not far out in the tail, and the makespan.
fn candidates(plan: &Plan) -> usize {
    let (means, sds, mins) = (plan.curve_means(), plan.sds(), plan.mins());
    (0..plan.len())
        .map(|s| {
            let clamped = sds[s] > 0.0 && (mins[s] - means[s]) / sds[s] > -7.0;
            usize::from(plan.inputs(s).0.len() >= 2) + usize::from(clamped)
        })
        .sum::<usize>()
        + 1
}

/// [`upper_level`] for a counting pass: two steering steps, and the cheap
/// tails' `ln p` at the point reached.
fn coarse_upper_level(inputs: &[Input], tail: f64, start: f64) -> (f64, f64) {
    let target = (-(-tail).ln_1p()).ln();
    let mut y = start;
    for _ in 0..2 {
        let (l, slope) = steering(inputs, y);
        if !(l < 0.0 && l.is_finite() && slope > 0.0) {
            break;
        }
        y -= ((-l).ln() - target) * l / slope;
    }
    (y, coarse_log_p(inputs, y))
}

/// The cheap tails' `ln p(y)` for a counting pass.
fn coarse_log_p(inputs: &[Input], y: f64) -> f64 {
    steering(inputs, y).0
}

/// `ln p(y)` and `d ln p / dy` from the cheap tails
/// ([`crate::normal::approx_log_cdf_and_ratio`]): what Newton's steps read.
#[inline]
fn steering(inputs: &[Input], y: f64) -> (f64, f64) {
    let mut l = 0.0;
    let mut slope = 0.0;
    for x in inputs {
        if x.sd > 0.0 {
            let (lc, ratio) = crate::normal::approx_log_cdf_and_ratio((y - x.mean) / x.sd);
            l += lc;
            slope += ratio / x.sd;
        } else if y < x.mean {
            l = f64::NEG_INFINITY;
        }
    }
    (l, slope)
}

impl BoundWorkspace {
    /// Runs the bound over `plan` for an overall `risk`.
    ///
    /// The budget `config.budget * risk` is spread over the maxes that need the
    /// general construction. Their number is known only after a pass, so a
    /// first pass spreads it over every slot with two or more inputs (an upper
    /// count), and, if fewer took the general construction, a second pass
    /// spreads it over those. Charges are always the ones actually incurred, so
    /// either pass gives a valid bound; the second is kept only if it stays
    /// within the budget.
    pub fn run(&mut self, plan: &Plan, risk: f64, config: &BoundConfig) -> BoundSummary {
        self.run_inner(plan, risk, config, true)
    }

    /// [`BoundWorkspace::run`]; without `report`, only the slots, the sinks,
    /// the makespan's chord (whose construction counts towards the second
    /// pass's budget) and the charge, what the moment bounds read: no
    /// deadline and no quantile.
    fn run_inner(
        &mut self,
        plan: &Plan,
        risk: f64,
        config: &BoundConfig,
        report: bool,
    ) -> BoundSummary {
        let budget_total = config.budget * risk;
        let candidates = candidates(plan);
        self.prepare(plan);
        let eta_first = budget_total / (2.0 * candidates as f64);
        if !config.refine {
            let (charge, makespan) = self.pass(plan, &Budget::new(eta_first));
            return self.summarise(plan, risk, charge, makespan, report);
        }
        // The first pass only counts the maxes that need the general
        // construction, so it builds their chords coarsely; the count is
        // the exact pass's wherever every later max takes the same path (a
        // test checks it on generated problems), and any count gives a valid
        // bound, because the pass kept is exact and within the budget.
        let mut first = Budget::new(eta_first);
        first.coarse = true;
        self.pass(plan, &first);
        let general = first.general.get() + 1;
        if general < candidates {
            let second = Budget::new(budget_total / (2.0 * general as f64));
            let (tighter, makespan) = self.pass(plan, &second);
            if tighter <= budget_total {
                return self.summarise(plan, risk, tighter, makespan, report);
            }
        }
        let (charge, makespan) = self.pass(plan, &Budget::new(eta_first));
        self.summarise(plan, risk, charge, makespan, report)
    }

    /// The per-slot duration tails of `plan` ([`DurationTails`]), which
    /// [`BoundWorkspace::pass`] reads: `None` where the duration has no
    /// spread (a clamp with `lo == hi` makes it the constant `lo`, a job
    /// already done when re-planning a round).
    fn prepare(&mut self, plan: &Plan) {
        let (means, sds, mins, maxs) = (plan.curve_means(), plan.sds(), plan.mins(), plan.maxs());
        self.tails.clear();
        self.tails.extend((0..plan.len()).map(|s| {
            let (m, sd, lo, hi) = (means[s], sds[s], mins[s], maxs[s]);
            (sd > 0.0 && m.is_finite() && lo < hi).then(|| DurationTails {
                below_lo: duration_path(m, sd).below(lo),
                above_hi: if hi.is_finite() {
                    sf_upper((hi - m) / sd)
                } else {
                    0.0
                },
            })
        }));
    }

    /// One topological pass with a fixed per-max budget: every slot's finish
    /// and the sinks, with the pass's charge and the makespan's chord.
    fn pass(&mut self, plan: &Plan, budget: &Budget) -> (f64, Gaussian) {
        let n = plan.len();
        self.finish.clear();
        self.finish_low.clear();
        self.start_low.clear();
        // One allocation each for a new workspace, not a doubling per power of two.
        self.finish.reserve(n);
        self.finish_low.reserve(n);
        self.start_low.reserve(n);
        let (means, sds, mins, maxs) = (plan.curve_means(), plan.sds(), plan.mins(), plan.maxs());
        let mut charge = 0.0;
        for s in 0..n {
            self.inputs.clear();
            let (slots, waits) = plan.inputs(s);
            for (&p, &w) in slots.iter().zip(waits) {
                self.inputs.push(self.input(p as usize, w));
            }
            // Durations are never negative, so the origin (time 0) only matters
            // for a job with no other input.
            let (mut g, mut low) = if self.inputs.is_empty() {
                (Gaussian::constant(0.0), LowerPath::constant(0.0))
            } else {
                let (g, low, c) = bound_max(&self.inputs, budget);
                charge += c;
                (g, low)
            };
            self.start_low.push(low);
            let (m, sd, lo, hi) = (means[s], sds[s], mins[s], maxs[s]);
            // Without spread (`prepare`) the duration is a constant: no charge.
            if let Some(tails) = self.tails[s] {
                // The duration is at most max(N, lo) (the upper clamp only
                // shortens it): N itself, charged with the clamped mass when
                // that is small, else N shifted just enough (`floor_shift`
                // for the path `N` itself, with its tail computed once a run).
                let (delta, c) = floor_shift(&duration_path(m, sd), lo, budget, || tails.below_lo);
                charge += c;
                g.mean += m + delta;
                g.var += sd * sd;
                low.mean += m;
                low.var += sd * sd;
                if hi.is_finite() {
                    low.clamp_mass += tails.above_hi;
                }
            } else {
                let d = m.clamp(lo, hi);
                g.mean += d;
                low.mean += d;
            }
            self.finish.push(g);
            self.finish_low.push(low);
        }

        // The makespan is the max over the last jobs. Its quantiles need no
        // Gaussian: by association, P(makespan <= t) >= prod of the sinks' cdfs
        // in the modified system, exactly. The chord Gaussian is kept only to
        // report a mean and a spread, and costs no charge.
        self.sinks.clear();
        for &s in plan.sinks() {
            let sink = self.input(s as usize, 0.0);
            self.sinks.push(sink);
        }
        let makespan = if plan.is_empty() {
            Gaussian::constant(0.0)
        } else {
            bound_max(&self.sinks, budget).0
        };
        (charge, makespan)
    }

    /// The summary of the pass that filled the workspace; with `report`, each
    /// deadline's miss probability and the makespan's quantile too.
    fn summarise(
        &mut self,
        plan: &Plan,
        risk: f64,
        charge: f64,
        makespan: Gaussian,
        report: bool,
    ) -> BoundSummary {
        if !report {
            return BoundSummary {
                makespan,
                charge,
                quantile: f64::NAN,
            };
        }

        // Each deadline's miss probability in the modified system; the charge is
        // common to all of them (one union of trigger events) and is added once.
        self.p_miss.clear();
        self.margin.clear();
        for deadline in plan.deadlines() {
            let (p, margin) = match *deadline {
                SlotDeadline::Absolute { slot, by } => {
                    let finish = self.finish[slot as usize];
                    (
                        finish.survival_upper(by),
                        standardised(by - finish.mean, finish.var),
                    )
                }
                SlotDeadline::Relative { from, to, within } => {
                    let (finish, start) = (self.finish[to as usize], self.start_low[from as usize]);
                    (
                        self.relative_miss(from as usize, to as usize, within),
                        standardised(within - (finish.mean - start.mean), finish.var + start.var),
                    )
                }
            };
            self.p_miss.push(p.min(1.0));
            self.margin.push(margin);
        }
        BoundSummary {
            makespan,
            charge,
            quantile: self.makespan_quantile(1.0 - risk, charge),
        }
    }

    /// Upper bound of the makespan's quantile at level `p`, given the charge
    /// of the pass that filled the workspace: `P(makespan > t) <= 1 - prod
    /// Phi_sink(t) + charge`, so the level read is `1 - (1 - p - charge)`.
    pub fn makespan_quantile(&self, p: f64, charge: f64) -> f64 {
        if self.sinks.is_empty() {
            return 0.0;
        }
        product_quantile(&self.sinks, 1.0 - p - charge)
    }

    /// The finish Gaussian and lower path of a slot after [`BoundWorkspace::run`].
    pub fn finish_of(&self, slot: usize) -> (Gaussian, LowerPath) {
        (self.finish[slot], self.finish_low[slot])
    }

    fn input(&self, slot: usize, wait: f64) -> Input {
        let f = self.finish[slot];
        let mut low = self.finish_low[slot];
        low.mean += wait;
        Input {
            mean: f.mean + wait,
            sd: f.sd(),
            low,
        }
    }

    /// `min over s of P(finish(to) > s + within) + P(start(from) < s)` (the
    /// first term in the modified system, before the common charge), by
    /// golden-section search on `s` (the sum is unimodal in practice; any `s`
    /// gives a valid bound, so an imperfect search only loosens it).
    fn relative_miss(&self, from: usize, to: usize, within: f64) -> f64 {
        let finish = self.finish[to];
        let start = self.start_low[from];
        let total = |s: f64| finish.survival_upper(s + within) + start.below(s);
        let sd = start.var.sqrt();
        if sd == 0.0 {
            return total(start.mean);
        }
        let (mut a, mut b) = (start.mean - 40.0 * sd, start.mean + 2.0 * sd);
        let ratio = 0.618_033_988_749_894_8;
        let mut c = b - ratio * (b - a);
        let mut d = a + ratio * (b - a);
        let (mut fc, mut fd) = (total(c), total(d));
        for _ in 0..60 {
            if fc <= fd {
                b = d;
                d = c;
                fd = fc;
                c = b - ratio * (b - a);
                fc = total(c);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + ratio * (b - a);
                fd = total(d);
            }
        }
        fc.min(fd).min(total(start.mean))
    }
}

/// `slack / sqrt(var)`; a sure slack (no variance) counts a second as a
/// standard deviation of one millisecond, so that it still orders schedules.
fn standardised(slack: f64, var: f64) -> f64 {
    slack / var.sqrt().max(1e-3)
}

/// The overall risks of the passes that bound the makespan's moments with
/// [`Moments::Tight`] (see the module documentation): large ones, whose
/// short chords are tight in the bulk, and small ones, whose charges barely
/// add to the far tail. Measured on generated problems of 25 to 400 jobs,
/// adding 0.3 and 0.05 to 1e-3 and 1e-9 tightens the mean's bound from
/// +1.4% to +5.7% down to +0.6% to +3.1% of the Monte Carlo mean; finer sets
/// gain under 0.1%.
pub const MOMENT_RISKS: [f64; 4] = [0.3, 0.05, 1e-3, 1e-9];

/// The pass of [`Moments::Fast`]: the problems' usual risk, whose pass is the
/// evaluation's own at that risk (so that it costs nothing there). Measured
/// on generated problems of 25 to 400 jobs (4 seeds each, Monte Carlo with
/// 50,000 samples), its mean bound is +0.7% to +4.7% above the Monte Carlo
/// mean on 64 grid points, against +0.4% to +4.3% with a second pass at 1e-3
/// (which costs about half the evaluation again) and +0.3% to +3.6% with
/// [`MOMENT_RISKS`]; the default's 32 points add 0.1 to 0.3 points of per
/// cent ([`FAST_MOMENT_NODES`]).
pub const FAST_MOMENT_RISKS: [f64; 1] = [0.05];

/// How the makespan's moment bounds are computed. Both are upper bounds of the
/// makespan's mean and sd, the same at every risk of the problem.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Moments {
    /// Passes at [`FAST_MOMENT_RISKS`] (the one at 0.05 is the evaluation's
    /// own pass when the problem's risk is 0.05) on [`FAST_MOMENT_NODES`]
    /// adaptive grid points: about one pass of the bound in all.
    #[default]
    Fast,
    /// Refined passes at all [`MOMENT_RISKS`] on [`TIGHT_MOMENT_NODES`]
    /// points: tighter by a few tenths of a per cent of the mean and a
    /// quarter to two fifths of the sd, at tens of times the cost (2.9 ms against
    /// 46 us at 100 jobs x 3 agents).
    Tight,
}

/// Grid points of each moment integral with [`Moments::Fast`]: 8 evenly
/// spaced per segment, the rest where the Riemann sums' gap is widest
/// (`adaptive_nodes`). Against 64 points (16 evenly spaced per segment),
/// measured on the generated problems of [`FAST_MOMENT_RISKS`] with
/// earliest-deadline-first schedules and on the LEGO cell, the mean's bound
/// rises by 0.1 to 0.3 points of per cent of the Monte Carlo mean (to +0.6% to
/// +4.8% above it) and the sd's by 4% to 9% (to 1.55 to 9.4 times the Monte
/// Carlo sd), and the whole default evaluation at 100 jobs x 3 agents takes
/// about 46 us instead of 55 us: the moments were a third of it.
pub const FAST_MOMENT_NODES: usize = 32;

/// Grid points of the moment integrals with [`Moments::Tight`].
pub const TIGHT_MOMENT_NODES: usize = 4096;

/// Evenly spaced grid points per segment before the adaptive ones:
/// [`Moments::Fast`] spends a quarter of its points on them, so that most go
/// where the integrand falls fastest.
const fn initial_nodes(moments: Moments) -> usize {
    match moments {
        Moments::Fast => 8,
        Moments::Tight => 16,
    }
}

/// The survival bound of one pass: `P(M > t) <= 1 - prod Phi_sink(t) + charge`.
struct PassTail {
    sinks: Vec<Input>,
    charge: f64,
}

impl PassTail {
    /// An upper bound of `1 - prod_i Phi_i(t)` plus the charge, from upper
    /// bounds `q_i` of each sink's survival: `prod Phi_i >= prod (1 - q_i)`,
    /// and Boole's `sum q_i` where the difference from 1 cancels. The product
    /// is rounded by at most one unit per factor, which is added back.
    fn survival(&self, t: f64) -> f64 {
        let (mut product, mut sum) = (1.0, 0.0);
        for sink in &self.sinks {
            let q = sink.survival(t);
            product *= 1.0 - q;
            sum += q;
        }
        let rounding = (self.sinks.len() + 1) as f64 * f64::EPSILON;
        (1.0 - product + rounding).min(sum) + self.charge
    }
}

/// The points of a partition of `[a, b]` with the values of `f` there,
/// refined where a monotone `f` may lose the most to a one-sided Riemann
/// sum: each cell's gap `|f(left) - f(right)| * width` bounds what its sum
/// can exceed the integral by, and the widest gap is halved until `nodes`
/// points are spent. Any partition gives a valid bound; this one keeps the
/// slack small with few evaluations of `f`.
fn adaptive_nodes(
    breaks: &[f64],
    initial: usize,
    nodes: usize,
    mut f: impl FnMut(f64) -> f64,
) -> Vec<(f64, f64)> {
    use std::collections::BinaryHeap;
    let mut points: Vec<(f64, f64)> = Vec::with_capacity(nodes + breaks.len() * initial);
    for pair in breaks.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        // An empty (or NaN) segment adds no point.
        if b.partial_cmp(&a) != Some(std::cmp::Ordering::Greater) {
            continue;
        }
        for k in 0..initial {
            let t = a + (b - a) * k as f64 / initial as f64;
            points.push((t, f(t)));
        }
    }
    let end = *breaks.last().expect("at least one break");
    points.push((end, f(end)));
    points.dedup_by(|x, y| x.0 == y.0);
    // Cells as (left, right) indices into `points`; a heap keyed by the gap
    // (non-negative floats order as their bits).
    let gap = |l: (f64, f64), r: (f64, f64)| ((l.1 - r.1).abs() * (r.0 - l.0)).to_bits();
    let mut heap: BinaryHeap<(u64, usize, usize)> = (1..points.len())
        .map(|i| (gap(points[i - 1], points[i]), i - 1, i))
        .collect();
    while points.len() < nodes {
        let Some((g, l, r)) = heap.pop() else { break };
        if g == 0 {
            break;
        }
        let t = 0.5 * (points[l].0 + points[r].0);
        if !(t > points[l].0 && t < points[r].0) {
            continue;
        }
        let m = points.len();
        points.push((t, f(t)));
        heap.push((gap(points[l], points[m]), l, m));
        heap.push((gap(points[m], points[r]), m, r));
    }
    points.sort_by(|x, y| x.0.total_cmp(&y.0));
    points
}

/// The crude tail `P(M > t) <= n sf((t - b) / s)` (or `M <= b` when `n = 0`),
/// and the makespan of nominal durations (each curve mean clamped to its
/// job's bounds), a guess of the mean from below for the spread's centre.
#[derive(Clone, Copy, Debug)]
struct HardTail {
    n: f64,
    b: f64,
    s: f64,
    nominal: f64,
}

impl HardTail {
    /// `b` is the longest path (waits included) with each random duration at
    /// `max(m, lo)` and `s` the longest path of the sds (no waits): if no
    /// standard deviate exceeds `lambda >= 0`, every duration is at most
    /// `max(m, lo) + lambda sd`, so the makespan is at most `b + lambda s`.
    fn new(plan: &Plan) -> HardTail {
        let (means, sds, mins, maxs) = (plan.curve_means(), plan.sds(), plan.mins(), plan.maxs());
        let n = plan.len();
        let (mut high, mut spread, mut nominal) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut tail = HardTail {
            n: 0.0,
            b: 0.0,
            s: 0.0,
            nominal: 0.0,
        };
        for slot in 0..n {
            let (inputs, waits) = plan.inputs(slot);
            let (mut h, mut d, mut e) = (0.0f64, 0.0f64, 0.0f64);
            for (&p, &w) in inputs.iter().zip(waits) {
                let p = p as usize;
                h = h.max(high[p] + w);
                d = d.max(spread[p]);
                e = e.max(nominal[p] + w);
            }
            let (m, sd, lo, hi) = (means[slot], sds[slot], mins[slot], maxs[slot]);
            if sd > 0.0 && m.is_finite() && lo < hi {
                tail.n += 1.0;
                h += m.max(lo);
                d += sd;
                e += m.clamp(lo, hi);
            } else {
                h += m.clamp(lo, hi);
                e += m.clamp(lo, hi);
            }
            (high[slot], spread[slot], nominal[slot]) = (h, d, e);
        }
        for &sink in plan.sinks() {
            let sink = sink as usize;
            tail.b = tail.b.max(high[sink]);
            tail.s = tail.s.max(spread[sink]);
            tail.nominal = tail.nominal.max(nominal[sink]);
        }
        tail
    }

    /// An upper bound of `P(M > t)`.
    fn survival(&self, t: f64) -> f64 {
        if self.n == 0.0 {
            return if t >= self.b { 0.0 } else { 1.0 };
        }
        if t <= self.b {
            1.0
        } else {
            (self.n * sf_upper((t - self.b) / self.s)).min(1.0)
        }
    }

    /// Where the crude tail falls to `p`.
    fn level(&self, p: f64) -> f64 {
        if self.n == 0.0 {
            self.b
        } else {
            self.b + self.s * inverse_sf((p / self.n).min(0.5))
        }
    }

    /// `int_t^inf survival` and `int_t^inf 2 (x - c) survival(x) dx`, for `t`
    /// at or above [`HardTail::level`] of 1/2 (where the bound is below 1).
    fn integrals(&self, t: f64, c: f64) -> (f64, f64) {
        if self.n == 0.0 {
            return (0.0, 0.0);
        }
        let z = (t - self.b) / self.s;
        let (phi, q) = (pdf(z), sf(z));
        // int_z^inf sf = phi - z sf; int_z^inf x sf(x) dx = ((1 - z^2) sf + z phi) / 2.
        let first = phi - z * q;
        let second = 0.5 * ((1.0 - z * z) * q + z * phi);
        let mean = self.n * self.s * first;
        let square = 2.0 * self.n * self.s * ((self.b - c) * first + self.s * second);
        (mean, square.max(0.0))
    }
}

/// Upper bounds of the makespan's mean and standard deviation (see the
/// module documentation), computed as `config.moments` says.
pub fn moment_bounds(plan: &Plan, config: &BoundConfig) -> (f64, f64) {
    moments_with(plan, config, None)
}

/// [`moment_bounds`], taking the pass of a workspace that has just run at
/// `risk` with `config` (and its `charge`) where a moment pass would repeat it.
fn moments_with(
    plan: &Plan,
    config: &BoundConfig,
    done: Option<(&BoundWorkspace, f64, f64)>,
) -> (f64, f64) {
    if plan.is_empty() {
        return (0.0, 0.0);
    }
    let hard = HardTail::new(plan);
    if !(hard.b.is_finite() && hard.s.is_finite()) {
        return (f64::INFINITY, f64::INFINITY);
    }
    let (risks, nodes): (&[f64], usize) = match config.moments {
        Moments::Fast => (&FAST_MOMENT_RISKS, FAST_MOMENT_NODES),
        Moments::Tight => (&MOMENT_RISKS, TIGHT_MOMENT_NODES),
    };
    let mut workspace = BoundWorkspace::default();
    let mut passes = Vec::with_capacity(risks.len());
    let mut lower_paths = Vec::new();
    for (k, &risk) in risks.iter().enumerate() {
        let reused = done.filter(|&(_, done_risk, _)| done_risk.to_bits() == risk.to_bits());
        let (source, charge) = match reused {
            Some((main, _, charge)) => (main, charge),
            None => {
                let summary = workspace.run_inner(plan, risk, config, false);
                (&workspace, summary.charge)
            }
        };
        passes.push(PassTail {
            sinks: source.sinks.clone(),
            charge,
        });
        if k + 1 == risks.len() {
            lower_paths = plan
                .sinks()
                .iter()
                .map(|&s| source.finish_low[s as usize])
                .collect();
        }
    }
    let survival = |t: f64| {
        passes
            .iter()
            .fold(hard.survival(t), |s, pass| {
                // A pass's bound is at least its charge: it cannot lower a
                // smaller value, so its sinks need not be read.
                if pass.charge >= s {
                    s
                } else {
                    s.min(pass.survival(t))
                }
            })
            .clamp(0.0, 1.0)
    };
    let below = |y: f64| {
        if y <= 0.0 {
            return 0.0;
        }
        lower_paths.iter().map(|l| l.below(y)).fold(1.0, f64::min)
    };

    // Where the integrands leave 1 and where they become negligible.
    let last = &passes[passes.len() - 1];
    // Below every pass's level 1e-15 (where one sink's cdf is 1e-15, so the
    // product is at most that) the bound is 1 to that much; bounding it by 1
    // there costs nothing measurable.
    let start = passes
        .iter()
        .map(|pass| {
            pass.sinks
                .iter()
                .map(|x| x.mean - 7.941 * x.sd)
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .fold(f64::INFINITY, f64::min)
        .max(0.0);
    let start = if survival(start) >= 1.0 - 1e-9 {
        start
    } else {
        0.0
    };
    let hard_end = hard
        .level(1e-300_f64.max(last.charge * 1e-3))
        .max(hard.level(0.5));
    let bulk_end = product_quantile(&last.sinks, 1e-12)
        .min(hard_end)
        .max(start);
    // The survival bound on a partition of [start, hard_end], most points in
    // the bulk; on each cell it is at most its value at the left end.
    let initial = initial_nodes(config.moments);
    let upper = adaptive_nodes(&[start, bulk_end, hard_end], initial, nodes, survival);

    // The mean: 1 on [0, start], the left sum, the crude tail's integral.
    let mut mean = start;
    for cell in upper.windows(2) {
        mean += cell[0].1 * (cell[1].0 - cell[0].0);
    }
    mean += hard.integrals(hard_end, 0.0).0;

    // The spread about `c`: above `c` from the survival bound (on each cell
    // `2 (t - c)` is at most its value at the right end); below it from the
    // lower paths, whose bound rises with `y` (at most its value at a cell's
    // right end, against `2 (c - y)` at its left end), with everything under
    // `floor` bounded at once.
    // Any centre gives a bound; the mean lies between the nominal makespan
    // (about) and its bound.
    let nominal = hard.nominal.min(mean);
    let centres = [mean, 0.5 * (mean + nominal)];
    let floor = lower_paths
        .iter()
        .map(|l| l.mean - 12.0 * l.var.sqrt())
        .fold(0.0, f64::max)
        .min(nominal);
    let lower = adaptive_nodes(&[floor, mean], initial, nodes, below);
    let second_moment = |c: f64| {
        let mut total = (start - c).max(0.0).powi(2);
        for cell in upper.windows(2) {
            let ((a, s), b) = (cell[0], cell[1].0);
            if b > c {
                total += 2.0 * (b - c) * s * (b - a.max(c));
            }
        }
        total += hard.integrals(hard_end.max(c), c).1;
        total += c * c * below(floor.min(c));
        for cell in lower.windows(2) {
            let (a, (b, p)) = (cell[0].0, cell[1]);
            if a < c {
                total += 2.0 * (c - a) * p * (b.min(c) - a);
            }
        }
        total
    };
    let variance = centres
        .iter()
        .map(|&c| second_moment(c))
        .fold(f64::INFINITY, f64::min);
    (mean, variance.max(0.0).sqrt())
}

/// Runs the bound and reports it as an [`Estimate`].
pub fn estimate(problem: &Problem, plan: &Plan, config: &BoundConfig) -> Estimate {
    let mut workspace = BoundWorkspace::default();
    let summary = workspace.run(plan, problem.risk(), config);
    let p_miss: Vec<f64> = workspace
        .p_miss
        .iter()
        .map(|p| (p + summary.charge).min(1.0))
        .collect();
    let p_all_met = (1.0 - summary.charge - workspace.p_miss.iter().sum::<f64>()).clamp(0.0, 1.0);
    let quantiles = REPORTED_LEVELS
        .iter()
        .map(|&p| QuantilePoint {
            p,
            // The pass already read the quantile at the problem's own level.
            makespan: if p.to_bits() == (1.0 - problem.risk()).to_bits() {
                summary.quantile
            } else {
                workspace.makespan_quantile(p, summary.charge)
            },
        })
        .collect();
    let (mean, sd) = moments_with(
        plan,
        config,
        Some((&workspace, problem.risk(), summary.charge)),
    );
    Estimate {
        makespan: MakespanSummary::new(mean, sd, summary.quantile),
        p_miss,
        p_all_met: Some(p_all_met),
        quantiles,
        samples: None,
        seed: None,
        charge: summary.charge,
        dominating_gaussian: Some(GaussianSummary {
            mean: summary.makespan.mean,
            sd: summary.makespan.sd(),
        }),
        resolution: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(mean: f64, sd: f64) -> Input {
        Input {
            mean,
            sd,
            low: LowerPath {
                mean,
                var: sd * sd,
                clamp_mass: 0.0,
            },
        }
    }

    fn budget(eta: f64) -> Budget {
        Budget::new(eta)
    }

    /// `Phi_G(y) <= prod Phi_i(y)` wherever the product lies in
    /// `[eta, 1 - eta]` (checked on a fine grid), and the charge is within `2 eta`.
    fn check_dominates(inputs: &[Input], eta: f64) {
        let (g, _, charge) = bound_max(inputs, &budget(eta));
        assert!(
            charge <= 2.0 * eta * (1.0 + 1e-9),
            "charge {charge} > 2 eta"
        );
        let lo = inputs
            .iter()
            .map(|x| x.mean - 10.0 * x.sd)
            .fold(f64::INFINITY, f64::min);
        let hi = inputs
            .iter()
            .map(|x| x.mean + 10.0 * x.sd)
            .fold(f64::NEG_INFINITY, f64::max);
        let mut checked = 0;
        for k in 0..=20_000 {
            let y = lo + (hi - lo) * k as f64 / 20_000.0;
            // The truth, from the exact cdf (the bound's own is rounded down).
            let p: f64 = inputs
                .iter()
                .map(|x| match x.sd > 0.0 {
                    true => crate::normal::log_cdf((y - x.mean) / x.sd),
                    false => x.log_cdf(y),
                })
                .sum::<f64>()
                .exp();
            if p < eta || p > 1.0 - eta {
                continue;
            }
            let pg = 1.0 - g.survival(y);
            assert!(
                pg <= p * (1.0 + 1e-9) + 1e-15,
                "at y = {y}: Phi_G = {pg} > {p}"
            );
            checked += 1;
        }
        assert!(checked > 1000, "only {checked} points in range");
    }

    #[test]
    fn the_counting_pass_counts_the_general_maxes_of_the_exact_one() {
        // The refined run takes its second budget from the counting pass; on
        // these problems the count is the exact first pass's, so the run's
        // result is the one the exact first pass would give.
        let mut workspace = BoundWorkspace::default();
        for (jobs, agents) in [(25, 3), (50, 3), (100, 3), (400, 5), (1000, 10)] {
            for seed in 1..=8 {
                let problem = crate::generate::generated_problem(jobs, agents, seed);
                let schedule = crate::search::greedy::earliest_deadline_first(&problem);
                let plan = Plan::new(&problem, &schedule);
                let eta = BoundConfig::default().budget * problem.risk()
                    / (2.0 * candidates(&plan) as f64);
                let exact = Budget::new(eta);
                workspace.prepare(&plan);
                workspace.pass(&plan, &exact);
                let mut coarse = Budget::new(eta);
                coarse.coarse = true;
                workspace.pass(&plan, &coarse);
                assert_eq!(
                    coarse.general.get(),
                    exact.general.get(),
                    "{jobs} x {agents}, seed {seed}"
                );
            }
        }
    }

    #[test]
    fn the_bound_of_a_max_of_two_dominates_the_product() {
        check_dominates(&[input(0.0, 1.0), input(0.0, 1.0)], 1e-4);
        check_dominates(&[input(10.0, 3.0), input(11.0, 1.0)], 1e-5);
        check_dominates(&[input(100.0, 20.0), input(130.0, 2.0)], 1e-6);
    }

    #[test]
    fn the_bound_of_a_max_of_ten_dominates_the_product() {
        let inputs: Vec<Input> = (0..10)
            .map(|i| input(50.0 + 3.0 * i as f64, 2.0 + (i % 4) as f64))
            .collect();
        check_dominates(&inputs, 1e-4);
        let equal: Vec<Input> = (0..10).map(|_| input(0.0, 1.0)).collect();
        check_dominates(&equal, 1e-6);
    }

    #[test]
    fn a_max_with_a_constant_input_dominates_the_product() {
        check_dominates(&[input(0.0, 1.0), input(0.5, 0.0)], 1e-5);
    }

    #[test]
    fn the_fast_path_levels_are_exact() {
        for (z, p) in FAST_LEVELS {
            assert!(((crate::normal::cdf(z) - p) / p).abs() < 1e-14);
        }
    }

    #[test]
    fn a_far_leader_passes_through_exactly() {
        let (g, _, charge) = bound_max(&[input(100.0, 5.0), input(10.0, 5.0)], &budget(1e-6));
        assert_eq!(g.mean, 100.0);
        assert_eq!(g.var, 25.0);
        assert!(charge < 2e-9, "{charge}");
    }

    #[test]
    fn two_equal_inputs_give_the_chord_through_the_two_trigger_levels() {
        // max of two iid N(0,1). The lower end is one input's eta quantile, where
        // the product is eta^2; the upper end is where the product is 1 - eta.
        // The bound is the Gaussian through those two quantiles of the max.
        use crate::normal::inverse_cdf;
        let eta = 1e-5;
        let (g, _, charge) = bound_max(&[input(0.0, 1.0), input(0.0, 1.0)], &budget(eta));
        let (y_a, z_a) = (inverse_cdf(eta), inverse_cdf(eta * eta));
        let (y_b, z_b) = (inverse_cdf((1.0 - eta).sqrt()), inverse_cdf(1.0 - eta));
        let sigma = (y_b - y_a) / (z_b - z_a);
        // The upper level is found to within 0.3% of eta (Newton on a cheap
        // approximation), which moves the chord by a few 1e-5.
        assert!(
            (g.sd() - sigma).abs() < 1e-4 * sigma,
            "{} vs {sigma}",
            g.sd()
        );
        assert!((g.mean - (y_b - sigma * z_b)).abs() < 1e-4, "{}", g.mean);
        assert!((charge - 2.0 * eta).abs() < 5e-3 * eta, "{charge}");
        // And it is above the exact 0.95 quantile of the max, read at 0.95 + charge.
        let exact = inverse_cdf(0.95f64.sqrt());
        assert!(g.mean + g.sd() * inverse_sf(0.05 - charge) >= exact);
    }
}
