//! `solve` with three generations on small generated problems: it returns a
//! schedule file that reads back as a valid schedule of the problem.

#![no_main]

use libfuzzer_sys::fuzz_target;
use proficio::Schedule;
use proficio::search::solve::{SolveConfig, solve, start_from};

fuzz_target!(|data: &[u8]| {
    let Some((problem, _, seed)) = proficio_fuzz::small_problem(data) else {
        return;
    };
    let config = SolveConfig {
        population: 4,
        generations: Some(3),
        seed,
        ..SolveConfig::default()
    };
    let start = start_from(&problem, None, &[]).expect("no start, no pins");
    let solution = solve(&problem, &config, start, &mut |_| {}).expect("the options are in range");
    let score = &solution.result.best.score;
    assert!(score.z.is_finite(), "objective {}", score.z);
    assert!(
        score.excess.is_finite() && score.excess >= 0.0,
        "excess {}",
        score.excess
    );
    Schedule::from_file(&problem, &solution.file).expect("the solved schedule reads back");
});
