//! What a CP model holds fixed: the agents of pinned jobs (and, in a repair,
//! of every job outside the free set) and the orders among them that are
//! constants of the model.

use crate::ids::JobId;
use crate::model::Problem;
use crate::schedule::Schedule;

use super::{CpConfig, CpError};

/// The jobs whose agent is fixed and the orders that are constants.
pub(super) struct Frame {
    /// The fixed agent of each job, if any.
    pub(super) agent: Vec<Option<usize>>,
    /// Pairs `(i, j)`: `i` before `j` on their common (fixed) agent.
    pub(super) order: Vec<(usize, usize)>,
    /// Per agent, its pinned prefix (every other job on it comes later).
    pub(super) heads: Vec<Vec<usize>>,
}

impl Frame {
    /// The frame of `config`'s pins (every job free otherwise).
    pub(super) fn pinned(problem: &Problem, config: &CpConfig) -> Result<Frame, CpError> {
        let n = problem.jobs().len();
        let m = problem.agents().len();
        let mut frame = Frame {
            agent: vec![None; n],
            order: Vec::new(),
            heads: vec![Vec::new(); m],
        };
        if config.pinned.is_empty() {
            return Ok(frame);
        }
        let Some(warm) = &config.warm_start else {
            return Err(CpError::PinsNeedWarmStart);
        };
        let mut depth = vec![0usize; m];
        for &job in &config.pinned {
            if job.index() >= n {
                return Err(CpError::UnknownJob {
                    index: job.index(),
                    jobs: n,
                });
            }
            let a = warm.agent_of(job).index();
            depth[a] = depth[a].max(warm.position_of(job) + 1);
        }
        for (a, list) in warm.lists().iter().enumerate() {
            let head: Vec<usize> = list[..depth[a]].iter().map(|j| j.index()).collect();
            for w in head.windows(2) {
                frame.order.push((w[0], w[1]));
            }
            for &j in &head {
                frame.agent[j] = Some(a);
            }
            frame.heads[a] = head;
        }
        Ok(frame)
    }

    /// Fixes every job outside `free` to its agent in `schedule`, in its order.
    pub(super) fn keep(
        &mut self,
        problem: &Problem,
        schedule: &Schedule,
        free: &[JobId],
    ) -> Result<(), CpError> {
        let n = problem.jobs().len();
        let mut is_free = vec![false; n];
        for &job in free {
            if job.index() >= n {
                return Err(CpError::UnknownJob {
                    index: job.index(),
                    jobs: n,
                });
            }
            is_free[job.index()] = true;
        }
        for (a, list) in schedule.lists().iter().enumerate() {
            let kept: Vec<usize> = list
                .iter()
                .map(|j| j.index())
                .filter(|&j| !is_free[j])
                .collect();
            for &j in &kept {
                self.agent[j] = Some(a);
            }
            for w in kept.windows(2) {
                self.order.push((w[0], w[1]));
            }
        }
        Ok(())
    }
}
