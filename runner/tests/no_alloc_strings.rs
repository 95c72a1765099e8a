//! The step loop stays allocation-free with String IO: a String connection and logged String
//! outputs whose length changes every step (the probe FMU, `fixtures/probe_fmu.c`). Same method
//! as `no_alloc.rs`: a counting allocator sees as many allocations for N steps as for 2N.

mod common;
mod probe;

use common::*;
use dipc_plan::*;
use probe::*;

#[global_allocator]
static GLOBAL: counting::Counting = counting::Counting;

fn count_allocations(stop: f64, alg: Algorithm) -> usize {
    let mut plan = probe_plan(&["a", "b"], stop, 0.01);
    plan.simulation.algorithm = alg;
    plan.connections = vec![Connection {
        from: var("a", "label"),
        to: var("b", "si"),
        gain: 1.0,
        offset: 0.0,
        noise: None,
    }];
    let (r, allocs) = counting::simulate_counted(&plan);
    // The run did carry changing Strings through the connection.
    let li = r
        .trace
        .instances
        .iter()
        .find(|i| i.instance == "b")
        .unwrap();
    let j = li.vars.iter().position(|v| v.name == "so").unwrap();
    let last = *r.trace.logged("b", "so").unwrap().last().unwrap();
    // Gauss–Seidel: `b` sees `a`'s label of the same point; Jacobi: of the point before.
    let n = (stop / 0.01).round() as usize - usize::from(alg == Algorithm::Jacobi);
    let got = li.string(j, last).unwrap();
    assert_eq!(got, format!("n={n}{}", "+".repeat(n % 4)), "{alg:?}");
    allocs
}

#[test]
fn string_connections_and_string_logging_allocate_nothing_per_step() {
    for alg in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let short = count_allocations(2.0, alg);
        let long = count_allocations(4.0, alg);
        assert_eq!(short, long, "{alg:?}: allocations grow with the step count");
    }
}
