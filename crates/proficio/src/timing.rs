//! Start and finish times of a schedule: the timing semantics of `FORMAT.md`.
//!
//! `start(j) = max(0, finish(previous job of j's agent), max over precedences
//! (finish(before) + wait))` and `finish(j) = start(j) + duration(j)`. A [`Plan`]
//! compiles a problem and a schedule into flat arrays in topological order
//! ("slots"), so that one forward pass over the slots computes every time; the
//! Monte Carlo evaluator runs that pass once per sample.

use crate::constraints::{
    absolute_deadline_slack, clamp_duration, precedence_release, relative_deadline_slack,
};
use crate::ids::JobId;
use crate::model::{Deadline, Problem};
use crate::normal;
use crate::schedule::Schedule;

/// Marks "no previous job on this agent".
const NO_SLOT: u32 = u32::MAX;

/// A deadline in slot indices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SlotDeadline {
    /// `finish(slot) <= by`.
    Absolute {
        /// Slot of the job.
        slot: u32,
        /// The deadline.
        by: f64,
    },
    /// `finish(to) - start(from) <= within`.
    Relative {
        /// Slot of the job that opens the window.
        from: u32,
        /// Slot of the job that closes it.
        to: u32,
        /// The window.
        within: f64,
    },
}

impl SlotDeadline {
    /// Slack of this deadline for slot-indexed times (negative when missed).
    #[inline]
    pub fn slack(&self, start: &[f64], finish: &[f64]) -> f64 {
        match *self {
            SlotDeadline::Absolute { slot, by } => {
                absolute_deadline_slack(by, finish[slot as usize])
            }
            SlotDeadline::Relative { from, to, within } => {
                relative_deadline_slack(within, start[from as usize], finish[to as usize])
            }
        }
    }
}

/// A schedule compiled for fast timing: one entry per job, in topological order.
#[derive(Clone, Debug, Default)]
pub struct Plan {
    job_of_slot: Vec<JobId>,
    slot_of_job: Vec<u32>,
    agent_previous: Vec<u32>,
    /// Precedences into slot `s` are `pred_slot[pred_start[s]..pred_start[s + 1]]`.
    pred_start: Vec<u32>,
    pred_slot: Vec<u32>,
    pred_wait: Vec<f64>,
    mean: Vec<f64>,
    sd: Vec<f64>,
    min: Vec<f64>,
    max: Vec<f64>,
    repetition: Vec<u64>,
    deadlines: Vec<SlotDeadline>,
    /// Slots that no other slot waits for (their finishes make up the makespan).
    sinks: Vec<u32>,
    /// The inputs of each slot's start that can matter (see [`Plan::inputs`]):
    /// `input_slot[input_start[s]..input_start[s + 1]]`.
    input_start: Vec<u32>,
    input_slot: Vec<u32>,
    input_wait: Vec<f64>,
    /// Buffers of [`Plan::rebuild`], kept so that rebuilding allocates nothing.
    scratch: PlanScratch,
}

/// How many jobs of a task an agent's list has had so far. A count belongs
/// to the list whose number (`epoch`, one per list and call) it carries and
/// reads as 0 in any other, so nothing is cleared between lists: clearing a
/// count per task for every list cost agents × tasks per candidate, more
/// than the jobs themselves on problems with many tasks.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Tally {
    epoch: u64,
    count: u32,
}

impl Tally {
    /// The count so far in list `epoch`, then one more.
    #[inline]
    pub(crate) fn next(&mut self, epoch: u64) -> u32 {
        if self.epoch != epoch {
            *self = Tally { epoch, count: 0 };
        }
        self.count += 1;
        self.count - 1
    }
}

/// Working buffers of [`Plan::rebuild`]; they carry no part of the plan.
#[derive(Clone, Debug, Default)]
struct PlanScratch {
    repetition_in_list: Vec<u32>,
    /// Earlier jobs of other tasks in the job's agent's list (practice
    /// elsewhere, for skills with transfer).
    other_in_list: Vec<u32>,
    agent_previous_of_job: Vec<u32>,
    done_per_task: Vec<Tally>,
    list_epoch: u64,
    has_successor: Vec<bool>,
    agent_of: Vec<u32>,
    position: Vec<u32>,
    last: Vec<u32>,
    candidates: Vec<(u32, f64)>,
}

/// The entries of row `slot` of a compressed list whose rows start at
/// `starts` (with one more start than rows, the last being the length).
fn row(starts: &[u32], slot: usize) -> std::ops::Range<usize> {
    starts[slot] as usize..starts[slot + 1] as usize
}

impl Plan {
    /// Compiles a schedule of `problem`.
    pub fn new(problem: &Problem, schedule: &Schedule) -> Plan {
        let mut plan = Plan::default();
        plan.rebuild(problem, schedule);
        plan
    }

    /// Compiles a schedule of `problem` into this plan, reusing its buffers:
    /// the same plan as [`Plan::new`], without allocating once the buffers
    /// have grown (a search compiles many schedules of one size).
    pub fn rebuild(&mut self, problem: &Problem, schedule: &Schedule) {
        let order = schedule.topological_order();
        let n = order.len();
        let scratch = &mut self.scratch;
        self.slot_of_job.clear();
        self.slot_of_job.resize(n, 0);
        for (slot, &job) in order.iter().enumerate() {
            self.slot_of_job[job.index()] = slot as u32;
        }
        // The repetition number of each job: its agent's practice at the task plus
        // the number of earlier jobs of the same task in the agent's list.
        scratch.repetition_in_list.clear();
        scratch.repetition_in_list.resize(n, 0);
        // Jobs of other tasks before each job count only with transfer; without
        // it the search's many rebuilds skip the table.
        let transfer = problem.has_transfer();
        scratch.other_in_list.clear();
        if transfer {
            scratch.other_in_list.resize(n, 0);
        }
        scratch.agent_previous_of_job.clear();
        scratch.agent_previous_of_job.resize(n, NO_SLOT);
        scratch
            .done_per_task
            .resize(problem.tasks().len(), Tally::default());
        for list in schedule.lists() {
            scratch.list_epoch += 1;
            for (i, &job) in list.iter().enumerate() {
                let task = problem.job(job).task.index();
                let same = scratch.done_per_task[task].next(scratch.list_epoch);
                scratch.repetition_in_list[job.index()] = same;
                if transfer {
                    scratch.other_in_list[job.index()] = i as u32 - same;
                }
                if i > 0 {
                    scratch.agent_previous_of_job[job.index()] =
                        self.slot_of_job[list[i - 1].index()];
                }
            }
        }
        self.job_of_slot.clear();
        self.job_of_slot.extend_from_slice(order);
        for v in [&mut self.agent_previous, &mut self.pred_start] {
            v.clear();
        }
        self.pred_slot.clear();
        self.pred_wait.clear();
        for v in [&mut self.mean, &mut self.sd, &mut self.min, &mut self.max] {
            v.clear();
        }
        self.repetition.clear();
        self.input_slot.clear();
        self.input_wait.clear();
        self.pred_start.push(0);
        for &job in order {
            let spec = problem.job(job);
            let agent = schedule.agent_of(job);
            let skill = problem
                .skill(agent, spec.task)
                .expect("a valid schedule assigns jobs to skilled agents");
            let n_before = scratch.repetition_in_list[job.index()];
            self.agent_previous
                .push(scratch.agent_previous_of_job[job.index()]);
            for &(before, wait) in problem.predecessors(job) {
                self.pred_slot.push(self.slot_of_job[before.index()]);
                self.pred_wait.push(wait);
            }
            self.pred_start.push(self.pred_slot.len() as u32);
            self.mean.push(
                problem
                    .job_mean(
                        agent,
                        spec.task,
                        n_before,
                        scratch.other_in_list.get(job.index()).copied().unwrap_or(0),
                    )
                    .expect("a valid schedule assigns jobs to skilled agents"),
            );
            self.sd.push(skill.sd);
            self.min.push(spec.min);
            self.max.push(spec.max);
            self.repetition
                .push(u64::from(skill.practice) + u64::from(n_before));
        }
        self.prune_inputs(schedule, problem.agents().len());
        let scratch = &mut self.scratch;
        scratch.has_successor.clear();
        scratch.has_successor.resize(n, false);
        for s in 0..n {
            if self.agent_previous[s] != NO_SLOT {
                scratch.has_successor[self.agent_previous[s] as usize] = true;
            }
        }
        for &p in &self.pred_slot {
            scratch.has_successor[p as usize] = true;
        }
        self.sinks.clear();
        self.sinks
            .extend((0..n as u32).filter(|&s| !scratch.has_successor[s as usize]));
        self.deadlines.clear();
        let slot_of_job = &self.slot_of_job;
        self.deadlines
            .extend(problem.deadlines().iter().map(|d| match *d {
                Deadline::Absolute { job, by } => SlotDeadline::Absolute {
                    slot: slot_of_job[job.index()],
                    by,
                },
                Deadline::Relative { from, to, within } => SlotDeadline::Relative {
                    from: slot_of_job[from.index()],
                    to: slot_of_job[to.index()],
                    within,
                },
            }));
    }

    /// Number of jobs (slots).
    pub fn len(&self) -> usize {
        self.job_of_slot.len()
    }
    /// True when the schedule has no jobs.
    pub fn is_empty(&self) -> bool {
        self.job_of_slot.is_empty()
    }
    /// The job in a slot.
    pub fn job(&self, slot: usize) -> JobId {
        self.job_of_slot[slot]
    }
    /// The slot of a job.
    pub fn slot(&self, job: JobId) -> usize {
        self.slot_of_job[job.index()] as usize
    }
    /// Learning-curve mean of each slot's duration (before clamping).
    pub fn curve_means(&self) -> &[f64] {
        &self.mean
    }
    /// Standard deviation of each slot's duration (before clamping).
    pub fn sds(&self) -> &[f64] {
        &self.sd
    }
    /// Lower clamp of each slot's duration.
    pub fn mins(&self) -> &[f64] {
        &self.min
    }
    /// Upper clamp of each slot's duration.
    pub fn maxs(&self) -> &[f64] {
        &self.max
    }
    /// The agent's repetition number of the task, for each slot (practice included).
    pub fn repetitions(&self) -> &[u64] {
        &self.repetition
    }
    /// The problem's deadlines, in problem order, in slot indices.
    pub fn deadlines(&self) -> &[SlotDeadline] {
        &self.deadlines
    }

    /// The slot of the previous job of the same agent, if any.
    #[inline]
    pub fn agent_previous(&self, slot: usize) -> Option<usize> {
        let p = self.agent_previous[slot];
        (p != NO_SLOT).then_some(p as usize)
    }
    /// The precedences into a slot: the slots that must finish first, and the waits.
    #[inline]
    pub fn predecessors(&self, slot: usize) -> (&[u32], &[f64]) {
        let range = row(&self.pred_start, slot);
        (&self.pred_slot[range.clone()], &self.pred_wait[range])
    }
    /// The inputs of a slot's start that can matter, as slots and waits: the
    /// agent's previous job (wait 0) and the precedences, with two reductions
    /// that leave every start time unchanged in every outcome. A slot listed
    /// twice keeps only its largest wait. An input `(p, w_p)` is dropped when
    /// another input `(q, w_q)` has `p` among its ancestors and
    /// `w_p <= w_q + min(q)`: then `finish(q) >= finish(p) + min(q)`, since
    /// durations never fall below their `min`, so `p` can never be the latest.
    /// Evaluators that treat the inputs of a max as independent rely on this:
    /// an input and its own descendant are as dependent as can be.
    #[inline]
    pub fn inputs(&self, slot: usize) -> (&[u32], &[f64]) {
        let range = row(&self.input_start, slot);
        (&self.input_slot[range.clone()], &self.input_wait[range])
    }

    /// Computes the pruned inputs of every slot (see [`Plan::inputs`]).
    ///
    /// Ancestry is tested through each agent's chain: `last[s * agents + g]` is
    /// one plus the position, in agent `g`'s list, of the latest job of `g` that
    /// is an ancestor of slot `s` or `s` itself (0 for none). Since an agent's
    /// jobs form a chain, `p` is an ancestor-or-self of `q` exactly when
    /// `position(p) < last[q][agent(p)]`. Cost: agents words per slot.
    fn prune_inputs(&mut self, schedule: &Schedule, n_agents: usize) {
        let n = self.len();
        let PlanScratch {
            agent_of,
            position,
            last,
            candidates,
            ..
        } = &mut self.scratch;
        agent_of.clear();
        position.clear();
        for &job in &self.job_of_slot {
            agent_of.push(schedule.agent_of(job).0);
            position.push(schedule.position_of(job) as u32);
        }
        last.clear();
        last.resize(n * n_agents, 0);
        candidates.clear();
        self.input_start.clear();
        self.input_start.push(0);
        for s in 0..n {
            candidates.clear();
            if self.agent_previous[s] != NO_SLOT {
                candidates.push((self.agent_previous[s], 0.0));
            }
            for p in row(&self.pred_start, s) {
                let (slot, wait) = (self.pred_slot[p], self.pred_wait[p]);
                match candidates.iter_mut().find(|(c, _)| *c == slot) {
                    Some(existing) => existing.1 = existing.1.max(wait),
                    None => candidates.push((slot, wait)),
                }
            }
            // The ancestry of s: the union of its candidates' ancestries.
            let row_start = s * n_agents;
            for &(c, _) in candidates.iter() {
                let c = c as usize;
                for g in 0..n_agents {
                    let v = last[c * n_agents + g];
                    if v > last[row_start + g] {
                        last[row_start + g] = v;
                    }
                }
            }
            let own = row_start + agent_of[s] as usize;
            last[own] = last[own].max(position[s] + 1);
            for (i, &(p, w_p)) in candidates.iter().enumerate() {
                let dominated = candidates.iter().enumerate().any(|(j, &(q, w_q))| {
                    if i == j {
                        return false;
                    }
                    let ancestor = position[p as usize]
                        < last[q as usize * n_agents + agent_of[p as usize] as usize];
                    ancestor && w_p <= w_q + self.min[q as usize]
                });
                if !dominated {
                    self.input_slot.push(p);
                    self.input_wait.push(w_p);
                }
            }
            self.input_start.push(self.input_slot.len() as u32);
        }
    }

    /// Slots that nothing waits for; the makespan is the largest of their finishes.
    pub fn sinks(&self) -> &[u32] {
        &self.sinks
    }

    /// The makespan and the mean finish time with every duration at its
    /// nominal value, the curve mean clamped to the job's bounds (no special
    /// functions: for screening and tie-breaking in a search), using the
    /// caller's buffers.
    pub fn nominal_makespan_and_mean_finish(
        &self,
        start: &mut Vec<f64>,
        finish: &mut Vec<f64>,
    ) -> (f64, f64) {
        let n = self.len();
        start.resize(n, 0.0);
        finish.resize(n, 0.0);
        let makespan = self.propagate(
            |s| self.mean[s].clamp(self.min[s], self.max[s]),
            start,
            finish,
        );
        let mean = finish.iter().sum::<f64>() / n.max(1) as f64;
        (makespan, mean)
    }

    /// Expected duration of each slot's job: the mean of the clamped normal.
    pub fn expected_durations(&self) -> Vec<f64> {
        (0..self.len())
            .map(|s| normal::clamped_mean(self.mean[s], self.sd[s], self.min[s], self.max[s]))
            .collect()
    }

    /// One forward pass: fills slot-indexed `start` and `finish` for the
    /// duration that `duration(slot)` gives each slot, and returns the makespan.
    ///
    /// `duration` is called once per slot, in slot order, which lets the Monte
    /// Carlo evaluator draw durations inside the pass.
    #[inline]
    pub fn propagate(
        &self,
        mut duration: impl FnMut(usize) -> f64,
        start: &mut [f64],
        finish: &mut [f64],
    ) -> f64 {
        let mut makespan = 0.0f64;
        for s in 0..self.len() {
            let previous = self.agent_previous[s];
            let mut t = if previous == NO_SLOT {
                0.0
            } else {
                finish[previous as usize]
            };
            for p in row(&self.pred_start, s) {
                let release =
                    precedence_release(finish[self.pred_slot[p] as usize], self.pred_wait[p]);
                t = t.max(release);
            }
            start[s] = t;
            let f = t + duration(s);
            finish[s] = f;
            makespan = makespan.max(f);
        }
        makespan
    }

    /// A draw of slot `s`'s duration for a standard normal deviate `z`.
    #[inline]
    pub fn sampled_duration(&self, s: usize, z: f64) -> f64 {
        clamp_duration(self.mean[s] + self.sd[s] * z, self.min[s], self.max[s])
    }

    /// Times with every duration at its expected value, indexed by job.
    pub fn expected_timing(&self) -> Timing {
        let durations = self.expected_durations();
        self.timing_for(&durations)
    }

    /// Times for the given slot-indexed durations, indexed by job.
    pub fn timing_for(&self, durations: &[f64]) -> Timing {
        let n = self.len();
        let mut start = vec![0.0; n];
        let mut finish = vec![0.0; n];
        let makespan = self.propagate(|s| durations[s], &mut start, &mut finish);
        let mut timing = Timing {
            start: vec![0.0; n],
            finish: vec![0.0; n],
            makespan,
            deadline_slack: Vec::new(),
        };
        for s in 0..n {
            let job = self.job_of_slot[s].index();
            timing.start[job] = start[s];
            timing.finish[job] = finish[s];
        }
        timing.deadline_slack = self
            .deadlines
            .iter()
            .map(|d| d.slack(&start, &finish))
            .collect();
        timing
    }
}

/// Start and finish of every job (indexed by [`JobId`]) for one set of durations.
#[derive(Clone, Debug, PartialEq)]
pub struct Timing {
    /// Start of each job.
    pub start: Vec<f64>,
    /// Finish of each job.
    pub finish: Vec<f64>,
    /// The largest finish (0 for an empty schedule).
    pub makespan: f64,
    /// Slack of each deadline, in problem order (negative when missed).
    pub deadline_slack: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::generated_problem;
    use crate::search::greedy::randomized;
    use rand::SeedableRng;

    fn same(a: &Plan, b: &Plan) {
        assert_eq!(a.job_of_slot, b.job_of_slot);
        assert_eq!(a.slot_of_job, b.slot_of_job);
        assert_eq!(a.agent_previous, b.agent_previous);
        assert_eq!(a.pred_start, b.pred_start);
        assert_eq!(a.pred_slot, b.pred_slot);
        assert_eq!(a.pred_wait, b.pred_wait);
        assert_eq!(a.mean, b.mean);
        assert_eq!(a.sd, b.sd);
        assert_eq!(a.min, b.min);
        assert_eq!(a.max, b.max);
        assert_eq!(a.repetition, b.repetition);
        assert_eq!(a.deadlines, b.deadlines);
        assert_eq!(a.sinks, b.sinks);
        assert_eq!(a.input_start, b.input_start);
        assert_eq!(a.input_slot, b.input_slot);
        assert_eq!(a.input_wait, b.input_wait);
    }

    #[test]
    fn a_rebuilt_plan_is_the_plan_new_builds() {
        // One plan rebuilt over schedules of problems of different sizes,
        // larger first, so stale entries would show.
        let mut plan = Plan::default();
        for (jobs, agents, seed) in [(80, 5, 1), (30, 3, 2), (50, 2, 3)] {
            let problem = generated_problem(jobs, agents, seed);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            for _ in 0..5 {
                let schedule = randomized(&problem, &mut rng);
                plan.rebuild(&problem, &schedule);
                same(&plan, &Plan::new(&problem, &schedule));
            }
        }
    }

    #[test]
    fn the_tabled_means_are_the_curve_means() {
        let problem = generated_problem(40, 3, 4);
        for (a, _) in problem.agents().iter().enumerate() {
            let agent = crate::ids::AgentId::from_index(a);
            for (t, _) in problem.tasks().iter().enumerate() {
                let task = crate::ids::TaskId::from_index(t);
                match problem.skill(agent, task) {
                    // Within the table and beyond it.
                    Some(skill) => {
                        for n in [0, 1, 2, 5, 39, 1_000, 5_000] {
                            assert_eq!(
                                problem.repetition_mean(agent, task, n).unwrap().to_bits(),
                                skill.mean_of_repetition(n).to_bits()
                            );
                        }
                    }
                    None => assert_eq!(problem.repetition_mean(agent, task, 0), None),
                }
            }
        }
    }
}
