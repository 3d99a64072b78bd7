//! The projection of the front axle onto each course, as a step calls it:
//! points along the centre line a tenth of a metre apart (a step of 5 ms at
//! 20 m/s), swaying up to 2 m either side of it, each projected once.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use singletrack_driver::course::Course;
use singletrack_driver::interface::Parameters;

/// Points along the course's centre line, off it by up to 2 m.
fn path(course: &Course) -> Vec<(f64, f64)> {
    course
        .samples()
        .iter()
        .enumerate()
        .map(|(i, sample)| {
            let off = 2.0 * (i as f64 * 0.01).sin();
            (
                sample.x - off * sample.theta.sin(),
                sample.y + off * sample.theta.cos(),
            )
        })
        .collect()
}

fn projection(c: &mut Criterion) {
    for (name, course) in [("lane_change", 1), ("track", 2)] {
        let course = Course::of(&Parameters {
            course,
            ..Parameters::default()
        })
        .expect("the default course");
        let points = path(&course);
        let mut next = 0;
        c.bench_function(&format!("project/{name}"), |b| {
            b.iter(|| {
                let (x, y) = points[next];
                next = (next + 1) % points.len();
                black_box(course.project(black_box(x), black_box(y)))
            })
        });
    }
}

criterion_group!(benches, projection);
criterion_main!(benches);
