//! `cargo bench`: every compiled function of every robot in `models/`,
//! generated and generic backends side by side (criterion).
//!
//! `rbdgen bench --robot NAME --json` times the same calls without
//! criterion, for scripts and the anchors comparison.

use criterion::{Criterion, criterion_group, criterion_main};
use rbdgen::bench::{Buffers, FUNCTIONS, call};
use rbdgen::robots::{MODELS, model};
use rbdgen::with_robot;
use rbdgen_codegen::GenericRobot;
use rbdgen_runtime::Robot;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    for m in MODELS {
        let mut generic = GenericRobot::new(model(m));
        generic.prepare_derivatives();
        let mut group = c.benchmark_group(m.name);
        for f in FUNCTIONS {
            with_robot!(m.name, |robot| {
                let mut x = Buffers::new(robot.nv(), robot.contact_rows());
                x.prepare(&mut robot)
                    .expect("regular contacts at the bench state");
                group.bench_function(format!("{f}/generated"), |b| {
                    b.iter(|| call(&mut robot, &mut x, f))
                });
            });
            let mut x = Buffers::new(generic.nv(), generic.contact_rows());
            x.prepare(&mut generic)
                .expect("regular contacts at the bench state");
            group.bench_function(format!("{f}/generic"), |b| {
                b.iter(|| call(&mut generic, &mut x, f))
            });
        }
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300));
    targets = bench
}
criterion_main!(benches);
