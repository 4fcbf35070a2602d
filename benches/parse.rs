//! The input parsers' cost against the input's shape (linear-time parsing):
//!
//! * `csv_header/COLUMNS`: a recording's header of `t` and 10⁴, 10⁵ and 10⁶ extra columns (no rows);
//!   linear in the width.
//! * `csv_rows/ROWS`: a 7-joint recording (`t,q1..q7,dq1..dq7,tau1..tau7`) of 10⁴, 10⁵ and 10⁶ rows;
//!   linear in the length.
//! * `urdf/COPIES`: a chain URDF of 8, 64 and 512 links (the model's joint limit); linear up to the
//!   dynamics' own setup.
//!
//! Run: `cargo bench --bench parse`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use impact_map::analysis::JointRecording;
use std::hint::black_box;
use std::path::Path;

fn header(width: usize) -> String {
    let mut s = String::from("t,q1");
    for j in 0..width {
        s += &format!(",c{j}");
    }
    s + "\n"
}

fn rows(n: usize) -> String {
    let mut s = String::from("t");
    for p in ["q", "dq", "tau"] {
        for j in 1..=7 {
            s += &format!(",{p}{j}");
        }
    }
    s.push('\n');
    for i in 0..n {
        s += &format!("{}", i as f64 * 1e-3);
        for j in 0..21 {
            s += &format!(",{}", 0.01 * j as f64);
        }
        s.push('\n');
    }
    s
}

fn chain(n: usize) -> String {
    let mut s = String::from("<robot name=\"chain\">\n<link name=\"l0\"/>\n");
    for i in 1..=n {
        s += &format!(
            "<link name=\"l{i}\"><inertial><origin xyz=\"0 0 0.05\"/><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 1 0\"/><limit lower=\"-2\" upper=\"2\"/></joint>\n",
            i - 1
        );
    }
    s + "</robot>\n"
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("csv_header");
    g.sample_size(10);
    for width in [10_000, 100_000, 1_000_000] {
        let text = header(width);
        g.throughput(Throughput::Elements(width as u64));
        g.bench_with_input(BenchmarkId::from_parameter(width), &text, |b, t| {
            b.iter(|| black_box(JointRecording::from_csv_str(t, Path::new("h.csv")).is_err()))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("csv_rows");
    g.sample_size(10);
    for n in [10_000, 100_000, 1_000_000] {
        let text = rows(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &text, |b, t| {
            b.iter(|| black_box(JointRecording::from_csv_str(t, Path::new("r.csv")).is_ok()))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("urdf");
    g.sample_size(10);
    for n in [8, 64, 512] {
        let text = chain(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &text, |b, t| {
            b.iter(|| black_box(impact_map::model::from_urdf_str(t, Path::new("c.urdf")).is_ok()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
