//! The step loop: per communication point, draw the stimuli, set the inputs, step every
//! instance, read the outputs, record; it neither allocates nor locks (tests/no_alloc.rs).

use super::*;

/// Target value `u_k` and its random/stimulus part, per the algorithm document.
#[inline(always)]
pub(super) fn target_value(t: &Target, outs: &[IoBuf], stim: &[f64], noise: &[f64]) -> (f64, f64) {
    let (base, mut random) = match t.drive {
        Drive::Connection {
            src,
            gain,
            offset,
            noise: nz,
        } => {
            let y = outs[src.inst].get(src.kind, src.idx);
            if t.kind != Kind::Real {
                return (y, 0.0);
            }
            match nz {
                Some(n) => ((gain * y + offset) + noise[n], noise[n]),
                None => (gain * y + offset, 0.0),
            }
        }
        Drive::SetStimulus(s) => (stim[s], stim[s]),
        Drive::Held => (t.held, 0.0),
    };
    let mut u = base;
    for &a in &t.adds {
        u += stim[a];
        random += stim[a];
    }
    (u, random)
}

impl Prepared {
    pub(super) fn draw(&mut self, t: f64) {
        for (s, out) in self
            .stim_sources
            .iter_mut()
            .zip(self.stim_samples.iter_mut())
        {
            *out = s.sample(t);
        }
        for (n, out) in self
            .noise_sources
            .iter_mut()
            .zip(self.noise_samples.iter_mut())
        {
            *out = n.next();
        }
    }

    /// Compute and set all input targets of instance `i`; `record` stores the stimulus samples.
    /// Inlined: the step loop calls it with constant flags, and their branches fold away.
    #[inline(always)]
    pub(super) fn set_inputs(
        &mut self,
        i: usize,
        inst: &mut Instance,
        record: bool,
        only_unconnected: bool,
    ) -> Result<(), FmiError> {
        // In the loop, the plain Real connections from their table, the rest one by one.
        let general = if only_unconnected {
            &self.targets_of[i]
        } else {
            self.set_links(i);
            &self.step_targets[i].other
        };
        let ins = &mut self.ins[i];
        for &ti in general {
            let t = &self.targets[ti];
            if only_unconnected && matches!(t.drive, Drive::Connection { .. }) {
                continue;
            }
            let (u, random) = target_value(t, &self.outs, &self.stim_samples, &self.noise_samples);
            match t.kind {
                Kind::Real => ins.r_val[t.slot] = u,
                Kind::Int => ins.i_val[t.slot] = u as i32,
                Kind::Bool => ins.b_val[t.slot] = (u != 0.0) as i32,
                // Strings are only connected (plan checks): copy the source's current value.
                Kind::Str => {
                    if let Drive::Connection { src, .. } = t.drive {
                        let value = self.outs[src.inst].s_val[src.idx].as_bytes();
                        ins.s_val[t.slot].store(value);
                    }
                }
            }
            // (A trace that keeps nothing drops the samples anyway: skip the pushes.)
            if record && self.record_rows {
                if let Some(r) = t.record {
                    // Capacity is the step count: a full column cannot happen here.
                    let st = &self.trace.stimuli[r];
                    let pushed = st.values.push(random) & st.applied.push(u);
                    debug_assert!(pushed, "stimulus columns sized for the run");
                }
            }
        }
        if only_unconnected {
            // Set only the unconnected targets, one value at a time (initialization only).
            for &ti in &self.targets_of[i] {
                let t = &self.targets[ti];
                if !matches!(t.drive, Drive::Connection { .. }) {
                    ins.write_one(inst, t.kind, t.slot)?;
                }
            }
            return Ok(());
        }
        ins.write(inst)
    }

    pub(super) fn read_outputs(
        &mut self,
        i: usize,
        inst: &mut Instance,
        step_from: f64,
        t: f64,
    ) -> Result<(), RunFailure> {
        self.outs[i].read(inst)?;
        // Branch-free over the values (they are all read at every step; a NaN is the rare
        // case, named by the out-of-line `nan_output`).
        let any_nan = self.outs[i]
            .r_val
            .iter()
            .fold(false, |nan, x| nan | x.is_nan());
        if any_nan {
            return Err(self.nan_output(i, inst, step_from, t));
        }
        Ok(())
    }

    pub(super) fn record_point(&mut self, k: u64) {
        let t = self.trace.time(k);
        self.metric_block
            .record(t, &self.outs, &mut self.trace.metrics);
        if self.record_rows && k.is_multiple_of(self.trace.decimation as u64) {
            for (i, li) in self.trace.instances.iter().enumerate() {
                if let Some(slots) = &self.log_real_slots[i] {
                    let r = &self.outs[i].r_val;
                    let pushed = li.rows.push_row(slots.len(), |j| r[slots[j]]);
                    debug_assert!(pushed, "row columns sized for the run");
                    continue;
                }
                for (j, &(kind, slot)) in self.log_slots[i].iter().enumerate() {
                    let x = match (kind, &li.strings[j]) {
                        (Kind::Str, Some(col)) => {
                            log_string(col, self.outs[i].s_val[slot].as_bytes(), k)
                        }
                        _ => self.outs[i].get(kind, slot),
                    };
                    let pushed = li.rows.push(x);
                    debug_assert!(pushed, "row columns sized for the run");
                }
            }
            // Last: publishes the complete row to the MCAP writer thread.
            let pushed = self.trace.logged_k.push(k as f64);
            debug_assert!(pushed, "logged_k sized for the run");
        }
        self.trace.completed = Some(k);
    }

    pub(super) fn propagate_connection(
        &mut self,
        c: usize,
        insts: &mut [Instance],
    ) -> Result<(), FmiError> {
        let ti = self.conn_targets[c];
        let (src, kind) = match self.targets[ti].drive {
            Drive::Connection { src, .. } => (src, self.targets[ti].kind),
            _ => return Ok(()),
        };
        // Read the source value now (initialization mode).
        self.outs[src.inst].read_one(&mut insts[src.inst], src.kind, src.idx)?;
        let t = &self.targets[ti];
        let (u, _) = target_value(t, &self.outs, &self.stim_samples, &self.noise_samples);
        let ins = &mut self.ins[t.inst];
        match kind {
            Kind::Real => ins.r_val[t.slot] = u,
            Kind::Int => ins.i_val[t.slot] = u as i32,
            Kind::Bool => ins.b_val[t.slot] = (u != 0.0) as i32,
            Kind::Str => ins.s_val[t.slot].store(self.outs[src.inst].s_val[src.idx].as_bytes()),
        }
        ins.write_one(&mut insts[t.inst], kind, t.slot)
    }
}

/// [`step_instance`], keeping a termination request in `ended` (the first one counts) and
/// returning one whose step stopped short of `t + h`: the run then ends at `t` at once.
#[inline(always)]
pub(super) fn step_keeping_end(
    inst: &mut Instance,
    i: usize,
    t: f64,
    h: f64,
    warnings: &mut StepWarnings,
    ended: &mut Option<Termination>,
) -> Result<Option<Termination>, RunFailure> {
    if let Stepped::Ended(e) = step_instance(inst, i, t, h, warnings)? {
        if !e.step_completed {
            return Ok(Some(e));
        }
        ended.get_or_insert(e);
    }
    Ok(None)
}

/// The steps from the start to the stop time, Gauss–Seidel (`JACOBI = false`: each instance
/// sees the outputs its predecessors just computed) or Jacobi (all inputs set from the previous
/// point, then every instance steps).
#[inline(never)]
pub(super) fn step_loop<const JACOBI: bool>(
    ctx: &RunContext<'_>,
    p: &mut Prepared,
    insts: &mut [Instance],
    warnings: &mut StepWarnings,
    interrupted: &mut bool,
) -> Result<Option<Termination>, RunFailure> {
    let (grid, n) = (p.trace.grid, p.trace.n_steps);
    for k in 0..n {
        if ctx.interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
            *interrupted = true;
            break;
        }
        let t = grid.point(k);
        let t_next = grid.point(k + 1);
        // The step handed to fmi2DoStep is the distance between the two points, not the plan's
        // step: t + h_k then lands on t_next exactly (the subtraction of two neighbouring
        // points is exact), as with fmpy's simulate_fmu, which passes the same difference.
        let h_k = t_next - t;
        if k > 0 {
            p.draw(t);
            p.apply_events(k);
        }
        // A termination request whose step reached t_next: the point k + 1 is still completed
        // (the other instances finish their step), then the run ends. One that stopped short
        // ends the run at t_k at once.
        let mut ended: Option<Termination> = None;
        if JACOBI {
            for (i, inst) in insts.iter_mut().enumerate() {
                p.set_inputs(i, inst, true, false)?;
            }
            for (i, inst) in insts.iter_mut().enumerate() {
                if let Some(e) = step_keeping_end(inst, i, t, h_k, warnings, &mut ended)? {
                    return Ok(Some(e));
                }
            }
            for (i, inst) in insts.iter_mut().enumerate() {
                p.read_outputs(i, inst, t, t_next)?;
            }
        } else {
            for (i, inst) in insts.iter_mut().enumerate() {
                p.set_inputs(i, inst, true, false)?;
                if let Some(e) = step_keeping_end(inst, i, t, h_k, warnings, &mut ended)? {
                    return Ok(Some(e));
                }
                p.read_outputs(i, inst, t, t_next)?;
            }
        }
        p.record_point(k + 1);
        if let Some(pr) = ctx.progress {
            pr.store(k + 1, Ordering::Relaxed);
        }
        if ended.is_some() {
            return Ok(ended);
        }
    }
    Ok(None)
}
