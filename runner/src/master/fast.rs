//! The step loop's view of the input targets ([`StepTargets`]): the targets that are a plain
//! Real connection from a Real output — `u = gain·y + offset (+ noise)`, nothing added; a noisy
//! one's samples recorded for the MCAP `/stimulus` channel as the general path records them — in
//! a flat table per instance, and the others, which [`Prepared::set_inputs`] handles target by
//! target as before. Why: those connections are most targets of a co-simulation
//! (every sensor and actuator signal), and the general path pays for a lookup of the target, a
//! match on its drive, a stimulus loop and the recording test for each of them at every step.
//! The arithmetic is the general path's, in the same order: the same bits.

use super::{Drive, IoBuf, Kind, Prepared};

/// `gain·y + offset` from a source's Real slot into an input's slot.
#[derive(Debug, Clone, Copy)]
struct Affine {
    slot: usize,
    src_inst: usize,
    src_idx: usize,
    gain: f64,
    offset: f64,
}

impl Affine {
    /// `gain·y + offset` with the source's current value `y`.
    #[inline(always)]
    fn value(&self, outs: &[IoBuf]) -> f64 {
        self.gain * outs[self.src_inst].r_val[self.src_idx] + self.offset
    }
}

/// One plain Real connection, with its noise source if it has one.
#[derive(Debug, Clone, Copy)]
pub(super) struct RealLink {
    to: Affine,
    noise: Option<usize>,
}

/// A noisy plain Real connection whose samples the run records (every MCAP run): its noise
/// source and the stimulus trace its noise and applied values go to.
#[derive(Debug, Clone, Copy)]
pub(super) struct RecordedLink {
    to: Affine,
    noise: usize,
    record: usize,
}

/// Per instance ([`InstanceTargets`]).
pub(super) type StepTargets = Vec<InstanceTargets>;

/// One instance's input targets: the plain Real connections, unrecorded and recorded (two
/// tables, so that a run that records nothing runs the plain loop alone), and the indices of
/// every other target.
#[derive(Debug, Default)]
pub(super) struct InstanceTargets {
    links: Vec<RealLink>,
    recorded: Vec<RecordedLink>,
    pub(super) other: Vec<usize>,
}

impl Prepared {
    /// Split the targets for the step loop (after `record_rows` is known: whether a link
    /// records its samples).
    pub(super) fn split_step_targets(&mut self) {
        let mut split = StepTargets::new();
        for of in &self.targets_of {
            let (mut links, mut recorded, mut other) = (Vec::new(), Vec::new(), Vec::new());
            for &ti in of {
                let t = &self.targets[ti];
                let record = t.record.filter(|_| self.record_rows);
                match t.drive {
                    Drive::Connection {
                        src,
                        gain,
                        offset,
                        noise,
                    } if t.kind == Kind::Real && src.kind == Kind::Real && t.adds.is_empty() => {
                        let to = Affine {
                            slot: t.slot,
                            src_inst: src.inst,
                            src_idx: src.idx,
                            gain,
                            offset,
                        };
                        match (record, noise) {
                            (None, noise) => links.push(RealLink { to, noise }),
                            (Some(record), Some(noise)) => {
                                recorded.push(RecordedLink { to, noise, record })
                            }
                            // Only noisy links are recorded; were another one, the general
                            // path would handle it.
                            (Some(_), None) => other.push(ti),
                        }
                    }
                    _ => other.push(ti),
                }
            }
            split.push(InstanceTargets {
                links,
                recorded,
                other,
            });
        }
        self.step_targets = split;
    }

    /// Set instance `i`'s plain Real connections into its input buffer (no FMI call), and
    /// record the samples of those that are recorded (the step loop only).
    #[inline(always)]
    pub(super) fn set_links(&mut self, i: usize) {
        let ins = &mut self.ins[i];
        let targets = &self.step_targets[i];
        let outs = &self.outs;
        for l in &targets.links {
            // As `target_value`: (gain·y + offset) + noise.
            ins.r_val[l.to.slot] = match l.noise {
                Some(n) => l.to.value(outs) + self.noise_samples[n],
                None => l.to.value(outs),
            };
        }
        for l in &targets.recorded {
            // As `target_value`: the random part is the noise.
            let w = self.noise_samples[l.noise];
            let u = l.to.value(outs) + w;
            ins.r_val[l.to.slot] = u;
            // Capacity is the step count: a full column cannot happen here.
            let st = &self.trace.stimuli[l.record];
            let pushed = st.values.push(w) & st.applied.push(u);
            debug_assert!(pushed, "stimulus columns sized for the run");
        }
    }
}
