//! Initialization: instantiating (or taking reused instances), start values, the plan's
//! assignments, and the connections set in initialization mode in dependency order.

use super::*;

/// Dependencies of an output at initialization: `Some(inputs' value references)` when known.
pub(super) fn init_dependencies(md: &ModelDescription, sv: &ScalarVariable) -> Option<Vec<u32>> {
    let index = md
        .variables()
        .iter()
        .position(|v| std::ptr::eq(v, sv))
        .map(|p| p as u32 + 1)?;
    let listed = md
        .model_structure
        .initial_unknowns
        .as_ref()
        .and_then(|u| u.unknowns.iter().find(|u| u.index == index));
    match listed {
        Some(u) => match &u.dependencies {
            Some(deps) => {
                let mut out = Vec::new();
                for d in deps.split_whitespace() {
                    let i: usize = d.parse().ok()?;
                    out.push(md.variables().get(i.checked_sub(1)?)?.value_reference);
                }
                Some(out)
            }
            // No attribute: depends on all knowns (every input).
            None => Some(
                md.variables()
                    .iter()
                    .filter(|v| v.causality() == Causality::Input)
                    .map(|v| v.value_reference)
                    .collect(),
            ),
        },
        None if sv.initial == Some(Initial::Exact) => Some(Vec::new()),
        None => None,
    }
}

/// Topological order of connections by InitialUnknowns dependencies, or plan order repeated.
pub(super) fn init_order(
    plan: &Plan,
    mds: &[&ModelDescription],
    conn_targets: &[usize],
    targets: &[Target],
    names: &[String],
) -> (Vec<usize>, usize) {
    let n = plan.connections.len();
    let fallback = ((0..n).collect(), n.max(1));
    // deps[c] = connections that must be propagated before c.
    let mut deps: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (c, conn) in plan.connections.iter().enumerate() {
        let Some(fi) = names.iter().position(|x| *x == conn.from.instance) else {
            return fallback;
        };
        let Some(sv) = mds[fi].variable(&conn.from.variable) else {
            return fallback;
        };
        let Some(inputs) = init_dependencies(mds[fi], sv) else {
            return fallback;
        };
        for (c2, &t2) in conn_targets.iter().enumerate() {
            let t = &targets[t2];
            if t.inst == fi {
                let vr = mds[fi].variable(&t.var.variable).map(|v| v.value_reference);
                if vr.is_some_and(|vr| inputs.contains(&vr)) {
                    deps[c].push(c2);
                }
            }
        }
    }
    // Kahn, stable in plan order.
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let next = (0..n).find(|&c| !done[c] && deps[c].iter().all(|&d| done[d]));
        match next {
            Some(c) => {
                done[c] = true;
                order.push(c);
            }
            None => return fallback, // algebraic loop
        }
    }
    (order, 1)
}

pub(super) fn set_assignment(inst: &mut Instance, vr: u32, value: &Value) -> Result<(), FmiError> {
    match value {
        Value::Real(x) => inst.set_real(&[vr], &[*x]).map(drop),
        Value::Integer(x) => inst.set_integer(&[vr], &[*x]).map(drop),
        Value::Boolean(b) => inst.set_boolean(&[vr], &[*b as i32]).map(drop),
        Value::String(s) => inst.set_string(vr, s).map(drop),
    }
}

/// Initialize, then step until the stop time, an interrupt, a failure (`Err`) or a termination
/// request (`Ok(Some)`). `loop_start` is set when the step loop begins.
///
/// Initialization, which runs once, and the step loop of each algorithm are separate functions,
/// so that the code run at every step is not spread among the rest: together they were one
/// 16 KiB function of which a Gauss–Seidel step used ~2 KiB (docs/performance.md, "Session 7").
/// Out of line: the profiling commands of docs/performance.md collect inside this function.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub(super) fn run_instances(
    plan: &Plan,
    ctx: &RunContext<'_>,
    p: &mut Prepared,
    insts: &mut Vec<Instance>,
    warnings: &mut StepWarnings,
    initialized: &mut bool,
    interrupted: &mut bool,
    loop_start: &mut Option<Instant>,
    reuse: Option<&mut (dyn ReuseHook + '_)>,
) -> Result<Option<Termination>, RunFailure> {
    initialize_instances(plan, ctx, p, insts, initialized, reuse)?;
    // The step loop: no allocation, no lock (see tests/no_alloc.rs).
    *loop_start = Some(Instant::now());
    match plan.simulation.algorithm {
        Algorithm::GaussSeidel => step_loop::<false>(ctx, p, insts, warnings, interrupted),
        Algorithm::Jacobi => step_loop::<true>(ctx, p, insts, warnings, interrupted),
    }
}

/// Instantiate (or take reused instances), set the start values, initialize, and record point 0.
#[inline(never)]
pub(super) fn initialize_instances(
    plan: &Plan,
    ctx: &RunContext<'_>,
    p: &mut Prepared,
    insts: &mut Vec<Instance>,
    initialized: &mut bool,
    mut reuse: Option<&mut (dyn ReuseHook + '_)>,
) -> Result<(), RunFailure> {
    let sim = &plan.simulation;
    let start = sim.start;
    for (i, name) in p.names.iter().enumerate() {
        let inst = match reuse.as_deref_mut().and_then(|r| r.take(i, name)) {
            Some(reused) => reused,
            None => ctx.fmus[name].instantiate(name, ctx.instantiate)?,
        };
        insts.push(inst);
    }
    for (i, vr, _, value) in &p.assignments {
        set_assignment(&mut insts[*i], *vr, value)?;
    }
    for inst in insts.iter_mut() {
        inst.setup_experiment(sim.tolerance, start, Some(sim.stop))?;
    }
    for inst in insts.iter_mut() {
        inst.enter_initialization_mode()?;
    }
    p.draw(start);
    p.apply_events(0);
    for (i, inst) in insts.iter_mut().enumerate() {
        p.set_inputs(i, inst, false, true)?;
    }
    for _ in 0..p.init_passes {
        for oi in 0..p.init_order.len() {
            let c = p.init_order[oi];
            p.propagate_connection(c, insts)?;
        }
    }
    for inst in insts.iter_mut() {
        inst.exit_initialization_mode()?;
    }
    *initialized = true;
    for (i, inst) in insts.iter_mut().enumerate() {
        p.read_outputs(i, inst, start, start)?;
    }
    p.record_point(0);
    Ok(())
}
