//! The deterministic surrogate of a problem in integer CP units: each job's
//! fixed duration on each skilled agent (practice taken from a reference
//! schedule), the waits and deadlines rounded to the CP unit, the precedence
//! graph, and the surrogate timing of a schedule's lists. How the durations
//! and the unit are chosen is in the parent module's documentation ("The
//! surrogate").

use crate::ids::{AgentId, JobId};
use crate::model::{Deadline, Problem};
use crate::normal::{clamped_mean, clamped_moments};
use crate::schedule::Schedule;
use crate::search::exact::PrecedenceGraph;
use crate::timing::Plan;

use super::{CpError, Surrogate};

/// The largest trivial horizon for which one CP unit is one time unit.
pub const MAX_UNIT_HORIZON: f64 = 1e7;

/// The trivial horizon in CP units when times must be scaled.
pub const SCALED_HORIZON: f64 = 1e5;

/// A surrogate of a problem in integer CP units, with the static bounds.
pub(super) struct Data {
    pub(super) n: usize,
    pub(super) m: usize,
    /// `dur[j * m + a]`, `None` when `a` is not skilled for `j`.
    pub(super) dur: Vec<Option<i64>>,
    /// Incoming precedences, duplicates merged (largest wait).
    pub(super) preds: Vec<Vec<(usize, i64)>>,
    /// A topological order's rank of each job.
    pub(super) rank: Vec<usize>,
    pub(super) topo: Vec<usize>,
    /// `reach[i * n + j]`: `i` is a precedence ancestor of `j`.
    pub(super) reach: Vec<bool>,
    /// Earliest absolute deadline of each job.
    pub(super) due: Vec<Option<i64>>,
    /// Relative deadlines as `(from, to, within)`.
    pub(super) relative: Vec<(usize, usize, i64)>,
    /// CP units per time unit.
    pub(super) scale: f64,
    /// Number of precedences (for the rounding slack of a scaled bound).
    pub(super) waits: usize,
}

impl Data {
    pub(super) fn new(
        problem: &Problem,
        surrogate: Surrogate,
        reference: &Schedule,
    ) -> Result<Data, CpError> {
        if let Surrogate::Padded { z } = surrogate
            && !z.is_finite()
        {
            return Err(CpError::InvalidPadding(z));
        }
        let n = problem.jobs().len();
        let m = problem.agents().len();
        let nt = problem.tasks().len();
        // The practice of each job on each agent, from the reference (see the
        // module documentation).
        let timing = Plan::new(problem, reference).expected_timing();
        // `practice` counts earlier jobs of the job's task, `other` those of
        // other tasks (practice elsewhere, for skills with transfer).
        let mut practice = vec![0u32; n * m];
        let mut other = vec![0u32; n * m];
        for (a, list) in reference.lists().iter().enumerate() {
            let mut done = vec![0u32; nt];
            for (i, &job) in list.iter().enumerate() {
                let t = problem.job(job).task.index();
                practice[job.index() * m + a] = done[t];
                other[job.index() * m + a] = i as u32 - done[t];
                done[t] += 1;
            }
        }
        for j in 0..n {
            let job = JobId::from_index(j);
            let task = problem.job(job).task;
            let own = reference.agent_of(job).index();
            for &agent in problem.skilled_agents(task) {
                let a = agent.index();
                if a == own {
                    continue;
                }
                let (mut same, mut elsewhere) = (0u32, 0u32);
                for &k in reference.jobs_of(agent) {
                    if timing.start[k.index()] < timing.start[j] {
                        if problem.job(k).task == task {
                            same += 1;
                        } else {
                            elsewhere += 1;
                        }
                    }
                }
                practice[j * m + a] = same;
                other[j * m + a] = elsewhere;
            }
        }
        let mut real = vec![None; n * m];
        for j in 0..n {
            let spec = problem.job(JobId::from_index(j));
            for a in 0..m {
                let Some(skill) = problem.skill(AgentId::from_index(a), spec.task) else {
                    continue;
                };
                let mean = skill.mean_after_jobs(practice[j * m + a], other[j * m + a]);
                let d = match surrogate {
                    Surrogate::Mean => clamped_mean(mean, skill.sd, spec.min, spec.max),
                    Surrogate::Padded { z } => {
                        let (mu, var) = clamped_moments(mean, skill.sd, spec.min, spec.max);
                        // max-then-min rather than clamp: no panic on any bounds.
                        (mu + z * var.max(0.0).sqrt()).max(spec.min).min(spec.max)
                    }
                };
                if !d.is_finite() || d < 0.0 {
                    return Err(CpError::Unrepresentable(format!(
                        "job {j} on agent {a} has duration {d}"
                    )));
                }
                real[j * m + a] = Some(d);
            }
        }
        if let Some(p) = problem.precedences().iter().find(|p| !p.wait.is_finite()) {
            return Err(CpError::Unrepresentable(format!("wait {}", p.wait)));
        }
        let PrecedenceGraph {
            preds: preds_real,
            topo,
            rank,
            reach,
        } = PrecedenceGraph::of(problem)
            .ok_or_else(|| CpError::Unrepresentable("precedence cycle".into()))?;
        let whole = |v: f64| v.fract() == 0.0;
        let slowest: f64 = (0..n)
            .map(|j| (0..m).filter_map(|a| real[j * m + a]).fold(0.0, f64::max))
            .sum();
        let waits_total: f64 = preds_real.iter().flatten().map(|&(_, w)| w.max(0.0)).sum();
        let trivial = slowest + waits_total;
        let deadline_values = problem.deadlines().iter().map(|d| match *d {
            Deadline::Absolute { by, .. } => by,
            Deadline::Relative { within, .. } => within,
        });
        let integral = real.iter().flatten().all(|&d| whole(d))
            && preds_real.iter().flatten().all(|&(_, w)| whole(w))
            && deadline_values.clone().all(|v| !v.is_finite() || whole(v));
        let scale = if integral && trivial <= MAX_UNIT_HORIZON {
            1.0
        } else if trivial > 0.0 {
            SCALED_HORIZON / trivial
        } else {
            1.0
        };
        let limit = f64::from(i32::MAX / 8);
        let up = |v: f64| -> Result<i64, CpError> {
            let t = (v * scale).ceil();
            if t.abs() > limit {
                return Err(CpError::Unrepresentable(format!("time {v}")));
            }
            Ok(t as i64)
        };
        // Deadlines below every reachable time are clipped (they stay unmeetable).
        let down = |v: f64| -> i64 { (v * scale).floor().clamp(-limit, limit) as i64 };
        let mut dur = vec![None; n * m];
        for (slot, d) in real.iter().enumerate() {
            if let Some(d) = *d {
                dur[slot] = Some(up(d)?);
            }
        }
        let mut preds = vec![Vec::new(); n];
        for (j, list) in preds_real.iter().enumerate() {
            for &(p, w) in list {
                preds[j].push((p, up(w)?));
            }
        }
        let mut due = vec![None; n];
        let mut relative = Vec::new();
        for d in problem.deadlines() {
            match *d {
                Deadline::Absolute { job, by } => {
                    if by.is_nan() {
                        return Err(CpError::Unrepresentable(format!("deadline {by}")));
                    }
                    if by < f64::INFINITY {
                        let by = down(by);
                        let slot = &mut due[job.index()];
                        *slot = Some(slot.map_or(by, |b: i64| b.min(by)));
                    }
                }
                Deadline::Relative { from, to, within } => {
                    if within.is_nan() {
                        return Err(CpError::Unrepresentable(format!("window {within}")));
                    }
                    if within < f64::INFINITY {
                        relative.push((from.index(), to.index(), down(within)));
                    }
                }
            }
        }
        Ok(Data {
            n,
            m,
            dur,
            preds,
            rank,
            topo,
            reach,
            due,
            relative,
            scale,
            waits: problem.precedences().len(),
        })
    }

    pub(super) fn d(&self, j: usize, a: usize) -> Option<i64> {
        self.dur[j * self.m + a]
    }

    /// Whether `lists` meets every deadline in CP units, and its makespan.
    pub(super) fn surrogate_makespan(&self, lists: &[Vec<JobId>]) -> Option<i64> {
        let (start, finish) = self.surrogate_times(lists)?;
        let absolute = (0..self.n).all(|j| self.due[j].is_none_or(|by| finish[j] <= by));
        let relative = self
            .relative
            .iter()
            .all(|&(from, to, within)| finish[to] - start[from] <= within);
        (absolute && relative).then(|| finish.iter().copied().max().unwrap_or(0))
    }

    /// Each job's start and finish in CP units when `lists` is timed on the
    /// surrogate durations, deadlines or not; `None` when the lists leave a
    /// job out or put one on an agent without the skill, or contradict the
    /// precedences.
    pub(super) fn surrogate_times(&self, lists: &[Vec<JobId>]) -> Option<(Vec<i64>, Vec<i64>)> {
        let n = self.n;
        let mut agent = vec![usize::MAX; n];
        let mut previous = vec![None; n];
        for (a, list) in lists.iter().enumerate() {
            for (i, &job) in list.iter().enumerate() {
                agent[job.index()] = a;
                if i > 0 {
                    previous[job.index()] = Some(list[i - 1].index());
                }
            }
        }
        // A forward pass in an order that respects both the precedences and
        // the lists (Kahn over both kinds of edges).
        let mut indegree = vec![0usize; n];
        let mut next: Vec<Vec<usize>> = vec![Vec::new(); n];
        for j in 0..n {
            if let Some(p) = previous[j] {
                next[p].push(j);
                indegree[j] += 1;
            }
            for &(p, _) in &self.preds[j] {
                next[p].push(j);
                indegree[j] += 1;
            }
        }
        let mut ready: Vec<usize> = (0..n).filter(|&j| indegree[j] == 0).collect();
        let (mut start, mut finish) = (vec![0i64; n], vec![0i64; n]);
        let mut seen = 0;
        while let Some(j) = ready.pop() {
            seen += 1;
            let mut s = previous[j].map_or(0, |p| finish[p]);
            for &(p, w) in &self.preds[j] {
                s = s.max(finish[p] + w);
            }
            start[j] = s;
            finish[j] = s + self.d(j, *agent.get(j)?)?;
            for &k in &next[j] {
                indegree[k] -= 1;
                if indegree[k] == 0 {
                    ready.push(k);
                }
            }
        }
        if seen < n {
            return None;
        }
        Some((start, finish))
    }
}
