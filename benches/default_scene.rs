//! End-to-end cost of the default scene on one thread: parse the RON file, resolve it, build the
//! world, simulate 6 s with 1 ms control ticks with its full trace at rtol 1e-6, and summarise.
//! A second benchmark runs the CoupledClutches scene as a baseline of the same machinery on a
//! small network. A third runs the closed-loop scene without a trace, as one case of a sweep does
//! (`batch::run_case`). The app (the core's kinds) is composed once, as a runner does.

use criterion::{Criterion, criterion_group, criterion_main};
use shiftlab::output::Summary;
use shiftlab::sim::Simulation;
use std::hint::black_box;

fn run_scene(app: &shiftlab::App, file: &str, source: &str) -> Summary {
    let shiftlab::scene::Loaded {
        scene,
        resolved: built,
    } = app.load_str(file, source).expect("scene loads");
    let result = Simulation::new(built).run();
    Summary::from_run(&scene, &result)
}

fn run_case(app: &shiftlab::App, file: &str, source: &str) -> Summary {
    let shiftlab::scene::Loaded {
        scene,
        resolved: built,
    } = app.load_str(file, source).expect("scene loads");
    let sim = Simulation::new(built);
    let result = sim.without_trace().run();
    Summary::from_run(&scene, &result)
}

fn bench(c: &mut Criterion) {
    let jeep = include_str!("../scenes/jeep_wj_45rfe_1_2.ron");
    let coupled = include_str!("../scenes/modelica_coupled_clutches.ron");
    let closed = include_str!("../scenes/jeep_wj_45rfe_1_2_closed_loop.ron");
    let app = shiftlab::App::new();
    let app = &app;
    let mut group = c.benchmark_group("end_to_end");
    group.sample_size(20);
    group.bench_function("jeep_wj_45rfe_1_2", |b| {
        b.iter(|| black_box(run_scene(app, "jeep.ron", jeep)))
    });
    group.bench_function("modelica_coupled_clutches", |b| {
        b.iter(|| black_box(run_scene(app, "cc.ron", coupled)))
    });
    group.bench_function("jeep_wj_45rfe_1_2_closed_loop_without_trace", |b| {
        b.iter(|| black_box(run_case(app, "closed.ron", closed)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
