//! The slide controller's work per sensing tick (the filter's catch-up across the latency,
//! its update and the correction laws), which must fit a 2 ms control tick, on the §IX-A plan
//! mid-slide. Run: `RAYON_NUM_THREADS=1 cargo bench --bench feedback`.
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use slidegrasp::feedback::{
    Actuation, ActuationKind, FeedbackMode, FeedbackOptions, Measurement, Sensing, SlideController,
    SlideReference,
};
use slidegrasp::planning::{PlanRequest, plan};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let p = plan(&PlanRequest::section_ix_a()).unwrap();
    let reference = SlideReference::from_plan(&p, 1e-3);
    let options = FeedbackOptions {
        mode: FeedbackMode::HandGrip,
        sensing: Sensing {
            rate_hz: 500.0,
            latency_ms: 2.0,
            vision_mm: 0.2,
            slip_noise_mm_s: None,
        },
        actuation: Actuation {
            kind: ActuationKind::Force,
            ..Actuation::default()
        },
        ..FeedbackOptions::default()
    };
    let (t1, t2) = reference.slide;
    let now = 0.5 * (t1 + t2);
    let d = reference.at(now - 2e-3).d;
    let mut base = SlideController::new(reference.clone(), options, 0.0, &d, 0.075);
    // the steps up to mid-slide, measured at 500 Hz with 2 ms latency
    let mut t = 0.0;
    while t < now - 1e-9 {
        base.record_step(t, 1e-3, &Vector3::zeros(), 2.06);
        t += 1e-3;
    }
    let m = Measurement {
        t_taken: now - 2e-3,
        t_ready: now,
        d: d + Vector3::new(1e-4, -1e-4, 1e-3),
        dd: None,
    };
    c.bench_function("feedback tick (hand+grip, mid-slide, 2 ms latency)", |b| {
        b.iter_batched(
            || {
                // the controller as it is at a tick: two steps since the last measurement
                let mut ctl = base.clone();
                ctl.measure(
                    &Measurement {
                        t_taken: now - 4e-3,
                        ..m
                    },
                    now - 2e-3,
                );
                ctl
            },
            |mut ctl| {
                ctl.measure(&m, now);
                black_box(ctl.command())
            },
            criterion::BatchSize::SmallInput,
        )
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
