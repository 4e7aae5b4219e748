//! Exploration strategies: how much a round's schedule trades makespan for
//! trying people at tasks, and what the robot says about it.
//!
//! The paper's study compared three strategies, all through the weight
//! `lambda` of the diversity term `z2` (`search::objective::diversity_term`):
//!
//! | strategy | rounds 2.. |
//! | --- | --- |
//! | `exploit` | `lambda = 0`: the fastest schedule by the current estimates |
//! | `explore-exploit` | `lambda = 50` (scaled, below) in every round |
//! | `annealed` | `lambda = 50` (scaled) in the first half of the rounds (`round <= ceil(rounds / 2)`), then 0 |
//! | `thompson` | ours: posterior sampling over the remaining rounds (below); the last round exploits |
//!
//! Round 1 of every strategy is the fastest schedule under the prior, which
//! splits the work about equally between people of equal prior skill, as the
//! study's first round did.
//!
//! **Scaling `lambda`.** The paper weighs `lambda = 50` against makespans of
//! about 360 s. `z2` is a count of repetitions (how unevenly practice is spread),
//! so `lambda` is in seconds per repetition and has to grow with the length of
//! the work to keep the same trade: a session uses
//! `lambda = 50 * M / 360`, where `M` is the expected makespan of its first
//! round's schedule under the prior ([`PAPER_LAMBDA`], [`PAPER_MAKESPAN`]).
//!
//! **Posterior sampling over the remaining rounds** (`thompson`). Repetition
//! counts say nothing of where exploring pays; the learning model's
//! uncertainty does, and so does the number of rounds left to profit from what
//! a trial teaches. In round `r` of `R` (`r < R`), each person's curve at each
//! task is drawn once from the posterior of its parameters, and the round's
//! schedule is the first round of the fastest plan for the drawn curves over
//! the `R - r + 1` rounds that remain (`super::horizon::unroll`: practice
//! counts on through the rounds, so a trial is weighed against the practice it
//! costs and gives). This is posterior sampling for reinforcement learning
//! (Osband, Russo and Van Roy, 2013) with the round as the step: a person whose
//! speed at a task is uncertain is sometimes drawn fast and tried there, one
//! whose speed is known is drawn where the estimate is, and a trial late in the
//! session needs a large drawn advantage to pay. The search for the drawn plan
//! starts from the exploiting schedule repeated in every remaining round, so it
//! departs from exploiting only where the draw makes that pay (a search that
//! starts elsewhere on the larger problem measured worse). The last round
//! exploits the estimates. A drawn schedule that misses a deadline under the estimates,
//! where the exploiting one meets them, is replaced by the exploiting one.

/// The weight of the diversity term in the paper's explore-exploit strategy.
pub const PAPER_LAMBDA: f64 = 50.0;

/// The makespan, seconds, against which the paper set [`PAPER_LAMBDA`].
pub const PAPER_MAKESPAN: f64 = 360.0;

/// The robot's opening line of a session (round 1).
pub const OPENING: &str =
    "Hi. We will be investigating a different schedule approach today in this session.";

/// What the robot says before a schedule chosen by exploring.
pub const EXPLORING: &str =
    "We're going to try to mix it up and see how people do. Here's the new schedule.";

/// What the robot says before a schedule chosen by exploiting.
pub const EXPLOITING: &str =
    "Based on the time you took in the previous round, I think this should be the new schedule.";

/// A session's exploration strategy.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Strategy {
    /// `lambda = 0`: always the fastest schedule by the current estimates.
    #[default]
    Exploit,
    /// The paper's `lambda = 50` (scaled) in every round.
    ExploreExploit,
    /// Explore in the first half of the rounds, exploit in the second.
    Annealed,
    /// Posterior sampling over the remaining rounds; the last round exploits.
    Thompson,
    /// A front end's own strategy: each round is planned as by [`Strategy::Exploit`]
    /// until the front end chooses otherwise with
    /// [`Session::choose`](super::Session::choose). Not in [`Strategy::ALL`]
    /// (nothing can draw it or run it alone), and its name `custom` is read
    /// back only from session documents.
    Custom,
}

/// What a strategy does in one round.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoundMode {
    /// Whether the round explores (and the robot says so).
    pub explore: bool,
    /// The diversity weight in the paper's units (multiply by the session's scale).
    pub paper_lambda: f64,
    /// For Thompson sampling: the share of the posterior spread the draw keeps
    /// (0: the estimates themselves).
    pub temperature: f64,
}

impl RoundMode {
    const EXPLOIT: RoundMode = RoundMode {
        explore: false,
        paper_lambda: 0.0,
        temperature: 0.0,
    };
}

impl Strategy {
    /// Every strategy, in report order.
    pub const ALL: [Strategy; 4] = [
        Strategy::Exploit,
        Strategy::ExploreExploit,
        Strategy::Annealed,
        Strategy::Thompson,
    ];

    /// The name used in files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Strategy::Exploit => "exploit",
            Strategy::ExploreExploit => "explore-exploit",
            Strategy::Annealed => "annealed",
            Strategy::Thompson => "thompson",
            Strategy::Custom => "custom",
        }
    }

    /// The strategy of a name, if any.
    pub fn from_name(name: &str) -> Option<Strategy> {
        Strategy::ALL.into_iter().find(|s| s.as_str() == name)
    }

    /// The strategy of a name in a session document: one of [`Strategy::ALL`]
    /// or `custom`.
    pub fn from_document_name(name: &str) -> Option<Strategy> {
        if name == Strategy::Custom.as_str() {
            Some(Strategy::Custom)
        } else {
            Strategy::from_name(name)
        }
    }

    /// The study's random assignment of a session to a strategy: one draw,
    /// uniform over [`Strategy::ALL`], from the session's seed (so a recorded
    /// seed says which strategy was drawn).
    pub fn draw(seed: u64) -> Strategy {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x005E_ED0F_5781_7E67);
        Strategy::ALL[rng.random_range(0..Strategy::ALL.len())]
    }

    /// What the strategy does in `round` (from 1) of `rounds`, with the
    /// paper's weight in its exploring rounds.
    pub fn mode(self, round: u32, rounds: u32) -> RoundMode {
        self.mode_with(round, rounds, PAPER_LAMBDA)
    }

    /// [`Strategy::mode`] with `paper_lambda` (in the paper's units) as the
    /// weight of the exploring rounds of `explore-exploit` and `annealed`
    /// (a session's `settings.lambda`).
    pub fn mode_with(self, round: u32, rounds: u32, paper_lambda: f64) -> RoundMode {
        if round <= 1 {
            return RoundMode::EXPLOIT;
        }
        let explore = RoundMode {
            explore: true,
            paper_lambda,
            temperature: 0.0,
        };
        match self {
            Strategy::Exploit | Strategy::Custom => RoundMode::EXPLOIT,
            Strategy::ExploreExploit => explore,
            Strategy::Annealed if round <= rounds.div_ceil(2) => explore,
            Strategy::Annealed => RoundMode::EXPLOIT,
            Strategy::Thompson if round < rounds => RoundMode {
                explore: true,
                paper_lambda: 0.0,
                temperature: 1.0,
            },
            Strategy::Thompson => RoundMode::EXPLOIT,
        }
    }
}

/// The robot's announcement of round `round`'s schedule: the opening line in
/// round 1, then the line for an exploring or an exploiting update.
pub fn announcement(round: u32, explore: bool) -> &'static str {
    if round <= 1 {
        OPENING
    } else if explore {
        EXPLORING
    } else {
        EXPLOITING
    }
}

/// The factor that turns the paper's `lambda` into a session's, for a session
/// whose first round's expected makespan is `makespan` seconds: `makespan / 360`.
pub fn lambda_scale(makespan: f64) -> f64 {
    if makespan.is_finite() && makespan > 0.0 {
        makespan / PAPER_MAKESPAN
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `strategy` announces in `round` of a five-round session.
    fn announced(strategy: Strategy, round: u32) -> &'static str {
        announcement(round, strategy.mode(round, 5).explore)
    }

    #[test]
    fn names_round_trip() {
        for s in Strategy::ALL {
            assert_eq!(Strategy::from_name(s.as_str()), Some(s));
            assert_eq!(Strategy::from_document_name(s.as_str()), Some(s));
        }
        assert_eq!(Strategy::from_name("custom"), None);
        assert_eq!(
            Strategy::from_document_name("custom"),
            Some(Strategy::Custom)
        );
        assert_eq!(Strategy::from_name("random"), None);
    }

    #[test]
    fn a_drawn_strategy_follows_its_seed_and_every_strategy_is_drawn() {
        assert_eq!(Strategy::draw(7), Strategy::draw(7));
        let drawn: Vec<Strategy> = (0..64).map(Strategy::draw).collect();
        for s in Strategy::ALL {
            assert!(drawn.contains(&s), "{s:?} never drawn in 64 seeds");
        }
        assert!(!drawn.contains(&Strategy::Custom));
    }

    #[test]
    fn every_strategy_opens_with_the_prior_split() {
        for s in Strategy::ALL {
            assert_eq!(s.mode(1, 5), RoundMode::EXPLOIT);
            assert_eq!(announcement(1, s.mode(1, 5).explore), OPENING);
        }
    }

    #[test]
    fn the_modes_follow_the_paper() {
        let lambdas = |s: Strategy| {
            (1..=5)
                .map(|r| s.mode(r, 5).paper_lambda)
                .collect::<Vec<_>>()
        };
        assert_eq!(lambdas(Strategy::Exploit), [0.0; 5]);
        assert_eq!(
            lambdas(Strategy::ExploreExploit),
            [0.0, 50.0, 50.0, 50.0, 50.0]
        );
        // Five rounds: rounds 1 to 3 are the first half.
        assert_eq!(lambdas(Strategy::Annealed), [0.0, 50.0, 50.0, 0.0, 0.0]);
        assert_eq!(announced(Strategy::Annealed, 3), EXPLORING);
        assert_eq!(announced(Strategy::Annealed, 4), EXPLOITING);
    }

    #[test]
    fn thompson_samples_until_the_last_round() {
        let t: Vec<f64> = (2..=5)
            .map(|r| Strategy::Thompson.mode(r, 5).temperature)
            .collect();
        assert_eq!(t, [1.0, 1.0, 1.0, 0.0]);
        assert_eq!(announced(Strategy::Thompson, 5), EXPLOITING);
        assert_eq!(announced(Strategy::Thompson, 2), EXPLORING);
        // A two-round session has nothing to sample for after the first.
        assert!(!Strategy::Thompson.mode(2, 2).explore);
    }

    #[test]
    fn lambda_scales_with_the_makespan() {
        assert_eq!(50.0 * lambda_scale(360.0), 50.0);
        assert_eq!(50.0 * lambda_scale(720.0), 100.0);
        assert_eq!(lambda_scale(f64::NAN), 1.0);
    }
}
