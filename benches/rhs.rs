//! Right-hand side, one Dormand–Prince step, one IMEX step, and the IMEX
//! factorisation and block solve on the Table 2 string
//! (5 m elements in drill pipe, 1 m in the collar, the 0.25 m bit), on 1 and
//! 2 threads; and the right-hand side of that string in the J well.
//! Run: `cargo bench -p drillstring-bench --bench rhs`. Figures go to BENCHMARKS.md.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use drillstring::integrate::{ArkImex, DormandPrince, StepLimits, Stepper, Tolerances};
use drillstring::model::{Grid, Model, Params, SurveyStation};
use drillstring::testing::{table2_spec, whirling_state};

/// Tolerances so loose that every step is accepted at its first attempt:
/// a benchmarked step is then exactly one attempt of the given size, whatever
/// its error from this violent state (at the run's tolerances some attempts
/// are rejected and retried shorter, which measured the retries instead).
fn one_attempt_tolerances(model: &Model) -> Tolerances {
    Tolerances { rtol: 0.5, atol: model.atol_vector([1e3; 6]) }
}

/// Times `iters` single steps, each from the same state `y` at t = 10 s
/// (the restart untimed) with the step size `size` sets: every iteration
/// the same work. Stepping on from the last iteration's state instead
/// drifted (an IMEX step 1.8 ms in one run, 3 ms in another).
fn one_step_each<T: Stepper>(
    iters: u64,
    stepper: &mut T,
    model: &mut Model,
    y: &[f64],
    size: impl Fn(&mut T),
) -> std::time::Duration {
    let mut total = std::time::Duration::ZERO;
    for _ in 0..iters {
        stepper.reset(model, 10.0, y);
        size(stepper);
        let start = std::time::Instant::now();
        stepper.step(model, f64::INFINITY).unwrap();
        total += start.elapsed();
    }
    total
}

fn bench(c: &mut Criterion) {
    let grid = Grid::build(&table2_spec(None)).unwrap();
    let mut model = Model::new(grid, Params::default()).unwrap();
    let y = whirling_state(&model);
    let n_nodes = model.n_nodes() as u64;
    let mut dy = vec![0.0; y.len()];

    let mut group = c.benchmark_group("rhs_table2");
    group.throughput(Throughput::Elements(n_nodes));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        group.bench_with_input(BenchmarkId::from_parameter(threads), &threads, |b, _| {
            pool.install(|| b.iter(|| model.eval(10.0, &y, &mut dy)))
        });
    }
    group.finish();

    // The same string laid along the J well of the presets (on the hole axis,
    // spun, not settled): the cost of the foot-point search on every node.
    let mut spec = table2_spec(None);
    spec.survey = [(0.0, 0.0), (3000.0, 0.0), (4000.0, 30.0), (10100.0, 30.0)]
        .iter()
        .map(|&(md, inc): &(f64, f64)| SurveyStation {
            md,
            inclination: inc.to_radians(),
            azimuth: 120f64.to_radians(),
        })
        .collect();
    let mut deviated = Model::new(Grid::build(&spec).unwrap(), Params::default()).unwrap();
    let mut yd = deviated.initial_state();
    for i in 0..deviated.n_nodes() {
        yd[drillstring::model::state::node_offset(i) + drillstring::model::state::OMEGA + 2] = 10.47;
    }
    let mut group = c.benchmark_group("rhs_table2_j_well");
    group.throughput(Throughput::Elements(n_nodes));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        group.bench_with_input(BenchmarkId::from_parameter(threads), &threads, |b, _| {
            pool.install(|| b.iter(|| deviated.eval(10.0, &yd, &mut dy)))
        });
    }
    group.finish();

    let mut group = c.benchmark_group("dopri5_step_table2");
    group.throughput(Throughput::Elements(n_nodes));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let tol = one_attempt_tolerances(&model);
        let mut stepper = DormandPrince::new(y.len(), tol, StepLimits::default());
        pool.install(|| stepper.reset(&mut model, 10.0, &y));
        group.bench_with_input(BenchmarkId::from_parameter(threads), &threads, |b, _| {
            pool.install(|| {
                b.iter_custom(|iters| {
                    one_step_each(iters, &mut stepper, &mut model, &y, |s| s.set_next_step_size(5e-6))
                })
            })
        });
    }
    group.finish();

    let op = model.linear_operator();
    let mut group = c.benchmark_group("imex_step_table2");
    group.throughput(Throughput::Elements(n_nodes));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let tol = one_attempt_tolerances(&model);
        let mut stepper = ArkImex::new(op.clone(), tol, StepLimits::default());
        pool.install(|| stepper.reset(&mut model, 10.0, &y));
        group.bench_with_input(BenchmarkId::from_parameter(threads), &threads, |b, _| {
            pool.install(|| {
                // A fixed ladder rung (1.2e-4 s): its factorisation is cached after the first.
                b.iter_custom(|iters| {
                    one_step_each(iters, &mut stepper, &mut model, &y, |s| s.set_next_step_size(2f64.powi(-13)))
                })
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("imex_linear_algebra_table2");
    group.throughput(Throughput::Elements(n_nodes));
    let mut op = op;
    let mut fact = op.new_factorization();
    // Factorised once up front, so that `solve` can also be benchmarked alone.
    op.factor_into(5e-5, &mut fact).unwrap();
    group.bench_function("factorise", |b| b.iter(|| op.factor_into(5e-5, &mut fact).unwrap()));
    let mut x = y.clone();
    group.bench_function("solve", |b| b.iter(|| op.solve_in_place(&fact, &mut x)));
    let mut lx = y.clone();
    group.bench_function("apply", |b| b.iter(|| op.apply(&y, &mut lx)));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
