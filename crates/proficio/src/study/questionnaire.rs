//! The paper's questionnaire hypotheses, H2 to H4: does the scheduling
//! strategy change how much people trust the robot's schedules (H2), how
//! fluently they feel the team worked (H3) and how difficult they found the
//! work (H4)?
//!
//! The paper fits one linear mixed-effects model per scale, with the session
//! (two people) as a random effect and, as fixed effects, the strategy, the
//! person's total time over the session's rounds and the difference in
//! completion times between the two participants. Here, for each scale:
//!
//! - `score ~ strategy + total + difference + (1 | session)` fitted by REML
//!   ([`stats::random_intercept_reml`]): `strategy` in treatment contrasts
//!   against the first strategy of the study file, `total` the person's total
//!   recorded duration in the study file (seconds), `difference` the absolute
//!   difference between that total and the mean of the session's other
//!   respondents' totals (for the usual two people, the absolute difference of
//!   their totals). The F test of strategy has Satterthwaite's denominator
//!   degrees of freedom, as R's lmerTest gives them;
//! - Shapiro-Wilk on the model's conditional residuals;
//! - Levene's test of the scores across strategies, median-centred
//!   (Brown-Forsythe, `car::leveneTest`'s default);
//! - Tukey's HSD of the scores between strategies (`TukeyHSD(aov(score ~
//!   strategy))`).
//!
//! A test that cannot be computed is absent with the reason ([`Outcome`]).
//! Where the paper reports a figure, it is carried beside ours
//! ([`PaperFigures`]).

use std::collections::HashMap;

use serde::Serialize;

use super::{Outcome, StudyRow};
use crate::error::InputError;
use crate::stats::{self, FTest, Levene, ShapiroWilk};
use crate::survey::{Scale, ScoredRow};

/// One fixed effect of a fitted model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FixedEffect {
    /// The term: `(intercept)`, `strategy NAME`, `total (s)`, `difference (s)`.
    pub term: String,
    /// Its estimate.
    pub estimate: f64,
    /// Its standard error.
    pub se: f64,
}

/// The fitted mixed model of one scale.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MixedModel {
    /// The fixed effects, in the model's order.
    pub fixed: Vec<FixedEffect>,
    /// The sd of the sessions' random intercepts.
    pub session_sd: f64,
    /// The residual sd.
    pub residual_sd: f64,
    /// `-2` times the REML log-likelihood at the optimum (lme4's "REML criterion").
    pub reml_criterion: f64,
    /// The F test that every strategy term is 0; absent with one strategy.
    pub strategy: Option<FTest>,
}

/// One pair of Tukey's HSD.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TukeyComparison {
    /// The first strategy (in the study's order).
    pub a: String,
    /// The second.
    pub b: String,
    /// `mean(b) - mean(a)`, as R's row `b-a`.
    pub diff: f64,
    /// The 95% family-wise interval's lower end.
    pub lower: f64,
    /// Its upper end.
    pub upper: f64,
    /// The adjusted p-value.
    pub p_adj: f64,
}

/// What the paper reports for a scale's hypothesis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaperFigures {
    /// Shapiro-Wilk's p-value on the residuals.
    pub shapiro_p: Option<f64>,
    /// Levene's p-value.
    pub levene_p: Option<f64>,
    /// The p-value of strategy in the model.
    pub strategy_p: Option<f64>,
    /// A Tukey comparison it reports: the strategies and the p-value.
    pub tukey: Option<(String, String, f64)>,
    /// The finding, in the paper's words as restated.
    pub finding: &'static str,
}

/// One strategy's scores on a scale.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScaleSummary {
    /// The strategy.
    pub strategy: String,
    /// Respondents.
    pub n: usize,
    /// Mean score.
    pub mean: f64,
    /// Sample sd of the scores (absent for one).
    pub sd: Option<f64>,
}

/// The analysis of one scale.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScaleAnalysis {
    /// The hypothesis: `H2`, `H3` or `H4`.
    pub hypothesis: &'static str,
    /// The scale.
    pub scale: Scale,
    /// Scores by strategy.
    pub by_strategy: Vec<ScaleSummary>,
    /// The mixed model.
    pub model: Outcome<MixedModel>,
    /// Shapiro-Wilk on the model's residuals.
    pub residual_normality: Outcome<ShapiroWilk>,
    /// Levene's test across strategies.
    pub levene: Outcome<Levene>,
    /// Tukey's HSD between strategies.
    pub tukey: Outcome<Vec<TukeyComparison>>,
    /// The paper's figures for this hypothesis.
    pub paper: PaperFigures,
}

/// The questionnaire analysis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct QuestionnaireAnalysis {
    /// People whose questionnaire was analysed.
    pub respondents: usize,
    /// Their sessions.
    pub sessions: usize,
    /// The reference strategy of the model's contrasts.
    pub reference: Option<String>,
    /// What the analysis had to assume (sessions of one respondent, a
    /// covariate dropped).
    pub notes: Vec<String>,
    /// H2 (trust), H3 (fluency), H4 (difficulty).
    pub scales: Vec<ScaleAnalysis>,
}

/// The hypotheses in the paper's order, with the paper's figures.
fn hypotheses() -> [(&'static str, Scale, PaperFigures); 3] {
    [
        (
            "H2",
            Scale::Trust,
            PaperFigures {
                shapiro_p: Some(0.4783),
                levene_p: Some(0.052),
                strategy_p: Some(0.08603),
                tukey: None,
                finding: "marginal: annealed highest, then explore-exploit, exploit lowest",
            },
        ),
        (
            "H3",
            Scale::Fluency,
            PaperFigures {
                shapiro_p: Some(0.7418),
                levene_p: Some(0.20963),
                strategy_p: Some(0.0438),
                tukey: Some(("exploit".into(), "explore-exploit".into(), 0.0227)),
                finding: "significant: explore-exploit above exploit",
            },
        ),
        (
            "H4",
            Scale::Difficulty,
            PaperFigures {
                shapiro_p: None,
                levene_p: None,
                strategy_p: None,
                tukey: None,
                finding: "no significant difference between strategies",
            },
        ),
    ]
}

/// A respondent with the model's covariates.
struct Respondent<'a> {
    row: &'a ScoredRow,
    session: usize,
    strategy: usize,
    total: f64,
    difference: f64,
}

/// Analyses the questionnaires `survey` of the study `rows` (module
/// documentation). Errors name the survey's line: a session that is not in
/// the study, a strategy that differs from the study's, a person without a
/// job in the session.
pub fn analyze_questionnaire(
    rows: &[StudyRow],
    survey: &[ScoredRow],
) -> Result<QuestionnaireAnalysis, InputError> {
    let place = |r: &ScoredRow| {
        if r.line > 0 {
            format!("line {}", r.line)
        } else {
            "survey row".into()
        }
    };
    // The study's strategies in order, each session's strategy, and each
    // (session, agent)'s total time.
    let mut strategies: Vec<&str> = Vec::new();
    let mut strategy_of: HashMap<&str, &str> = HashMap::new();
    let mut totals: HashMap<(&str, &str), f64> = HashMap::new();
    for row in rows {
        if !strategies.contains(&row.strategy.as_str()) {
            strategies.push(&row.strategy);
        }
        strategy_of.insert(&row.session, &row.strategy);
        *totals.entry((&row.session, &row.agent)).or_insert(0.0) += row.duration;
    }
    let mut sessions: Vec<&str> = Vec::new();
    let mut respondents: Vec<Respondent> = Vec::with_capacity(survey.len());
    for r in survey {
        let Some(&strategy) = strategy_of.get(r.session.as_str()) else {
            return Err(InputError::Invalid {
                place: place(r),
                message: format!("session `{}` is not in the study file", r.session),
            });
        };
        if strategy != r.strategy {
            return Err(InputError::Invalid {
                place: place(r),
                message: format!(
                    "session `{}` has strategy `{}` here but `{strategy}` in the study file",
                    r.session, r.strategy
                ),
            });
        }
        let Some(&total) = totals.get(&(r.session.as_str(), r.person.as_str())) else {
            return Err(InputError::Invalid {
                place: place(r),
                message: format!(
                    "`{}` has no job in session `{}` of the study file",
                    r.person, r.session
                ),
            });
        };
        let session = match sessions.iter().position(|s| *s == r.session) {
            Some(i) => i,
            None => {
                sessions.push(&r.session);
                sessions.len() - 1
            }
        };
        respondents.push(Respondent {
            row: r,
            session,
            strategy: strategies
                .iter()
                .position(|s| *s == strategy)
                .expect("every session's strategy is listed"),
            total,
            difference: 0.0,
        });
    }
    let mut notes = Vec::new();
    let mut alone = 0;
    for s in 0..sessions.len() {
        let members: Vec<usize> = (0..respondents.len())
            .filter(|&i| respondents[i].session == s)
            .collect();
        if members.len() < 2 {
            alone += 1;
            continue;
        }
        for &i in &members {
            let others: Vec<f64> = members
                .iter()
                .filter(|&&j| j != i)
                .map(|&j| respondents[j].total)
                .collect();
            respondents[i].difference = (respondents[i].total - stats::mean(&others)).abs();
        }
    }
    if alone > 0 {
        notes.push(format!(
            "{alone} session(s) with one respondent: their difference is taken as 0"
        ));
    }
    // The strategies with respondents, in the study's order.
    let present: Vec<usize> = (0..strategies.len())
        .filter(|&g| respondents.iter().any(|r| r.strategy == g))
        .collect();
    let use_difference = respondents.iter().any(|r| r.difference > 0.0);
    if !use_difference && !respondents.is_empty() {
        notes.push("every difference is 0: the model leaves `difference` out".into());
    }

    let scales = hypotheses()
        .into_iter()
        .map(|(hypothesis, scale, paper)| {
            let scores: Vec<f64> = respondents.iter().map(|r| r.row.scores.of(scale)).collect();
            let groups: Vec<Vec<f64>> = present
                .iter()
                .map(|&g| {
                    respondents
                        .iter()
                        .zip(&scores)
                        .filter(|(r, _)| r.strategy == g)
                        .map(|(_, &y)| y)
                        .collect()
                })
                .collect();
            let names: Vec<&str> = present.iter().map(|&g| strategies[g]).collect();
            let (model, residual_normality) =
                mixed_model(&respondents, &scores, &present, &names, use_difference);
            ScaleAnalysis {
                hypothesis,
                scale,
                by_strategy: names
                    .iter()
                    .zip(&groups)
                    .map(|(name, g)| ScaleSummary {
                        strategy: name.to_string(),
                        n: g.len(),
                        mean: stats::mean(g),
                        sd: stats::sample_sd(g),
                    })
                    .collect(),
                model,
                residual_normality,
                levene: levene(&groups),
                tukey: tukey(&groups, &names),
                paper,
            }
        })
        .collect();
    Ok(QuestionnaireAnalysis {
        respondents: respondents.len(),
        sessions: sessions.len(),
        reference: present.first().map(|&g| strategies[g].to_string()),
        notes,
        scales,
    })
}

fn not_computed(e: impl std::fmt::Display) -> String {
    format!("not computed: {e}")
}

/// The mixed model of one scale and Shapiro-Wilk on its residuals.
fn mixed_model(
    respondents: &[Respondent],
    scores: &[f64],
    present: &[usize],
    names: &[&str],
    use_difference: bool,
) -> (Outcome<MixedModel>, Outcome<ShapiroWilk>) {
    let mut terms = vec!["(intercept)".to_string()];
    terms.extend(names.iter().skip(1).map(|n| format!("strategy {n}")));
    let strategy_columns: Vec<usize> = (1..names.len()).collect();
    terms.push("total (s)".into());
    if use_difference {
        terms.push("difference (s)".into());
    }
    let x: Vec<Vec<f64>> = respondents
        .iter()
        .map(|r| {
            let mut row = vec![1.0];
            row.extend(
                present
                    .iter()
                    .skip(1)
                    .map(|&g| f64::from(u8::from(r.strategy == g))),
            );
            row.push(r.total);
            if use_difference {
                row.push(r.difference);
            }
            row
        })
        .collect();
    let group: Vec<usize> = respondents.iter().map(|r| r.session).collect();
    match stats::random_intercept_reml(scores, &x, &group) {
        Ok(fit) => {
            let strategy = (!strategy_columns.is_empty()).then(|| fit.f_test(&strategy_columns));
            let normality = match stats::shapiro_wilk(&fit.residuals) {
                Ok(sw) => Outcome::computed(sw),
                Err(e) => Outcome::absent(not_computed(e)),
            };
            let model = MixedModel {
                fixed: terms
                    .into_iter()
                    .zip(fit.beta.iter().zip(&fit.se))
                    .map(|(term, (&estimate, &se))| FixedEffect { term, estimate, se })
                    .collect(),
                session_sd: fit.group_sd,
                residual_sd: fit.residual_sd,
                reml_criterion: fit.reml_criterion,
                strategy,
            };
            (Outcome::computed(model), normality)
        }
        Err(e) => {
            let why = not_computed(e);
            (Outcome::absent(why.clone()), Outcome::absent(why))
        }
    }
}

fn levene(groups: &[Vec<f64>]) -> Outcome<Levene> {
    let slices: Vec<&[f64]> = groups.iter().map(Vec::as_slice).collect();
    match stats::levene(&slices) {
        Ok(l) => Outcome::computed(l),
        Err(e) => Outcome::absent(not_computed(e)),
    }
}

fn tukey(groups: &[Vec<f64>], names: &[&str]) -> Outcome<Vec<TukeyComparison>> {
    let slices: Vec<&[f64]> = groups.iter().map(Vec::as_slice).collect();
    match stats::tukey_hsd(&slices, 0.95) {
        Ok(pairs) => Outcome::computed(
            pairs
                .into_iter()
                .map(|p| TukeyComparison {
                    a: names[p.a].to_string(),
                    b: names[p.b].to_string(),
                    diff: p.diff,
                    lower: p.lower,
                    upper: p.upper,
                    p_adj: p.p_adj,
                })
                .collect(),
        ),
        Err(e) => Outcome::absent(not_computed(e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::survey::synthetic::{StrategyEffect, SyntheticSurvey};
    use crate::survey::{Scores, parse_survey_csv, write_survey_csv};

    fn job(session: &str, strategy: &str, agent: &str, duration: f64) -> StudyRow {
        StudyRow {
            session: session.into(),
            strategy: strategy.into(),
            round: 1,
            agent: agent.into(),
            task: "kit".into(),
            duration,
            finish: None,
        }
    }

    fn scored(session: &str, strategy: &str, person: &str, v: [f64; 3]) -> ScoredRow {
        ScoredRow {
            session: session.into(),
            strategy: strategy.into(),
            person: person.into(),
            scores: Scores {
                fluency: v[0],
                trust: v[1],
                difficulty: v[2],
            },
            line: 0,
        }
    }

    /// Six sessions of two people and a robot, three per strategy.
    fn study() -> (Vec<StudyRow>, Vec<ScoredRow>) {
        let mut rows = Vec::new();
        let mut survey = Vec::new();
        let people = [
            (
                "s1",
                "x",
                [100.0, 130.0],
                [[5.0, 4.0, 3.0], [4.5, 4.25, 3.5]],
            ),
            (
                "s2",
                "x",
                [120.0, 110.0],
                [[5.5, 5.0, 2.0], [6.0, 4.5, 2.5]],
            ),
            ("s3", "x", [90.0, 150.0], [[4.0, 3.5, 4.0], [3.5, 3.0, 4.5]]),
            (
                "s4",
                "y",
                [105.0, 100.0],
                [[6.0, 5.5, 3.0], [6.5, 6.0, 2.0]],
            ),
            (
                "s5",
                "y",
                [140.0, 95.0],
                [[5.0, 5.0, 3.5], [5.5, 4.75, 3.0]],
            ),
            (
                "s6",
                "y",
                [115.0, 125.0],
                [[6.5, 6.0, 2.5], [5.75, 5.5, 3.0]],
            ),
        ];
        for (session, strategy, totals, scores) in people {
            for (person, (total, v)) in ["ann", "bob"].iter().zip(totals.iter().zip(scores)) {
                // Two jobs each, so that totals are sums.
                rows.push(job(session, strategy, person, total * 0.25));
                rows.push(job(session, strategy, person, total * 0.75));
                survey.push(scored(session, strategy, person, v));
            }
            rows.push(job(session, strategy, "robot", 40.0));
        }
        (rows, survey)
    }

    #[test]
    fn the_model_is_the_papers_with_totals_and_differences_from_the_study() {
        let (rows, survey) = study();
        let q = analyze_questionnaire(&rows, &survey).unwrap();
        assert_eq!((q.respondents, q.sessions), (12, 6));
        assert_eq!(q.reference.as_deref(), Some("x"));
        assert!(q.notes.is_empty());
        let hypotheses: Vec<(&str, Scale)> =
            q.scales.iter().map(|s| (s.hypothesis, s.scale)).collect();
        assert_eq!(
            hypotheses,
            [
                ("H2", Scale::Trust),
                ("H3", Scale::Fluency),
                ("H4", Scale::Difficulty)
            ]
        );
        // The same model built by hand: intercept, y, total, |difference|.
        let totals = [
            100.0, 130.0, 120.0, 110.0, 90.0, 150.0, 105.0, 100.0, 140.0, 95.0, 115.0, 125.0,
        ];
        let x: Vec<Vec<f64>> = totals
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                let other = totals[i ^ 1];
                vec![f64::from(u8::from(i >= 6)), t, (t - other).abs()]
            })
            .map(|v| vec![1.0, v[0], v[1], v[2]])
            .collect();
        let group: Vec<usize> = (0..12).map(|i| i / 2).collect();
        let trust: Vec<f64> = survey.iter().map(|r| r.scores.trust).collect();
        let direct = stats::random_intercept_reml(&trust, &x, &group).unwrap();
        let model = q.scales[0].model.result.as_ref().unwrap();
        let terms: Vec<&str> = model.fixed.iter().map(|f| f.term.as_str()).collect();
        assert_eq!(
            terms,
            ["(intercept)", "strategy y", "total (s)", "difference (s)"]
        );
        for (f, (b, se)) in model.fixed.iter().zip(direct.beta.iter().zip(&direct.se)) {
            assert_eq!((f.estimate, f.se), (*b, *se));
        }
        assert_eq!(model.session_sd, direct.group_sd);
        let f = model.strategy.unwrap();
        let t = direct.f_test(&[1]);
        assert_eq!((f.f, f.df2, f.p), (t.f, t.df2, t.p));
        assert_eq!(f.df1, 1.0);
        // Levene and Tukey on the scores by strategy, as the stats module gives them.
        let groups: [&[f64]; 2] = [&trust[..6], &trust[6..]];
        let levene = stats::levene(&groups).unwrap();
        assert_eq!(q.scales[0].levene.result.unwrap().f, levene.f);
        let tukey = q.scales[0].tukey.result.as_ref().unwrap();
        assert_eq!((tukey[0].a.as_str(), tukey[0].b.as_str()), ("x", "y"));
        let expected = stats::mean(&trust[6..]) - stats::mean(&trust[..6]);
        assert!((tukey[0].diff - expected).abs() < 1e-12);
        assert!(q.scales[0].residual_normality.result.is_some());
        // The paper's figures ride along.
        assert_eq!(q.scales[1].paper.strategy_p, Some(0.0438));
    }

    #[test]
    fn survey_rows_that_do_not_match_the_study_are_refused_by_line() {
        let (rows, survey) = study();
        type Change = fn(&mut ScoredRow);
        let cases: [(Change, &str); 3] = [
            (
                |r| r.session = "s9".into(),
                "line 4: session `s9` is not in the study file",
            ),
            (
                |r| r.strategy = "y".into(),
                "line 4: session `s2` has strategy `y` here but `x` in the study file",
            ),
            (
                |r| r.person = "cleo".into(),
                "line 4: `cleo` has no job in session `s2` of the study file",
            ),
        ];
        for (change, expected) in cases {
            let mut survey = survey.clone();
            survey[2].line = 4;
            change(&mut survey[2]);
            let message = analyze_questionnaire(&rows, &survey)
                .unwrap_err()
                .to_string();
            assert!(message.starts_with(expected), "{message}");
        }
    }

    #[test]
    fn a_lone_respondent_is_noted_and_one_strategy_has_no_strategy_test() {
        let (rows, mut survey) = study();
        survey.remove(1);
        let q = analyze_questionnaire(&rows, &survey).unwrap();
        assert!(
            q.notes[0].starts_with("1 session(s) with one respondent"),
            "{:?}",
            q.notes
        );
        let only_x: Vec<ScoredRow> = survey.into_iter().filter(|r| r.strategy == "x").collect();
        let q = analyze_questionnaire(&rows, &only_x).unwrap();
        let model = q.scales[0].model.result.as_ref().unwrap();
        assert!(model.strategy.is_none());
        assert!(q.scales[0].tukey.result.is_none());
        assert!(q.scales[0].tukey.reason.is_some());
    }

    #[test]
    fn a_synthetic_strategy_effect_is_found_and_none_is_found_without_one() {
        // 40 sessions of two per strategy; y gets +1 fluency. The effect is
        // about 2.5 times the sd of a session's mean score, so over 40
        // sessions per strategy the F test's p is far below 0.001.
        let mut rows = Vec::new();
        for strategy in ["x", "y"] {
            for s in 0..40 {
                let session = format!("{strategy}{s}");
                rows.push(job(&session, strategy, "ann", 300.0 + s as f64));
                rows.push(job(&session, strategy, "bob", 280.0 + 2.0 * s as f64));
            }
        }
        let people = vec!["ann".to_string(), "bob".to_string()];
        let analyse = |effects: Vec<StrategyEffect>| {
            let generator = SyntheticSurvey {
                effects,
                ..SyntheticSurvey::default()
            };
            let csv = write_survey_csv(&generator.answers(&rows, &people, 9));
            analyze_questionnaire(&rows, &parse_survey_csv(&csv).unwrap()).unwrap()
        };
        let q = analyse(vec![StrategyEffect {
            strategy: "y".into(),
            fluency: 1.0,
            trust: 0.0,
            difficulty: 0.0,
        }]);
        let fluency = &q.scales[1];
        let p = fluency.model.result.as_ref().unwrap().strategy.unwrap().p;
        assert!(p < 1e-3, "{p}");
        assert!(fluency.tukey.result.as_ref().unwrap()[0].p_adj < 1e-3);
        let estimate = fluency.model.result.as_ref().unwrap().fixed[1].estimate;
        assert!((0.6..1.4).contains(&estimate), "{estimate}");
        // Trust had no effect: its estimate is within 3 of its standard errors.
        let trust = q.scales[0].model.result.as_ref().unwrap();
        assert!(trust.fixed[1].estimate.abs() < 3.0 * trust.fixed[1].se);
    }
}
