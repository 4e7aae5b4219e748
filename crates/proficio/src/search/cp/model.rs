//! Building the CP model of the parent module's documentation ("The model")
//! from a surrogate and a frame: the start, finish and assignment variables,
//! the precedences, deadlines and loads, the order literals of jobs that may
//! share an agent, edge finding over the jobs fixed to one agent, and the
//! clauses that make every start semi-active.

use pumpkin_core::Solver;
use pumpkin_core::predicate;
use pumpkin_core::variables::{AffineView, DomainId, Literal, TransformableVariable};
use pumpkin_propagators::disjunctive::ArgDisjunctiveTask;

use super::CpError;
use super::frame::Frame;
use super::surrogate::Data;

/// The solver's integer variables as the model uses them.
pub(super) type Var = AffineView<DomainId>;

/// The CP model of the module documentation, built and ready to solve.
pub(super) struct Model {
    pub(super) solver: Solver,
    pub(super) start: Vec<Var>,
    pub(super) finish: Vec<Var>,
    /// Per job, its possible agents with their assignment literals.
    pub(super) x: Vec<Vec<(usize, Literal)>>,
    pub(super) c: Var,
    /// The horizon and the static lower bound, in CP units.
    pub(super) horizon: i64,
    pub(super) lower: i64,
}

impl Model {
    /// `Ok(None)` when some job's window is empty for makespans up to the horizon.
    pub(super) fn build(
        data: &Data,
        frame: &Frame,
        horizon: Option<i64>,
    ) -> Result<Option<Model>, CpError> {
        let (n, m) = (data.n, data.m);
        let fits = |v: i64| -> Result<i32, CpError> {
            i32::try_from(v).map_err(|_| CpError::Unrepresentable(format!("time {v}")))
        };
        // Possible agents: skilled, and the fixed one when there is one.
        let possible: Vec<Vec<usize>> = (0..n)
            .map(|j| {
                (0..m)
                    .filter(|&a| data.d(j, a).is_some())
                    .filter(|&a| frame.agent[j].is_none_or(|f| f == a))
                    .collect()
            })
            .collect();
        if possible.iter().any(Vec::is_empty) {
            return Ok(None);
        }
        let fastest: Vec<i64> = (0..n)
            .map(|j| {
                possible[j]
                    .iter()
                    .filter_map(|&a| data.d(j, a))
                    .min()
                    .unwrap_or(0)
            })
            .collect();
        let mut est = vec![0i64; n];
        for &j in &data.topo {
            for &(p, w) in &data.preds[j] {
                est[j] = est[j].max(est[p] + fastest[p] + w);
            }
        }
        let mut tail = vec![0i64; n];
        for &j in data.topo.iter().rev() {
            for &(p, w) in &data.preds[j] {
                tail[p] = tail[p].max(w + fastest[j] + tail[j]);
            }
        }
        let chain = (0..n)
            .map(|j| est[j] + fastest[j] + tail[j])
            .max()
            .unwrap_or(0);
        let work: i64 = fastest.iter().sum();
        let lower = chain.max((work + m as i64 - 1) / m.max(1) as i64);
        let trivial: i64 = (0..n)
            .map(|j| {
                possible[j]
                    .iter()
                    .filter_map(|&a| data.d(j, a))
                    .max()
                    .unwrap_or(0)
            })
            .sum::<i64>()
            + data
                .preds
                .iter()
                .flatten()
                .map(|&(_, w)| w.max(0))
                .sum::<i64>();
        let horizon = horizon.unwrap_or(trivial).min(trivial);
        fits(horizon)?;
        let mut latest: Vec<i64> = (0..n)
            .map(|j| (horizon - tail[j]).min(data.due[j].unwrap_or(i64::MAX)))
            .collect();
        for &j in data.topo.iter().rev() {
            for &(p, w) in &data.preds[j] {
                latest[p] = latest[p].min(latest[j] - fastest[j] - w);
            }
        }
        if (0..n).any(|j| latest[j] - fastest[j] < est[j]) || lower > horizon {
            return Ok(None);
        }
        let possible: Vec<Vec<usize>> = (0..n)
            .map(|j| {
                possible[j]
                    .iter()
                    .copied()
                    .filter(|&a| est[j] + data.d(j, a).unwrap_or(0) <= latest[j])
                    .collect()
            })
            .collect();

        let mut solver = Solver::default();
        let tag = solver.new_constraint_tag();
        let truth = solver.get_true_literal();
        let var_of = |lit: Literal| lit.get_integer_variable();
        let c = solver
            .new_bounded_integer(fits(lower)?, fits(horizon)?)
            .scaled(1);
        let mut start = Vec::with_capacity(n);
        let mut finish = Vec::with_capacity(n);
        let mut x: Vec<Vec<(usize, Literal)>> = Vec::with_capacity(n);
        for j in 0..n {
            let s = solver
                .new_bounded_integer(fits(est[j])?, fits(latest[j] - fastest[j])?)
                .scaled(1);
            start.push(s);
            if possible[j].len() == 1 {
                let a = possible[j][0];
                x.push(vec![(a, truth)]);
                finish.push(s.offset(fits(data.d(j, a).unwrap_or(0))?));
            } else {
                let f = solver
                    .new_bounded_integer(fits(est[j] + fastest[j])?, fits(latest[j])?)
                    .scaled(1);
                finish.push(f);
                let options: Vec<(usize, Literal)> = possible[j]
                    .iter()
                    .map(|&a| (a, solver.new_literal()))
                    .collect();
                let terms: Vec<Var> = options.iter().map(|&(_, l)| var_of(l)).collect();
                solver
                    .add_constraint(pumpkin_constraints::equals(terms, 1, tag))
                    .post();
                for &(a, lit) in &options {
                    let d = fits(data.d(j, a).unwrap_or(0))?;
                    solver
                        .add_constraint(pumpkin_constraints::equals(vec![f, s.scaled(-1)], d, tag))
                        .implied_by(lit);
                }
                x.push(options);
            }
        }
        let x_of = |j: usize, a: usize| -> Option<Literal> {
            x[j].iter().find(|(b, _)| *b == a).map(|&(_, l)| l)
        };
        let leq = |solver: &mut Solver, terms: Vec<Var>, rhs: i64| -> Result<(), CpError> {
            solver
                .add_constraint(pumpkin_constraints::less_than_or_equals(
                    terms,
                    fits(rhs)?,
                    tag,
                ))
                .post();
            Ok(())
        };
        for j in 0..n {
            for &(p, w) in &data.preds[j] {
                leq(&mut solver, vec![finish[p], start[j].scaled(-1)], -w)?;
            }
            leq(&mut solver, vec![finish[j], c.scaled(-1)], -tail[j])?;
            if let Some(by) = data.due[j] {
                leq(&mut solver, vec![finish[j]], by)?;
            }
        }
        for &(from, to, within) in &data.relative {
            leq(
                &mut solver,
                vec![finish[to], start[from].scaled(-1)],
                within,
            )?;
        }
        for a in 0..m {
            let mut terms = vec![c.scaled(-1)];
            let mut fixed = 0;
            for j in 0..n {
                if let (Some(lit), Some(d)) = (x_of(j, a), data.d(j, a)) {
                    if lit == truth {
                        fixed += d;
                    } else {
                        terms.push(var_of(lit).scaled(fits(d)?));
                    }
                }
            }
            leq(&mut solver, terms, -fixed)?;
            // Edge finding over the jobs that can only go to this agent.
            let tasks: Vec<ArgDisjunctiveTask<Var>> = (0..n)
                .filter(|&j| possible[j] == [a])
                .filter_map(|j| {
                    let d = data.d(j, a)?;
                    (d > 0).then(|| ArgDisjunctiveTask {
                        start_time: start[j],
                        processing_time: d as i32,
                    })
                })
                .collect();
            if tasks.len() >= 2 {
                solver
                    .add_constraint(pumpkin_constraints::disjunctive_strict(tasks, tag))
                    .post();
            }
        }

        // Order literals: before[i * n + j] means i before j on a common agent.
        let shared = |i: usize, j: usize| -> Vec<usize> {
            possible[i]
                .iter()
                .copied()
                .filter(|a| possible[j].contains(a))
                .collect()
        };
        let mut before: Vec<Option<Literal>> = vec![None; n * n];
        for i in 0..n {
            for j in i + 1..n {
                let common = shared(i, j);
                if common.is_empty() {
                    continue;
                }
                if data.reach[i * n + j] {
                    before[i * n + j] = Some(truth);
                    before[j * n + i] = Some(!truth);
                    continue;
                }
                if data.reach[j * n + i] {
                    before[j * n + i] = Some(truth);
                    before[i * n + j] = Some(!truth);
                    continue;
                }
                let (bij, bji) = (solver.new_literal(), solver.new_literal());
                solver
                    .add_constraint(pumpkin_constraints::less_than_or_equals(
                        vec![finish[i], start[j].scaled(-1)],
                        0,
                        tag,
                    ))
                    .implied_by(bij);
                solver
                    .add_constraint(pumpkin_constraints::less_than_or_equals(
                        vec![finish[j], start[i].scaled(-1)],
                        0,
                        tag,
                    ))
                    .implied_by(bji);
                for a in common {
                    let (Some(xi), Some(xj)) = (x_of(i, a), x_of(j, a)) else {
                        continue;
                    };
                    solver.add_clause(
                        [
                            xi.get_false_predicate(),
                            xj.get_false_predicate(),
                            bij.get_true_predicate(),
                            bji.get_true_predicate(),
                        ],
                        tag,
                    );
                }
                before[i * n + j] = Some(bij);
                before[j * n + i] = Some(bji);
            }
        }
        // Orders fixed by pins and by repair.
        for &(i, j) in &frame.order {
            match before[i * n + j] {
                Some(lit) => solver.add_clause([lit.get_true_predicate()], tag),
                None => return Ok(None),
            }
        }
        for (a, head) in frame.heads.iter().enumerate() {
            let Some(&last) = head.last() else {
                continue;
            };
            for q in 0..n {
                if head.contains(&q) {
                    continue;
                }
                let Some(xq) = x_of(q, a) else {
                    continue;
                };
                match before[last * n + q] {
                    Some(lit) => {
                        solver.add_clause([xq.get_false_predicate(), lit.get_true_predicate()], tag)
                    }
                    None => solver.add_clause([xq.get_false_predicate()], tag),
                }
            }
        }

        // Semi-active starts: each start equals one of its inputs.
        for j in 0..n {
            let mut clause = vec![predicate![start[j] <= 0]];
            for &(p, w) in &data.preds[j] {
                let e = solver.new_literal();
                solver
                    .add_constraint(pumpkin_constraints::less_than_or_equals(
                        vec![start[j], finish[p].scaled(-1)],
                        fits(w)?,
                        tag,
                    ))
                    .implied_by(e);
                clause.push(e.get_true_predicate());
            }
            for i in 0..n {
                let Some(bij) = before[i * n + j] else {
                    continue;
                };
                if i == j || bij == !truth {
                    continue;
                }
                let g = solver.new_literal();
                solver
                    .add_constraint(pumpkin_constraints::less_than_or_equals(
                        vec![start[j], finish[i].scaled(-1)],
                        0,
                        tag,
                    ))
                    .implied_by(g);
                solver.add_clause([g.get_false_predicate(), bij.get_true_predicate()], tag);
                for &(a, xj) in &x[j] {
                    match x_of(i, a) {
                        Some(xi) => solver.add_clause(
                            [
                                g.get_false_predicate(),
                                xj.get_false_predicate(),
                                xi.get_true_predicate(),
                            ],
                            tag,
                        ),
                        None => solver
                            .add_clause([g.get_false_predicate(), xj.get_false_predicate()], tag),
                    }
                }
                clause.push(g.get_true_predicate());
            }
            solver.add_clause(clause, tag);
        }
        Ok(Some(Model {
            solver,
            start,
            finish,
            x,
            c,
            horizon,
            lower,
        }))
    }
}
