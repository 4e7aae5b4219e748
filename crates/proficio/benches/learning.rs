//! Cost of one update of a person's curve by each estimator, and of fitting a
//! prior (`cargo bench -p proficio --bench learning`).
//!
//! Targets: a Kalman update at most 10 µs, any estimator's update at most 1 ms.
//! `estimate` is what `proficio update` does per observed skill once the
//! observations are in: the batch estimators refit every observation so far.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix3, Vector3};
use proficio::format::SkillEntry;
use proficio::learning::curve;
use proficio::learning::posterior::map_fit;
use proficio::learning::prior::{PersonData, TaskData, fit_task_prior};
use proficio::learning::{
    Estimator, KalmanConfig, KalmanState, PopulationPrior, Posterior, PosteriorConfig, PriorConfig,
    Sample, SkillState,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn prior() -> PopulationPrior {
    PopulationPrior {
        log_mean: Vector3::new(60f64.ln(), 40f64.ln(), 0.4f64.ln()),
        log_covariance: Matrix3::from_diagonal(&Vector3::new(0.032, 0.05, 0.05)),
        noise_sd: 6.0,
        people: 50,
    }
}

fn history(n: usize, seed: u64) -> Vec<Sample> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let truth = Vector3::new(66.0, 35.0, 0.45);
    (0..n)
        .map(|p| {
            let z: f64 = StandardNormal.sample(&mut rng);
            Sample {
                p: p as f64,
                y: curve::value(&truth, p as f64) + 6.0 * z,
            }
        })
        .collect()
}

fn state_with(n: usize) -> SkillState {
    let entry = SkillEntry {
        agent: "ann".into(),
        task: "weld".into(),
        c: 60.0,
        k: 40.0,
        beta: 0.4,
        sd: 6.0,
        practice: 0,
        extra: Default::default(),
    };
    let mut state = SkillState::default_for(&entry, proficio::format::AgentKind::Human);
    state.population = prior();
    for s in history(n, 3) {
        state.observe(s.p, s.y, &KalmanConfig::default());
    }
    state
}

fn bench_updates(c: &mut Criterion) {
    let mut group = c.benchmark_group("update");
    let kalman = state_with(3).kalman;
    group.bench_function("kalman", |b| {
        b.iter(|| {
            let mut k: KalmanState = black_box(kalman);
            k.update(black_box(3.0), black_box(71.0), &KalmanConfig::default());
            black_box(k.mean)
        })
    });
    let config = PosteriorConfig::default();
    for n in [1usize, 5, 20] {
        let h = history(n, 5);
        let p = prior();
        group.bench_with_input(BenchmarkId::new("map", n), &h, |b, h| {
            b.iter(|| black_box(map_fit(black_box(&p), black_box(h))))
        });
        group.bench_with_input(BenchmarkId::new("posterior-predict", n), &h, |b, h| {
            b.iter(|| {
                let post = Posterior::new(black_box(&p), black_box(h), &config);
                black_box(post.predict(n as f64))
            })
        });
        let state = state_with(n);
        for estimator in [Estimator::Map, Estimator::Posterior] {
            group.bench_with_input(
                BenchmarkId::new(format!("estimate-{}", estimator.as_str()), n),
                &state,
                |b, state| b.iter(|| black_box(state.estimate(estimator, n as f64, &config))),
            );
        }
    }
    group.finish();
}

fn bench_prior(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let p = prior();
    let l = p.log_covariance.cholesky().unwrap().l();
    let task = TaskData {
        name: "weld".into(),
        people: (0..50)
            .map(|i| {
                let z = Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng));
                let theta = (p.log_mean + l * z).map(f64::exp);
                PersonData {
                    name: format!("p{i}"),
                    durations: (0..20u32)
                        .map(|r| {
                            let e: f64 = StandardNormal.sample(&mut rng);
                            (r, curve::value(&theta, f64::from(r)) + 6.0 * e)
                        })
                        .collect(),
                    elsewhere: Vec::new(),
                }
            })
            .collect(),
    };
    let mut group = c.benchmark_group("prior");
    group.sample_size(10);
    for bootstrap in [0usize, 100] {
        let config = PriorConfig {
            bootstrap,
            ..PriorConfig::default()
        };
        group.bench_with_input(
            BenchmarkId::new("50x20 bootstrap", bootstrap),
            &task,
            |b, task| b.iter(|| black_box(fit_task_prior(task, &config).unwrap())),
        );
    }
    group.finish();
}

criterion_group!(benches, bench_updates, bench_prior);
criterion_main!(benches);
