//! Distributions on a uniform time grid: the numerical reference
//! (`--method quadrature`) and a rigorous upper bound (`--method grid-bound`).
//!
//! Both walk the plan's slots once in topological order and keep, for every
//! finish time, its cumulative distribution function on the grid points
//! `t = k h` (`k` an integer, `h` the *step*). A node stores its cdf only on a
//! window of cells `[lo, hi)`; below the window the cdf is a constant `below`
//! (0 for finish times) and from `hi` on a constant `top` (`1 - top` is an
//! explicit mass at `+infinity`, used by the bound). Cells where the cdf is
//! within `1e-16` of `below`, or within `3.6e-15` (sixteen rounding units at
//! 1) of `top`, are trimmed after every operation.
//!
//! * **Max.** A start is the max of the agent's previous finish and the
//!   precedences' releases `finish(before) + wait`. Inputs are treated as
//!   independent, so the cdf of the max is the product of the inputs' cdfs; a
//!   wait shifts an input's cdf by a whole number of cells. A job with no
//!   input starts at 0 exactly.
//! * **Sum.** A finish is its start plus an independent duration
//!   `clamp(N(mean, sd^2), min, max)`. The duration is discretised on the same
//!   grid (a *kernel*: its normal part cut at `mean +- 9 sd`, and the atoms at
//!   `min` and `max`), and the finish's cdf is the direct convolution of the
//!   start's cdf with the kernel's probability masses.
//!
//! The makespan is the max of the sinks' finishes (product of their cdfs).
//!
//! # Quadrature ([`estimate_quadrature`])
//!
//! The exact distributions *of the independence model* (every max's inputs
//! independent), up to the discretisation: the duration's normal mass in the
//! cell `((k - 1/2) h, (k + 1/2) h]` goes to `k h`, an atom (the clamp at `min`
//! or `max`, or a deterministic duration) is split between its two
//! neighbouring grid points so as to keep its mean, and waits are rounded to
//! the nearest multiple of `h`. A grid value `cdf(k)` therefore stands for the
//! continuous cdf at `(k + 1/2) h`, and quantiles and deadline probabilities
//! interpolate linearly between those points. The error is `O(h^2)`: halving
//! the step moves quantiles by far less than 0.1% (see the tests). The
//! independence model is itself an approximation of the true model: finish
//! times are associated, so it overstates every max (a conservative error,
//! zero when no two inputs of a max share a predecessor).
//!
//! # Grid bound ([`estimate_grid_bound`])
//!
//! The same grid with every probability mass rounded **up**: the duration's
//! mass in `((k - 1) h, k h]` goes to `k h` (atoms to the grid point at or above
//! them, the normal's lower tail beyond `-9 sd` to the kernel's first point),
//! waits are rounded up to a multiple of `h`. Every discretised variable is
//! then stochastically larger than its continuous counterpart (pathwise, under
//! the coupling `D -> h ceil(D / h)`). Finish times are non-decreasing
//! functions of independent durations, hence associated (Esary, Proschan and
//! Walkup 1967), so `P(max_i X_i <= t) >= prod_i P(X_i <= t)`: by induction
//! over the slots each computed cdf is at most the true one at every grid
//! point. Mass that the computation would otherwise drop is put at
//! `+infinity` (the normal's upper tail beyond `+9 sd` when that is below
//! `max`, and the trimmed upper tail of every node); it propagates (`1 -
//! prod (1 - p_i)` through a max, `1 - (1 - p_s)(1 - p_d)` through a sum) and
//! counts as a miss everywhere. Trimming a lower tail (setting a cdf below
//! `1e-16` to 0) only makes a variable larger and is allowed. Hence:
//!
//! * the reported quantile at level `q` is the smallest grid point `k h` with
//!   `cdf(k) >= q` (not interpolated; `+infinity` if the `+infinity` mass keeps
//!   the cdf below `q`), an upper bound of the true quantile;
//! * an absolute deadline's `p_miss = 1 - cdf(floor(by / h))` is an upper bound;
//! * `p_all_met` is Boole's `max(0, 1 - sum p_miss)`.
//!
//! Floating-point rounding (of order `1e-16` relative per operation) is not
//! tracked; everything else is rigorous.
//!
//! **Relative deadlines** `finish(to) - start(from) <= w` correlate their two
//! ends. For every `s`, `P(finish(to) - start(from) > w) <= P(finish(to) > s + w)
//! + P(start(from) < s)`, minimised over `s` on the grid. The first term is
//! read off the rounded-up grid. The second needs an *upper* bound of the
//! lower tail of `start(from)`, which the rounded-up independence model does
//! not give (it bounds maxes from above), nor would a rounded-down independence
//! model (under association, independence still overstates a max). A path
//! does: `start(from) >= finish(p) + wait` for any input `p`, recursively, so
//! `start(from)` is at least the sum `L` of the durations and waits along any
//! single path into it. We take the path that the expected-duration pass
//! follows (at every max, the input with the largest mean finish plus wait)
//! and compute the distribution of `L` exactly as a convolution chain (a sum
//! of independent durations, no max), on a grid with every mass rounded
//! **down** (`[k h, (k + 1) h)` to `k h`, waits rounded down, the normal's
//! lower tail beyond `-9 sd` and trimmed lower tails put at `-infinity`, its
//! upper tail beyond `+9 sd` folded onto the kernel's last point). The
//! rounded-down `L` is pathwise below `start(from)`, so its cdf bounds
//! `P(start(from) < s)` from above.
//!
//! # The grid step
//!
//! [`grid_step`]: an explicit [`GridConfig::step`], or by default the smallest
//! positive duration sd in the plan divided by [`GridConfig::cells_per_sd`]
//! (8 by default). Either way the step is never below `H / 2^22`, where the
//! horizon `H` is the makespan of the expected-duration pass plus 9 times the
//! square root of the summed (clamped) duration variances, so no node ever
//! spans more than about `2^22` cells. With no random duration at all the step
//! is `H / 2^22`. The cost is `sum over jobs of (start window) x (kernel
//! width)` multiply-adds, the kernel spanning `18 sd / h` cells: plans that mix
//! very small and very large sds pay for the small one.
//!
//! Relative deadlines under quadrature treat `finish(to)` and `start(from)` as
//! independent (see [`estimate_quadrature`]).
//!
//! # Cost and the memory budget
//!
//! Time: `sum over slots of (window cells) x (kernel cells)` multiply-adds,
//! the kernel spanning `18 sd / h` cells. Memory: every finish's window is
//! kept to the end, `8` bytes a cell. A window spans about `18` sds of its
//! finish, so [`predicted_bytes`] estimates the peak from each finish's
//! variance along its most variable path into it (twice over, for the
//! transient buffers and `grid-bound`'s lower paths). With a
//! [`GridConfig::memory_budget`], [`budgeted_step`] coarsens the automatic
//! step until the prediction fits, and refuses ([`GridError`]) when that
//! would take the step beyond the smallest duration sd (the discretisation
//! would then dominate the answer) or when an explicit step does not fit.

use rayon::prelude::*;

use crate::estimate::Estimate;
use crate::model::Problem;
use crate::normal::{cdf, clamped_moments, sf};
use crate::timing::{Plan, SlotDeadline};

/// Default number of grid cells per (smallest) duration standard deviation.
pub const DEFAULT_CELLS_PER_SD: f64 = 8.0;

/// The step is never smaller than the horizon divided by this (`2^22`).
pub const MAX_CELLS: f64 = 4_194_304.0;

/// A duration's normal part is discretised on `mean +- KERNEL_SDS * sd`.
const KERNEL_SDS: f64 = 9.0;

/// Cells whose cdf is within this of the node's lower or upper constant are trimmed.
const TRIM: f64 = 1e-16;

/// Cells whose cdf is within this of the node's upper constant are trimmed.
/// Near 1 the spacing of doubles is `1.1e-16`, and a convolution's cells that
/// have reached the top carry a rounding error of a few such units, so the
/// threshold [`TRIM`] alone would keep them: every job would then widen its
/// window by the kernel's width (at coarse steps, much more than the
/// prediction of [`predicted_bytes`]). Sixteen units of rounding at 1 are
/// trimmed instead; under the bound that moves at most `3.6e-15` a job to
/// `+infinity`, `2e-11` over 5,000 jobs.
const TRIM_TOP: f64 = 16.0 * f64::EPSILON;

/// The largest shift, in cells, that a wait or a window may apply (`2^52`).
const MAX_SHIFT: f64 = 4_503_599_627_370_496.0;

/// Settings of the grid evaluators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridConfig {
    /// The grid step in seconds; `None` (or a value that is not finite and
    /// positive) chooses it from `cells_per_sd` (see [`grid_step`]).
    pub step: Option<f64>,
    /// Cells spanned by the smallest positive duration sd when the step is
    /// automatic (a value that is not finite and positive means
    /// [`DEFAULT_CELLS_PER_SD`]).
    pub cells_per_sd: f64,
    /// The most memory the grid may take, in bytes (`None`: no limit); see
    /// [`budgeted_step`].
    pub memory_budget: Option<u64>,
}

/// The front ends' default memory budget of the grid methods (`--memory-budget
/// 2G`, the Python `memory_budget`): 2 GiB.
pub const DEFAULT_MEMORY_BUDGET: u64 = 2 << 30;

impl Default for GridConfig {
    fn default() -> Self {
        GridConfig {
            step: None,
            cells_per_sd: DEFAULT_CELLS_PER_SD,
            memory_budget: None,
        }
    }
}

impl GridConfig {
    /// The configuration without its memory budget.
    fn without_budget(&self) -> GridConfig {
        GridConfig {
            memory_budget: None,
            ..*self
        }
    }
}

/// The step that both grid evaluators use for `plan` (see the module documentation).
pub fn grid_step(plan: &Plan, config: &GridConfig) -> f64 {
    let horizon = horizon(plan);
    let floor = if horizon.is_finite() && horizon > 0.0 {
        horizon / MAX_CELLS
    } else {
        0.0
    };
    let wanted = match config.step {
        Some(h) if h.is_finite() && h > 0.0 => h,
        _ => {
            let cells = if config.cells_per_sd.is_finite() && config.cells_per_sd > 0.0 {
                config.cells_per_sd
            } else {
                DEFAULT_CELLS_PER_SD
            };
            let sd_min = plan
                .sds()
                .iter()
                .zip(plan.curve_means())
                .filter(|&(&sd, &m)| sd > 0.0 && m.is_finite())
                .map(|(&sd, _)| sd)
                .fold(f64::INFINITY, f64::min);
            if sd_min.is_finite() {
                sd_min / cells
            } else {
                floor
            }
        }
    };
    let h = wanted.max(floor);
    if h.is_finite() && h > 0.0 { h } else { 1.0 }
}

/// A grid evaluation that would not fit its memory budget.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum GridError {
    /// The grid needs more memory than the budget at any acceptable step.
    TooLarge {
        /// The step that the configuration asked for (explicit or automatic), seconds.
        step: f64,
        /// The memory predicted at that step, bytes.
        needed: u64,
        /// The budget, bytes.
        budget: u64,
        /// The step that would fit the budget, seconds (infinite if none would).
        fitting_step: f64,
        /// The smallest positive duration sd, seconds (the coarsest acceptable
        /// automatic step).
        sd_min: f64,
    },
    /// The grid outgrew the budget while running (the prediction was short).
    Exceeded {
        /// The step, seconds.
        step: f64,
        /// The budget, bytes.
        budget: u64,
        /// Slots done when the budget ran out, of `slots`.
        done: usize,
        /// Slots in the plan.
        slots: usize,
    },
}

impl std::fmt::Display for GridError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GridError::Exceeded {
                step,
                budget,
                done,
                slots,
            } => write!(
                f,
                "the grid outgrew the memory budget of {} at a step of {step:.3e} s after {done} \
                 of {slots} jobs. Raise --memory-budget, choose a coarser --grid-step, or use \
                 --method bound, clark or montecarlo, whose memory grows only linearly with the \
                 jobs",
                bytes_text(*budget)
            ),
            GridError::TooLarge {
                step,
                needed,
                budget,
                fitting_step,
                sd_min,
            } => {
                write!(
                    f,
                    "the grid would need about {} at a step of {step:.3e} s, more than the memory \
                     budget of {}; ",
                    bytes_text(*needed),
                    bytes_text(*budget)
                )?;
                if fitting_step.is_finite() {
                    write!(
                        f,
                        "a step fitting the budget ({fitting_step:.3e} s) is coarser than the \
                         smallest duration sd ({sd_min:.3e} s). "
                    )?;
                } else {
                    write!(f, "no step fits it. ")?;
                }
                write!(
                    f,
                    "Raise --memory-budget, choose --grid-step, or use --method bound, clark or \
                     montecarlo, whose memory grows only linearly with the jobs"
                )
            }
        }
    }
}

impl std::error::Error for GridError {}

/// Bytes in words (binary units).
fn bytes_text(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.1} GiB", b / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    }
}

/// Bytes that [`Dist`] headers and bookkeeping take per slot, besides cells.
const BYTES_PER_SLOT: f64 = 128.0;

/// The predicted peak memory of a grid evaluation at step `h`, bytes: `8`
/// bytes per cell of every finish's window (about `18` sds of the finish,
/// taking the variance along its most variable input path), twice over.
pub fn predicted_bytes(plan: &Plan, h: f64) -> f64 {
    let (span, slots) = window_span(plan);
    2.0 * 8.0 * (span / h + 2.0 * slots) + BYTES_PER_SLOT * slots
}

/// `sum over slots of 2 KERNEL_SDS sd(finish)` with each finish's variance
/// taken along its most variable input path, and the number of slots.
fn window_span(plan: &Plan) -> (f64, f64) {
    let (means, sds, mins, maxs) = (plan.curve_means(), plan.sds(), plan.mins(), plan.maxs());
    let mut var = vec![0.0f64; plan.len()];
    let mut span = 0.0;
    for s in 0..plan.len() {
        let start = plan
            .inputs(s)
            .0
            .iter()
            .map(|&p| var[p as usize])
            .fold(0.0, f64::max);
        let own = clamped_moments(means[s], sds[s], mins[s], maxs[s]).1;
        var[s] = start + if own.is_finite() { own } else { 0.0 };
        span += 2.0 * KERNEL_SDS * var[s].sqrt();
    }
    (span, plan.len() as f64)
}

/// The step for `plan` within the configuration's memory budget: the step of
/// [`grid_step`] when it fits (or without a budget), else the automatic step
/// coarsened until the prediction of [`predicted_bytes`] fits, if that keeps
/// it within the smallest duration sd.
pub fn budgeted_step(plan: &Plan, config: &GridConfig) -> Result<f64, GridError> {
    let h = grid_step(plan, config);
    let Some(budget) = config.memory_budget else {
        return Ok(h);
    };
    let needed = predicted_bytes(plan, h);
    if needed <= budget as f64 {
        return Ok(h);
    }
    let (span, slots) = window_span(plan);
    let room = budget as f64 / 16.0 - 2.0 * slots - BYTES_PER_SLOT * slots / 16.0;
    let fitting = if room > 0.0 {
        (span / room).max(h)
    } else {
        f64::INFINITY
    };
    let sd_min = plan
        .sds()
        .iter()
        .copied()
        .filter(|&sd| sd > 0.0)
        .fold(f64::INFINITY, f64::min);
    let explicit = matches!(config.step, Some(step) if step.is_finite() && step > 0.0);
    if !explicit && fitting.is_finite() && fitting <= sd_min {
        return Ok(fitting);
    }
    Err(GridError::TooLarge {
        step: h,
        needed: needed.min(u64::MAX as f64) as u64,
        budget,
        fitting_step: fitting,
        sd_min,
    })
}

/// The expected-duration makespan plus 9 sds of the summed durations.
fn horizon(plan: &Plan) -> f64 {
    if plan.is_empty() {
        return 0.0;
    }
    let makespan = plan.expected_timing().makespan;
    let (means, sds, mins, maxs) = (plan.curve_means(), plan.sds(), plan.mins(), plan.maxs());
    let var: f64 = (0..plan.len())
        .map(|s| clamped_moments(means[s], sds[s], mins[s], maxs[s]).1)
        .filter(|v| v.is_finite())
        .sum();
    makespan + KERNEL_SDS * var.sqrt()
}

/// Where the probability mass of a continuous variable goes on the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Rounding {
    /// Quadrature: to the nearest grid point (atoms split to keep their mean).
    Nearest,
    /// Upper bound: to the grid point at or above.
    Up,
    /// Lower bound (path sums): to the grid point at or below.
    Down,
}

impl Rounding {
    /// A wait in whole cells.
    fn cells(self, wait: f64, h: f64) -> i64 {
        // Far beyond any window, and far from overflowing the cell arithmetic.
        let x = (wait / h).clamp(-MAX_SHIFT, MAX_SHIFT);
        (match self {
            Rounding::Nearest => x.round(),
            Rounding::Up => x.ceil(),
            Rounding::Down => x.floor(),
        }) as i64
    }
}

/// A distribution on the grid: `P(X <= k h)` is `below` for `k < lo`,
/// `cdf[k - lo]` inside the window and `top` for `k >= lo + cdf.len()`.
/// `below` is the mass at `-infinity`, `1 - top` the mass at `+infinity`.
#[derive(Clone, Debug, PartialEq)]
struct Dist {
    lo: i64,
    cdf: Vec<f64>,
    below: f64,
    top: f64,
}

impl Dist {
    /// All mass at `k h`.
    fn point(k: i64) -> Dist {
        Dist {
            lo: k,
            cdf: Vec::new(),
            below: 0.0,
            top: 1.0,
        }
    }

    fn hi(&self) -> i64 {
        self.lo + self.cdf.len() as i64
    }

    /// `P(X <= k h)`.
    #[inline]
    fn at(&self, k: i64) -> f64 {
        if k < self.lo {
            self.below
        } else if k >= self.hi() {
            self.top
        } else {
            self.cdf[(k - self.lo) as usize]
        }
    }

    /// Drops the cells within [`TRIM`] of `below` at the start and within
    /// [`TRIM_TOP`] of `top` at the end, in the direction that `rounding`
    /// allows: a bound moves the dropped mass only in its own direction (to
    /// `+infinity` for `Up`, to `-infinity` for `Down`).
    fn trim(&mut self, rounding: Rounding) {
        let n = self.cdf.len();
        let a = self
            .cdf
            .iter()
            .position(|&c| c - self.below >= TRIM)
            .unwrap_or(n);
        let b = self
            .cdf
            .iter()
            .rposition(|&c| self.top - c >= TRIM_TOP)
            .map_or(0, |i| i + 1)
            .max(a);
        match rounding {
            Rounding::Nearest => {}
            // Setting the cells from `b` on to `cdf[b]` lowers the cdf.
            Rounding::Up => {
                if b < n {
                    self.top = self.cdf[b].min(self.top);
                }
            }
            // Setting the cells before `a` to `cdf[a - 1]` raises the cdf.
            Rounding::Down => {
                if a > 0 {
                    self.below = self.cdf[a - 1].max(self.below);
                }
            }
        }
        if b < n {
            self.cdf.truncate(b);
        }
        if a > 0 {
            self.cdf.drain(..a);
            self.lo += a as i64;
        }
    }

    /// Iterates over the probability masses `(k, P(X = k h))`, `k` in `[lo, hi]`.
    fn masses(&self) -> impl Iterator<Item = (i64, f64)> + '_ {
        let n = self.cdf.len();
        (0..=n).map(move |i| {
            let here = if i < n { self.cdf[i] } else { self.top };
            let before = if i == 0 { self.below } else { self.cdf[i - 1] };
            (self.lo + i as i64, here - before)
        })
    }

    /// Mean and sd of the finite part (normalised to probability 1).
    fn moments(&self, h: f64) -> (f64, f64) {
        let (mut m0, mut m1, mut m2) = (0.0, 0.0, 0.0);
        for (k, p) in self.masses() {
            let x = (k - self.lo) as f64;
            m0 += p;
            m1 += p * x;
            m2 += p * x * x;
        }
        if m0.is_nan() || m0 <= 0.0 {
            return (f64::INFINITY, 0.0);
        }
        let mean = m1 / m0;
        let var = (m2 / m0 - mean * mean).max(0.0);
        (h * (self.lo as f64 + mean), h * var.sqrt())
    }

    /// The smallest `k` with `P(X <= k h) >= q`, if any.
    fn quantile_cell(&self, q: f64) -> Option<i64> {
        if self.below >= q {
            return Some(self.lo - 1);
        }
        match self.cdf.iter().position(|&c| c >= q) {
            Some(i) => Some(self.lo + i as i64),
            None if self.top >= q => Some(self.hi()),
            None => None,
        }
    }

    /// Quadrature: the continuous cdf at `t`, with `cdf(k)` standing for the
    /// value at `(k + 1/2) h` and linear interpolation in between.
    fn interpolated_cdf(&self, t: f64, h: f64) -> f64 {
        let x = t / h - 0.5;
        let k = x.floor();
        let frac = x - k;
        let k = k as i64;
        let (a, b) = (self.at(k), self.at(k.saturating_add(1)));
        a + frac * (b - a)
    }

    /// Quadrature: the `q` quantile, interpolated as in [`Dist::interpolated_cdf`].
    fn interpolated_quantile(&self, q: f64, h: f64) -> f64 {
        match self.quantile_cell(q) {
            None => f64::INFINITY,
            Some(k) => {
                let (p0, p1) = (self.at(k - 1), self.at(k));
                let frac = if p1 > p0 {
                    ((q - p0) / (p1 - p0)).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                (k as f64 - 0.5 + frac) * h
            }
        }
    }

    /// Grid bound: the smallest grid point whose cdf reaches `q` (`+infinity` if none).
    fn upper_quantile(&self, q: f64, h: f64) -> f64 {
        match self.quantile_cell(q) {
            None => f64::INFINITY,
            Some(k) => k as f64 * h,
        }
    }
}

/// A discretised duration: mass `w[i]` at `(first + i) h`, plus masses at
/// `-infinity` (`neg`) and `+infinity` (`pos`).
#[derive(Clone, Debug, Default, PartialEq)]
struct Kernel {
    first: i64,
    w: Vec<f64>,
    neg: f64,
    pos: f64,
}

/// `P(za < Z <= zb)` for a standard normal, from the tail on the short side.
fn normal_mass(za: f64, zb: f64) -> f64 {
    if zb <= 0.0 {
        cdf(zb) - cdf(za)
    } else if za >= 0.0 {
        sf(za) - sf(zb)
    } else {
        1.0 - cdf(za) - sf(zb)
    }
}

/// Floor of `x / h` as a cell index (saturating).
fn cell_floor(x: f64, h: f64) -> i64 {
    (x / h).floor() as i64
}

fn cell_ceil(x: f64, h: f64) -> i64 {
    (x / h).ceil() as i64
}

/// Discretises `clamp(N(mean, sd^2), lo, hi)` with the given rounding.
fn kernel(mean: f64, sd: f64, lo: f64, hi: f64, h: f64, rounding: Rounding) -> Kernel {
    let deterministic = sd.is_nan() || sd <= 0.0 || !mean.is_finite();
    let (xlo, xhi) = if deterministic {
        let d = mean.clamp(lo, hi);
        (d, d)
    } else {
        (
            (mean - KERNEL_SDS * sd).clamp(lo, hi),
            (mean + KERNEL_SDS * sd).clamp(lo, hi),
        )
    };
    if !xhi.is_finite() {
        // A duration of +infinity (an overflowing curve mean with no max).
        return Kernel {
            first: 0,
            w: Vec::new(),
            neg: 0.0,
            pos: 1.0,
        };
    }
    let first = cell_floor(xlo, h) - 1;
    let last = cell_ceil(xhi, h) + 1;
    let mut w = vec![0.0; (last - first + 1) as usize];
    let mut neg = 0.0;
    let mut pos = 0.0;
    let put = |k: i64, mass: f64, w: &mut Vec<f64>| {
        w[(k - first) as usize] += mass;
    };
    let atom = |x: f64, mass: f64, w: &mut Vec<f64>| {
        if mass <= 0.0 {
            return;
        }
        match rounding {
            Rounding::Nearest => {
                let k = cell_floor(x, h);
                let frac = (x / h - k as f64).clamp(0.0, 1.0);
                put(k, mass * (1.0 - frac), w);
                put(k + 1, mass * frac, w);
            }
            Rounding::Up => put(cell_ceil(x, h), mass, w),
            Rounding::Down => put(cell_floor(x, h), mass, w),
        }
    };
    if deterministic {
        atom(xlo, 1.0, &mut w);
    } else {
        let z = |x: f64| (x - mean) / sd;
        // The normal part on [xlo, xhi], cell by cell.
        let offset = match rounding {
            Rounding::Nearest => -0.5,
            Rounding::Up => -1.0,
            Rounding::Down => 0.0,
        };
        for k in first..=last {
            let a = ((k as f64 + offset) * h).max(xlo);
            let b = ((k as f64 + offset + 1.0) * h).min(xhi);
            if b > a {
                let i = (k - first) as usize;
                w[i] += normal_mass(z(a), z(b));
            }
        }
        // The atoms at the clamps, when they lie inside the window.
        if xlo == lo {
            atom(lo, cdf(z(lo)), &mut w);
        }
        if xhi == hi {
            atom(hi, sf(z(hi)), &mut w);
        }
        // The tails beyond the window (each including its clamp's atom).
        let below = if xlo > lo { cdf(z(xlo)) } else { 0.0 };
        let above = if xhi < hi { sf(z(xhi)) } else { 0.0 };
        match rounding {
            Rounding::Nearest => {
                atom(xlo, below, &mut w);
                atom(xhi, above, &mut w);
            }
            Rounding::Up => {
                put(cell_ceil(xlo, h), below, &mut w);
                pos += above;
            }
            Rounding::Down => {
                neg += below;
                put(cell_floor(xhi, h), above, &mut w);
            }
        }
    }
    let lead = w.iter().position(|&m| m > 0.0).unwrap_or(w.len());
    let tail = w.iter().rposition(|&m| m > 0.0).map_or(lead, |i| i + 1);
    w.truncate(tail);
    w.drain(..lead);
    Kernel {
        first: first + lead as i64,
        w,
        neg,
        pos,
    }
}

/// `sum a[i] b[i]`, with independent accumulators so that it vectorises.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let b = &b[..a.len()];
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// The first `i` in `[lo, hi)` where the monotone predicate `p` holds (`hi` if none).
fn first_where(mut lo: usize, mut hi: usize, p: impl Fn(usize) -> bool) -> usize {
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if p(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

/// Convolutions with more multiply-adds than this are split over threads.
const PARALLEL_WORK: usize = 1 << 22;

/// Outputs computed together by [`correlate`]: each kernel value is loaded once
/// for all of them.
const BLOCK: usize = 16;

/// `out[i] = offset + sum_m rev[m] pad[i + m]` for `i < n_out` (a direct
/// convolution with the reversed kernel `rev`; `pad` holds at least
/// `n_out + rev.len() - 1` values). Blocks of [`BLOCK`] outputs share every
/// kernel load and keep their sums in registers.
fn correlate(rev: &[f64], pad: &[f64], offset: f64, n_out: usize) -> Vec<f64> {
    let mut out = vec![0.0; n_out];
    if n_out * rev.len() > PARALLEL_WORK {
        // Each output is computed alone, in the same order whatever the split.
        let chunk = BLOCK * 64;
        out.par_chunks_mut(chunk)
            .enumerate()
            .for_each(|(c, dst)| correlate_into(rev, &pad[c * chunk..], offset, dst));
    } else {
        correlate_into(rev, pad, offset, &mut out);
    }
    out
}

/// [`correlate`] into `out`, on the calling thread.
fn correlate_into(rev: &[f64], pad: &[f64], offset: f64, out: &mut [f64]) {
    let width = rev.len();
    let blocks = out.len() / BLOCK;
    for (b, dst) in out.chunks_exact_mut(BLOCK).enumerate() {
        let i = b * BLOCK;
        let window = &pad[i..i + width + BLOCK - 1];
        let mut acc = [0.0f64; BLOCK];
        for (&w, p) in rev.iter().zip(window.windows(BLOCK)) {
            for j in 0..BLOCK {
                acc[j] += w * p[j];
            }
        }
        for (d, a) in dst.iter_mut().zip(acc) {
            *d = offset + a;
        }
    }
    for (i, d) in out.iter_mut().enumerate().skip(blocks * BLOCK) {
        *d = offset + dot(rev, &pad[i..i + width]);
    }
}

/// One topological pass over a plan with one rounding, and its buffers.
struct Pass<'a> {
    plan: &'a Plan,
    h: f64,
    rounding: Rounding,
    /// The padded start cdf of the convolution.
    pad: Vec<f64>,
    /// The kernel, reversed.
    rev: Vec<f64>,
    /// Bytes that the kept distributions may take (`None`: no limit).
    budget: Option<u64>,
    /// Bytes that the kept distributions take.
    used: u64,
}

impl<'a> Pass<'a> {
    fn new(plan: &'a Plan, h: f64, rounding: Rounding) -> Pass<'a> {
        Pass {
            plan,
            h,
            rounding,
            pad: Vec::new(),
            rev: Vec::new(),
            budget: None,
            used: 0,
        }
    }

    /// A pass at the step of [`budgeted_step`] that refuses to outgrow the
    /// configuration's memory budget.
    fn budgeted(
        plan: &'a Plan,
        config: &GridConfig,
        rounding: Rounding,
    ) -> Result<Pass<'a>, GridError> {
        let mut pass = Pass::new(plan, budgeted_step(plan, config)?, rounding);
        pass.budget = config.memory_budget;
        Ok(pass)
    }

    fn kernel(&self, s: usize) -> Kernel {
        let p = self.plan;
        kernel(
            p.curve_means()[s],
            p.sds()[s],
            p.mins()[s],
            p.maxs()[s],
            self.h,
            self.rounding,
        )
    }

    /// The distribution of the max of `(dist, shift in cells)` inputs, treated
    /// as independent (every `below` is 0 here).
    fn max_of(&self, inputs: &[(&Dist, i64)]) -> Dist {
        debug_assert!(!inputs.is_empty());
        let lo = inputs.iter().map(|(d, sh)| d.lo + sh).max().unwrap_or(0);
        let hi = inputs
            .iter()
            .map(|(d, sh)| d.hi() + sh)
            .max()
            .unwrap_or(0)
            .max(lo);
        let mut out = vec![1.0; (hi - lo) as usize];
        let mut top = 1.0;
        for &(d, sh) in inputs {
            let start = d.lo + sh;
            let end = (d.hi() + sh).clamp(lo, hi);
            // Cells [lo, end) lie in the input's window (start <= lo).
            let inside = (end - lo) as usize;
            if inside > 0 {
                let offset = (lo - start) as usize;
                for (o, &c) in out[..inside].iter_mut().zip(&d.cdf[offset..]) {
                    *o *= c;
                }
            }
            if d.top != 1.0 {
                for o in &mut out[inside..] {
                    *o *= d.top;
                }
            }
            top *= d.top;
        }
        let mut dist = Dist {
            lo,
            cdf: out,
            below: 0.0,
            top,
        };
        dist.trim(self.rounding);
        dist
    }

    /// A start shifted by a number of cells (a max with one input).
    fn shifted(d: &Dist, shift: i64) -> Dist {
        let mut d = d.clone();
        d.lo += shift;
        d
    }

    /// The distribution of `start + duration` for an independent duration.
    fn convolve(&mut self, start: &Dist, k: &Kernel) -> Dist {
        let width = k.w.len();
        let total: f64 = k.w.iter().sum();
        let below = start.below * total + k.neg;
        let top = start.top * total + k.neg;
        if width == 0 {
            return Dist {
                lo: start.lo,
                cdf: Vec::new(),
                below,
                top,
            };
        }
        let n = start.cdf.len();
        self.pad.clear();
        self.pad.resize(width - 1, start.below);
        self.pad.extend_from_slice(&start.cdf);
        self.pad.resize(n + 2 * (width - 1), start.top);
        self.rev.clear();
        self.rev.extend(k.w.iter().rev());
        let rev = &self.rev[..];
        let pad = &self.pad[..];
        // The result is non-decreasing: find by bisection the cells that the
        // trimming would keep, and compute those and one more at each end
        // (the ends' values set the trimmed constants of the bounds).
        let n_out = n + width - 1;
        let value = |i: usize| k.neg + dot(rev, &pad[i..i + width]);
        let a = first_where(0, n_out, |i| value(i) - below >= TRIM);
        let b = first_where(a, n_out, |i| top - value(i) < TRIM_TOP);
        let (from, to) = (a.saturating_sub(1), (b + 1).min(n_out));
        let cdf = correlate(rev, &pad[from..], k.neg, to - from);
        let mut dist = Dist {
            lo: start.lo + k.first + from as i64,
            cdf,
            below,
            top,
        };
        dist.trim(self.rounding);
        dist
    }

    /// The finish distribution of every slot, and the start distributions of
    /// the slots flagged in `keep_start`.
    /// Counts a kept distribution against the budget (twice its cells, for
    /// the transient buffers of the next operations).
    fn keep(&mut self, d: &Dist, done: usize) -> Result<(), GridError> {
        self.used += 16 * d.cdf.len() as u64 + BYTES_PER_SLOT as u64;
        match self.budget {
            Some(budget) if self.used > budget => Err(GridError::Exceeded {
                step: self.h,
                budget,
                done,
                slots: self.plan.len(),
            }),
            _ => Ok(()),
        }
    }

    fn forward(&mut self, keep_start: &[bool]) -> Result<FinishesAndStarts, GridError> {
        let plan = self.plan;
        let n = plan.len();
        let mut finish: Vec<Dist> = Vec::with_capacity(n);
        let mut starts: Vec<Option<Dist>> = vec![None; n];
        let mut inputs: Vec<(usize, i64)> = Vec::new();
        for s in 0..n {
            // The pruned inputs (`Plan::inputs`): the independence assumption
            // is applied only among inputs that can be the latest; an input
            // that its own descendant always overtakes is left out exactly.
            inputs.clear();
            let (preds, waits) = plan.inputs(s);
            for (&p, &w) in preds.iter().zip(waits) {
                inputs.push((p as usize, self.rounding.cells(w, self.h)));
            }
            let start = match inputs.len() {
                0 => Dist::point(0),
                1 => Self::shifted(&finish[inputs[0].0], inputs[0].1),
                _ => {
                    let refs: Vec<(&Dist, i64)> =
                        inputs.iter().map(|&(p, sh)| (&finish[p], sh)).collect();
                    self.max_of(&refs)
                }
            };
            let k = self.kernel(s);
            let f = self.convolve(&start, &k);
            self.keep(&f, s)?;
            if keep_start[s] {
                self.keep(&start, s)?;
                starts[s] = Some(start);
            }
            finish.push(f);
        }
        Ok((finish, starts))
    }

    /// The makespan: the max of the sinks' finishes.
    fn makespan(&self, finish: &[Dist]) -> Dist {
        if finish.is_empty() {
            return Dist::point(0);
        }
        let refs: Vec<(&Dist, i64)> = self
            .plan
            .sinks()
            .iter()
            .map(|&s| (&finish[s as usize], 0))
            .collect();
        if refs.len() == 1 {
            return refs[0].0.clone();
        }
        self.max_of(&refs)
    }
}

/// Every slot's finish distribution, and the kept starts.
type FinishesAndStarts = (Vec<Dist>, Vec<Option<Dist>>);

/// Slots that open a relative deadline.
fn from_slots(plan: &Plan) -> Vec<bool> {
    let mut keep = vec![false; plan.len()];
    for d in plan.deadlines() {
        if let SlotDeadline::Relative { from, .. } = *d {
            keep[from as usize] = true;
        }
    }
    keep
}

/// The quadrature reference: the distribution of every finish under the
/// independence model, computed on a grid (see the module documentation).
///
/// Reports the makespan's mean, sd and quantiles (interpolated linearly within
/// a cell), and each deadline's miss probability. A relative deadline
/// `finish(to) - start(from) <= within` is computed as if `finish(to)` and
/// `start(from)` were independent: when `to` follows `from` they are positively
/// correlated, so the variance of the difference is overstated and the miss
/// probability is a conservative estimate whenever the window is longer than
/// the difference's median (miss probabilities below about 1/2, the case that
/// matters), an optimistic one otherwise. `p_all_met` is not known under the
/// approximation and is `None`.
pub fn estimate_quadrature(problem: &Problem, plan: &Plan, config: &GridConfig) -> Estimate {
    try_estimate_quadrature(problem, plan, &config.without_budget())
        .expect("without a budget the grid runs")
}

/// [`estimate_quadrature`] within the configuration's memory budget: the step
/// of [`budgeted_step`], and a refusal if the grid outgrows the budget anyway.
pub fn try_estimate_quadrature(
    problem: &Problem,
    plan: &Plan,
    config: &GridConfig,
) -> Result<Estimate, GridError> {
    let mut pass = Pass::budgeted(plan, config, Rounding::Nearest)?;
    let h = pass.h;
    let keep = from_slots(plan);
    let (finish, starts) = pass.forward(&keep)?;
    let makespan = pass.makespan(&finish);
    let (mean, sd) = makespan.moments(h);
    let p_miss = plan
        .deadlines()
        .iter()
        .map(|d| {
            let p = match *d {
                SlotDeadline::Absolute { slot, by } => {
                    1.0 - finish[slot as usize].interpolated_cdf(by, h)
                }
                SlotDeadline::Relative { from, to, within } => {
                    let start = starts[from as usize]
                        .as_ref()
                        .expect("the start of every `from` slot is kept");
                    let to = &finish[to as usize];
                    start
                        .masses()
                        .filter(|&(_, p)| p > 0.0)
                        .map(|(j, p)| p * (1.0 - to.interpolated_cdf(j as f64 * h + within, h)))
                        .sum::<f64>()
                }
            };
            p.clamp(0.0, 1.0)
        })
        .collect();
    Ok(Estimate::from_quantiles(
        mean,
        sd,
        problem.risk(),
        |p| makespan.interpolated_quantile(p, h),
        p_miss,
        None,
    ))
}

/// For each slot, the input that the expected-duration pass takes as its start
/// (`(slot, wait)`, or `None` for time 0): the lower path runs through it.
fn mean_path_inputs(plan: &Plan) -> Vec<Option<(usize, f64)>> {
    let durations = plan.expected_durations();
    let n = plan.len();
    let mut finish = vec![0.0f64; n];
    let mut chosen = vec![None; n];
    for s in 0..n {
        let mut best: Option<(usize, f64)> = None;
        let mut t = 0.0f64;
        if let Some(prev) = plan.agent_previous(s) {
            best = Some((prev, 0.0));
            t = finish[prev];
        }
        let (preds, waits) = plan.predecessors(s);
        for (&p, &w) in preds.iter().zip(waits) {
            let release = finish[p as usize] + w;
            if best.is_none() || release > t {
                best = Some((p as usize, w));
                t = release;
            }
        }
        chosen[s] = best;
        finish[s] = t.max(0.0) + durations[s];
    }
    chosen
}

/// Lower bounds of the starts of the flagged slots: the rounded-down
/// distribution of the sum along the expected-duration path into each.
fn lower_starts(
    plan: &Plan,
    h: f64,
    wanted: &[bool],
    budget: Option<u64>,
) -> Result<Vec<Option<Dist>>, GridError> {
    let n = plan.len();
    let chosen = mean_path_inputs(plan);
    // Every slot on a wanted path needs its finish.
    let mut needed = vec![false; n];
    for s in (0..n).rev() {
        if (wanted[s] || needed[s])
            && let Some((p, _)) = chosen[s]
        {
            needed[p] = true;
        }
    }
    let mut pass = Pass::new(plan, h, Rounding::Down);
    pass.budget = budget;
    let mut finish: Vec<Option<Dist>> = vec![None; n];
    let mut starts: Vec<Option<Dist>> = vec![None; n];
    for s in 0..n {
        if !(needed[s] || wanted[s]) {
            continue;
        }
        let start = match chosen[s] {
            None => Dist::point(0),
            Some((p, w)) => Pass::shifted(
                finish[p]
                    .as_ref()
                    .expect("the path's earlier slots come first"),
                Rounding::Down.cells(w, h),
            ),
        };
        if needed[s] {
            let k = pass.kernel(s);
            let f = pass.convolve(&start, &k);
            pass.keep(&f, s)?;
            finish[s] = Some(f);
        }
        if wanted[s] {
            starts[s] = Some(start);
        }
    }
    Ok(starts)
}

/// `min over s of P(finish(to) > s + within) + P(start(from) < s)`, on the
/// grid: for `s` in `(j h, (j + 1) h]` the second term is at most
/// `P(L <= j h)` for the rounded-down path sum `L`, and the first at most
/// `1 - cdf_to(j + 1 + floor(within / h))`.
fn relative_bound(to: &Dist, low: &Dist, within: f64, h: f64) -> f64 {
    let wk = Rounding::Down.cells(within, h);
    // s = 0: a start is never negative.
    let mut best = 1.0 - to.at(wk);
    for j in (low.lo - 1)..=low.hi() {
        let total = (1.0 - to.at(j.saturating_add(1).saturating_add(wk))) + low.at(j);
        best = best.min(total);
    }
    best.clamp(0.0, 1.0)
}

/// The rigorous grid bound (see the module documentation): an upper bound of
/// the makespan quantiles and of every deadline's miss probability under the
/// true model, and Boole's lower bound of the probability that all are met.
///
/// The makespan's mean and sd are those of the rounded-up grid distribution's
/// finite part (the `+infinity` mass, typically below `1e-14`, is left out).
/// That distribution is stochastically larger than the makespan, so its mean
/// is an upper bound of the makespan's mean (up to the mass left out); its sd
/// is a summary, not a bound.
pub fn estimate_grid_bound(problem: &Problem, plan: &Plan, config: &GridConfig) -> Estimate {
    try_estimate_grid_bound(problem, plan, &config.without_budget())
        .expect("without a budget the grid runs")
}

/// [`estimate_grid_bound`] within the configuration's memory budget (see
/// [`try_estimate_quadrature`]).
pub fn try_estimate_grid_bound(
    problem: &Problem,
    plan: &Plan,
    config: &GridConfig,
) -> Result<Estimate, GridError> {
    let mut pass = Pass::budgeted(plan, config, Rounding::Up)?;
    let h = pass.h;
    let none = vec![false; plan.len()];
    let (finish, _) = pass.forward(&none)?;
    let makespan = pass.makespan(&finish);
    let (mean, sd) = makespan.moments(h);
    // The lower paths get what the forward pass left of the budget.
    let rest = config.memory_budget.map(|b| b.saturating_sub(pass.used));
    let low = lower_starts(plan, h, &from_slots(plan), rest)?;
    let p_miss: Vec<f64> = plan
        .deadlines()
        .iter()
        .map(|d| match *d {
            SlotDeadline::Absolute { slot, by } => {
                let k = cell_floor(by, h);
                (1.0 - finish[slot as usize].at(k)).clamp(0.0, 1.0)
            }
            SlotDeadline::Relative { from, to, within } => relative_bound(
                &finish[to as usize],
                low[from as usize]
                    .as_ref()
                    .expect("the lower path of every `from` slot is computed"),
                within,
                h,
            ),
        })
        .collect();
    let p_all_met = (1.0 - p_miss.iter().sum::<f64>()).max(0.0);
    Ok(Estimate::from_quantiles(
        mean,
        sd,
        problem.risk(),
        |p| makespan.upper_quantile(p, h),
        p_miss,
        Some(p_all_met),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn total(k: &Kernel) -> f64 {
        k.w.iter().sum::<f64>() + k.neg + k.pos
    }

    fn kernel_mean(k: &Kernel, h: f64) -> f64 {
        k.w.iter()
            .enumerate()
            .map(|(i, &m)| m * (k.first + i as i64) as f64 * h)
            .sum::<f64>()
    }

    /// `P(D <= x)` of the discretised kernel.
    fn kernel_cdf(k: &Kernel, x: f64, h: f64) -> f64 {
        k.neg
            + k.w
                .iter()
                .enumerate()
                .filter(|&(i, _)| (k.first + i as i64) as f64 * h <= x)
                .map(|(_, &m)| m)
                .sum::<f64>()
    }

    /// `P(clamp(N(m, s^2), lo, hi) <= x)`.
    fn clamped_cdf(m: f64, s: f64, lo: f64, hi: f64, x: f64) -> f64 {
        if x < lo {
            0.0
        } else if x >= hi {
            1.0
        } else if s == 0.0 {
            if x >= m { 1.0 } else { 0.0 }
        } else {
            cdf((x - m) / s)
        }
    }

    #[test]
    fn grid_kernels_hold_all_the_mass() {
        for &(m, s, lo, hi) in &[
            (100.0, 10.0, 0.0, f64::INFINITY),
            (100.0, 10.0, 95.0, 104.3),
            (3.0, 2.0, 0.0, 50.0),
            (50.0, 1.0, 60.0, 70.0),
            (50.0, 1.0, 0.0, 20.0),
            (42.3, 0.0, 0.0, f64::INFINITY),
        ] {
            for rounding in [Rounding::Nearest, Rounding::Up, Rounding::Down] {
                let k = kernel(m, s, lo, hi, 0.37, rounding);
                assert!(
                    (total(&k) - 1.0).abs() < 1e-14,
                    "{m} {s} {lo} {hi} {rounding:?}"
                );
                assert!(k.w.iter().all(|&w| w >= 0.0));
            }
        }
    }

    /// Durations `(mean, sd, min, max)` for the kernels' rounding: unclamped,
    /// clamped on both sides within a few cells, and without noise.
    const KERNEL_DURATIONS: &[(f64, f64, f64, f64)] = &[
        (100.0, 10.0, 0.0, f64::INFINITY),
        (100.0, 10.0, 95.0, 104.3),
        (42.3, 0.0, 0.0, f64::INFINITY),
    ];

    #[test]
    fn grid_kernels_round_in_their_direction() {
        let h = 0.37;
        for &(m, s, lo, hi) in KERNEL_DURATIONS {
            let up = kernel(m, s, lo, hi, h, Rounding::Up);
            let down = kernel(m, s, lo, hi, h, Rounding::Down);
            for i in -400..400 {
                let x = m + i as f64 * h * 0.31;
                let exact = clamped_cdf(m, s, lo, hi, x);
                assert!(kernel_cdf(&up, x, h) <= exact + 1e-15, "up at {x}");
                assert!(kernel_cdf(&down, x, h) >= exact - 1e-15, "down at {x}");
            }
        }
    }

    #[test]
    fn the_nearest_grid_kernel_keeps_the_clamped_mean() {
        let h = 0.37;
        for &(m, s, lo, hi) in KERNEL_DURATIONS {
            let k = kernel(m, s, lo, hi, h, Rounding::Nearest);
            let want = crate::normal::clamped_mean(m, s, lo, hi);
            // O(h^2) at the clamps' cell edges, exact inside.
            let tolerance = if s > 0.0 { h * h / s } else { 1e-12 };
            assert!(
                (kernel_mean(&k, h) - want).abs() < tolerance,
                "{m} {s} {lo} {hi}"
            );
        }
    }

    #[test]
    fn grid_trimming_moves_mass_only_in_the_allowed_direction() {
        let base = Dist {
            lo: 10,
            cdf: vec![1e-20, 1e-17, 0.3, 0.7, 1.0 - 1e-17, 1.0 - 1e-18],
            below: 0.0,
            top: 1.0,
        };
        let mut up = base.clone();
        up.trim(Rounding::Up);
        assert_eq!(up.lo, 12);
        assert_eq!(up.cdf, vec![0.3, 0.7]);
        assert_eq!(up.top, 1.0 - 1e-17);
        let mut down = base.clone();
        down.trim(Rounding::Down);
        assert_eq!(down.below, 1e-17);
        assert_eq!(down.top, 1.0);
        for k in 0..20 {
            assert!(up.at(k) <= base.at(k));
            assert!(down.at(k) >= base.at(k));
        }
        let mut point = Dist {
            lo: 3,
            cdf: vec![1.0],
            below: 0.0,
            top: 1.0,
        };
        point.trim(Rounding::Nearest);
        assert_eq!((point.lo, point.cdf.len()), (3, 0));
        assert_eq!((point.at(2), point.at(3)), (0.0, 1.0));
    }

    #[test]
    fn grid_convolution_of_points_adds_them() {
        let plan_free = |k: &Kernel, d: &Dist| {
            // A pass without a plan: only the buffers are used.
            let mut pad = Vec::new();
            let mut rev = Vec::new();
            let width = k.w.len();
            pad.resize(width - 1, d.below);
            pad.extend_from_slice(&d.cdf);
            pad.resize(d.cdf.len() + 2 * (width - 1), d.top);
            rev.extend(k.w.iter().rev());
            (0..d.cdf.len() + width - 1)
                .map(|i| dot(&rev, &pad[i..i + width]))
                .collect::<Vec<f64>>()
        };
        let k = Kernel {
            first: 5,
            w: vec![0.25, 0.5, 0.25],
            neg: 0.0,
            pos: 0.0,
        };
        let d = Dist {
            lo: 2,
            cdf: vec![0.5],
            below: 0.0,
            top: 1.0,
        };
        // Masses 1/2 at 2 and 1/2 at 3, plus {5: 1/4, 6: 1/2, 7: 1/4}.
        let out = plan_free(&k, &d);
        let want = [0.125, 0.5, 0.875];
        for (o, w) in out.iter().zip(want) {
            assert!((o - w).abs() < 1e-15);
        }
    }

    #[test]
    fn grid_blocked_convolution_matches_dot_products() {
        let rev: Vec<f64> = (0..23).map(|i| (i as f64 * 0.7).sin().abs()).collect();
        let pad: Vec<f64> = (0..23 + 40).map(|i| (i as f64 * 0.3).cos()).collect();
        for n_out in [0, 5, 16, 17, 41] {
            let out = correlate(&rev, &pad, 0.5, n_out);
            assert_eq!(out.len(), n_out);
            for (i, o) in out.iter().enumerate() {
                let want = 0.5 + dot(&rev, &pad[i..i + rev.len()]);
                assert!((o - want).abs() < 1e-13, "{n_out} {i}");
            }
        }
    }

    #[test]
    fn grid_dot_products_match_a_plain_sum() {
        let a: Vec<f64> = (0..37).map(|i| (i as f64 * 0.7).sin()).collect();
        let b: Vec<f64> = (0..40).map(|i| (i as f64 * 0.3).cos()).collect();
        let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - plain).abs() < 1e-13);
    }

    #[test]
    fn a_grid_quantile_beyond_the_finite_mass_is_infinite() {
        let d = Dist {
            lo: 0,
            cdf: vec![0.5, 0.8],
            below: 0.0,
            top: 0.9,
        };
        assert_eq!(d.upper_quantile(0.5, 2.0), 0.0);
        assert_eq!(d.upper_quantile(0.85, 2.0), 4.0);
        assert_eq!(d.upper_quantile(0.95, 2.0), f64::INFINITY);
        assert_eq!(d.interpolated_quantile(0.95, 2.0), f64::INFINITY);
        let (mean, _) = d.moments(2.0);
        // Masses 0.5, 0.3, 0.1 at 0, 2, 4, normalised to 0.9.
        assert!((mean - (0.6 + 0.4) / 0.9).abs() < 1e-12);
    }

    #[test]
    fn grid_max_and_sum_carry_the_infinite_mass() {
        let max_then_sum = |rounding| {
            let problem = crate::model::Problem::from_json(
                r#"{"version": 1, "agents": [{"id": "a", "kind": "robot"}],
                    "skills": [{"agent": "a", "task": "t", "c": 1, "k": 0, "beta": 0, "sd": 0}],
                    "jobs": [{"id": "j", "task": "t"}]}"#,
            )
            .unwrap();
            let schedule = crate::schedule::Schedule::from_json(
                &problem,
                r#"{"version": 1, "agents": {"a": ["j"]}}"#,
            )
            .unwrap();
            let plan = Plan::new(&problem, &schedule);
            let mut pass = Pass::new(&plan, 1.0, rounding);
            let x = Dist {
                lo: 0,
                cdf: vec![0.5],
                below: 0.0,
                top: 0.9,
            };
            let y = Dist {
                lo: 0,
                cdf: vec![0.5],
                below: 0.0,
                top: 0.8,
            };
            let m = pass.max_of(&[(&x, 0), (&y, 1)]);
            let k = Kernel {
                first: 1,
                w: vec![0.5, 0.49],
                neg: 0.0,
                pos: 0.01,
            };
            let s = pass.convolve(&m, &k);
            (m, s)
        };
        let (m, s) = max_then_sum(Rounding::Up);
        assert!((m.top - 0.72).abs() < 1e-15);
        assert!((s.top - 0.72 * 0.99).abs() < 1e-15);
        assert_eq!(m.at(0), 0.0);
        assert!((m.at(1) - 0.9 * 0.5).abs() < 1e-15);
    }

    #[test]
    fn the_grid_relative_bound_uses_the_best_split() {
        // to: point at 10; from's lower path: point at 4. Window 5 cells: 10 - 4 = 6 > 5.
        let to = Dist::point(10);
        let low = Dist::point(4);
        assert_eq!(relative_bound(&to, &low, 6.0, 1.0), 0.0);
        assert_eq!(relative_bound(&to, &low, 5.0, 1.0), 1.0);
    }

    /// The chain of the long-chain benchmark (`examples/long_chain.rs`): a
    /// person (sd 4 s) and a robot (sd 1 s) alternating, each job after the last.
    fn chain_plan(jobs: usize) -> Plan {
        let ids: Vec<String> = (0..jobs).map(|j| format!("j{j}")).collect();
        let job_list: Vec<String> = ids
            .iter()
            .enumerate()
            .map(|(j, id)| {
                let task = if j % 2 == 0 { "assemble" } else { "fetch" };
                format!(r#"{{"id": "{id}", "task": "{task}"}}"#)
            })
            .collect();
        let precedence: Vec<String> = (1..jobs)
            .map(|j| format!(r#"{{"before": "j{}", "after": "j{j}"}}"#, j - 1))
            .collect();
        let problem = crate::model::Problem::from_json(&format!(
            r#"{{"version": 1, "agents": [{{"id": "ann", "kind": "human"}}, {{"id": "bot", "kind": "robot"}}],
                "skills": [{{"agent": "ann", "task": "assemble", "c": 25, "k": 10, "beta": 0.01, "sd": 4}},
                           {{"agent": "bot", "task": "fetch", "c": 12, "k": 0, "beta": 0, "sd": 1}}],
                "jobs": [{}], "precedence": [{}]}}"#,
            job_list.join(","),
            precedence.join(",")
        ))
        .unwrap();
        let quoted = |parity: usize| {
            ids.iter()
                .enumerate()
                .filter(|(j, _)| j % 2 == parity)
                .map(|(_, id)| format!(r#""{id}""#))
                .collect::<Vec<_>>()
                .join(",")
        };
        let schedule = crate::schedule::Schedule::from_json(
            &problem,
            &format!(
                r#"{{"version": 1, "agents": {{"ann": [{}], "bot": [{}]}}}}"#,
                quoted(0),
                quoted(1)
            ),
        )
        .unwrap();
        Plan::new(&problem, &schedule)
    }

    #[test]
    fn the_grid_bound_on_a_long_chain_stays_within_its_predicted_memory() {
        // At a coarse step (close to the smallest sd, as a tight budget
        // chooses) the rounded-up windows used to grow by a kernel's width
        // every job: the cells at the top differ from `top` by a rounding
        // error no smaller than the trimming threshold, so they were never
        // trimmed, and 20,000 jobs outgrew the budget their prediction fitted.
        let plan = chain_plan(3000);
        let h = 0.74;
        for rounding in [Rounding::Up, Rounding::Nearest] {
            let mut pass = Pass::new(&plan, h, rounding);
            pass.forward(&vec![false; plan.len()]).unwrap();
            let predicted = predicted_bytes(&plan, h);
            assert!(
                (pass.used as f64) < predicted,
                "{rounding:?}: used {} bytes, predicted {predicted}",
                pass.used
            );
        }
    }
}
