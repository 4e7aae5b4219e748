//! A validated schedule: who does each job, in what order.
//!
//! A [`Schedule`] holds the decisions only (each agent's list of jobs); the
//! derived times live in [`crate::timing`]. Building one checks everything
//! `FORMAT.md` asks of a schedule and computes the topological order of the
//! combined graph (agent order plus precedences) once, for every evaluator.

use crate::error::InputError;
use crate::format::{AgentLists, FORMAT_VERSION, ScheduleFile};
use crate::graph::topological_order;
use crate::ids::{AgentId, JobId};
use crate::model::Problem;

/// Each agent's jobs in order, valid for one problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// `lists[agent]` is the agent's jobs in execution order.
    lists: Vec<Vec<JobId>>,
    /// The agent each job is assigned to.
    assignment: Vec<AgentId>,
    /// Each job's place in its agent's list.
    position: Vec<u32>,
    /// The jobs in a topological order of agent order plus precedences.
    order: Vec<JobId>,
}

impl Schedule {
    /// Parses a schedule from JSON text and validates it against `problem`.
    pub fn from_json(problem: &Problem, text: &str) -> Result<Schedule, InputError> {
        Schedule::from_file(problem, &crate::parse::from_text(text)?)
    }

    /// Validates a schedule file against `problem`.
    pub fn from_file(problem: &Problem, file: &ScheduleFile) -> Result<Schedule, InputError> {
        let mut lists = vec![Vec::new(); problem.agents().len()];
        for (agent_name, jobs) in &file.agents.0 {
            let agent = problem.agent_by_name(agent_name).ok_or_else(|| {
                InputError::unknown_reference(
                    format!("agents.{agent_name}"),
                    "agent",
                    agent_name.clone(),
                )
            })?;
            let list: &mut Vec<JobId> = &mut lists[agent.index()];
            for (i, job_name) in jobs.iter().enumerate() {
                let job = problem.job_by_name(job_name).ok_or_else(|| {
                    InputError::unknown_reference(
                        format!("agents.{agent_name}[{i}]"),
                        "job",
                        job_name.clone(),
                    )
                })?;
                list.push(job);
            }
        }
        Schedule::new(problem, lists)
    }

    /// Builds a schedule from each agent's list (indexed by agent) and validates it.
    pub fn new(problem: &Problem, lists: Vec<Vec<JobId>>) -> Result<Schedule, InputError> {
        let n = problem.jobs().len();
        if lists.len() != problem.agents().len() {
            return Err(InputError::Invalid {
                place: "agents".into(),
                message: format!(
                    "{} agent lists for {} agents",
                    lists.len(),
                    problem.agents().len()
                ),
            });
        }
        let place =
            |agent: usize, i: usize| format!("agents.{}[{i}]", problem.agents()[agent].name);
        let mut assignment = vec![AgentId(u32::MAX); n];
        let mut position = vec![0u32; n];
        for (a, list) in lists.iter().enumerate() {
            for (i, &job) in list.iter().enumerate() {
                if job.index() >= n {
                    return Err(InputError::unknown_reference(
                        place(a, i),
                        "job",
                        job.to_string(),
                    ));
                }
                let name = &problem.job(job).name;
                if assignment[job.index()].0 != u32::MAX {
                    let first = assignment[job.index()].index();
                    return Err(InputError::JobListedTwice {
                        place: place(a, i),
                        job: name.clone(),
                        first: place(first, position[job.index()] as usize),
                    });
                }
                let task = problem.job(job).task;
                if problem.skill(AgentId::from_index(a), task).is_none() {
                    return Err(InputError::NotSkilled {
                        place: place(a, i),
                        agent: problem.agents()[a].name.clone(),
                        job: name.clone(),
                        task: problem.task(task).name.clone(),
                    });
                }
                assignment[job.index()] = AgentId::from_index(a);
                position[job.index()] = i as u32;
            }
        }
        if let Some(missing) = assignment.iter().position(|a| a.0 == u32::MAX) {
            return Err(InputError::JobMissing {
                job: problem.jobs()[missing].name.clone(),
            });
        }
        let order = match kahn_order(problem, &lists, &assignment, &position) {
            Some(order) => order,
            // A cycle: the general routine names it.
            None => combined_order(problem, &lists)?,
        };
        Ok(Schedule {
            lists,
            assignment,
            position,
            order,
        })
    }

    /// The schedule in the version-1 file format, agents in problem order, idle agents left out.
    pub fn to_file(&self, problem: &Problem) -> ScheduleFile {
        let lists = self
            .lists
            .iter()
            .enumerate()
            .filter(|(_, list)| !list.is_empty())
            .map(|(a, list)| {
                (
                    problem.agents()[a].name.clone(),
                    list.iter().map(|&j| problem.job(j).name.clone()).collect(),
                )
            })
            .collect();
        ScheduleFile {
            version: FORMAT_VERSION,
            agents: AgentLists(lists),
            pinned: Vec::new(),
        }
    }

    /// The agent's jobs in execution order.
    pub fn jobs_of(&self, agent: AgentId) -> &[JobId] {
        &self.lists[agent.index()]
    }
    /// Every agent's list, indexed by agent.
    pub fn lists(&self) -> &[Vec<JobId>] {
        &self.lists
    }
    /// The agent a job is assigned to.
    pub fn agent_of(&self, job: JobId) -> AgentId {
        self.assignment[job.index()]
    }
    /// The job's place in its agent's list (0 for the first).
    pub fn position_of(&self, job: JobId) -> usize {
        self.position[job.index()] as usize
    }
    /// The jobs in a topological order of agent order plus precedences.
    pub fn topological_order(&self) -> &[JobId] {
        &self.order
    }
}

/// Kahn's algorithm on agent order plus precedences without building the
/// graph (each job has at most one agent successor; precedence successors are
/// static), in the same release order as [`combined_order`]. `None` on a cycle.
fn kahn_order(
    problem: &Problem,
    lists: &[Vec<JobId>],
    assignment: &[AgentId],
    position: &[u32],
) -> Option<Vec<JobId>> {
    let n = problem.jobs().len();
    let mut indegree: Vec<u32> = (0..n)
        .map(|j| {
            let job = JobId::from_index(j);
            problem.predecessors(job).len() as u32 + u32::from(position[j] > 0)
        })
        .collect();
    let mut order = Vec::with_capacity(n);
    let mut ready: std::collections::VecDeque<JobId> = (0..n)
        .filter(|&j| indegree[j] == 0)
        .map(JobId::from_index)
        .collect();
    while let Some(job) = ready.pop_front() {
        order.push(job);
        for &s in problem.successors(job) {
            indegree[s.index()] -= 1;
            if indegree[s.index()] == 0 {
                ready.push_back(s);
            }
        }
        let list = &lists[assignment[job.index()].index()];
        if let Some(&next) = list.get(position[job.index()] as usize + 1) {
            indegree[next.index()] -= 1;
            if indegree[next.index()] == 0 {
                ready.push_back(next);
            }
        }
    }
    (order.len() == n).then_some(order)
}

/// Topological order of the graph whose edges are the precedences and each
/// agent's consecutive jobs; a cycle here means the orders contradict the
/// precedences (the precedences alone are acyclic, which the problem checked).
fn combined_order(problem: &Problem, lists: &[Vec<JobId>]) -> Result<Vec<JobId>, InputError> {
    let n = problem.jobs().len();
    let mut successors: Vec<Vec<u32>> = vec![Vec::new(); n];
    for p in problem.precedences() {
        successors[p.before.index()].push(p.after.0);
    }
    for list in lists {
        for pair in list.windows(2) {
            successors[pair[0].index()].push(pair[1].0);
        }
    }
    match topological_order(&successors) {
        Ok(order) => Ok(order.into_iter().map(JobId).collect()),
        Err(cycle) => Err(InputError::OrderCycle {
            jobs: cycle
                .iter()
                .map(|&j| problem.jobs()[j as usize].name.clone())
                .collect(),
        }),
    }
}
