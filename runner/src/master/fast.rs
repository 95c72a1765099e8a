//! The step loop's view of the input targets ([`StepTargets`]): the targets that are a plain
//! Real connection from a Real output — `u = gain·y + offset (+ noise)`, nothing added; a noisy
//! one's samples recorded for the MCAP `/stimulus` channel as the general path records them — in
//! a flat table per instance, and the others, which [`Prepared::set_inputs`] handles target by
//! target as before. Why: those connections are most targets of a co-simulation
//! (every sensor and actuator signal), and the general path pays for a lookup of the target, a
//! match on its drive, a stimulus loop and the recording test for each of them at every step.
//! The arithmetic is the general path's, in the same order: the same bits.

use super::{Drive, Kind, Prepared};

/// One plain Real connection: the input's slot, the source's Real slot, gain, offset, noise,
/// and the stimulus trace its samples go to (when the run records them).
#[derive(Debug, Clone, Copy)]
pub(super) struct RealLink {
    slot: usize,
    src_inst: usize,
    src_idx: usize,
    gain: f64,
    offset: f64,
    noise: Option<usize>,
    record: Option<usize>,
}

/// Per instance: the plain Real connections, and the indices of every other target.
#[derive(Debug, Default)]
pub(super) struct StepTargets {
    pub(super) links: Vec<Vec<RealLink>>,
    pub(super) other: Vec<Vec<usize>>,
}

impl Prepared {
    /// Split the targets for the step loop (after `record_rows` is known: whether a link
    /// records its samples).
    pub(super) fn split_step_targets(&mut self) {
        let mut split = StepTargets::default();
        for of in &self.targets_of {
            let (mut links, mut other) = (Vec::new(), Vec::new());
            for &ti in of {
                let t = &self.targets[ti];
                match t.drive {
                    Drive::Connection {
                        src,
                        gain,
                        offset,
                        noise,
                    } if t.kind == Kind::Real && src.kind == Kind::Real && t.adds.is_empty() => {
                        links.push(RealLink {
                            slot: t.slot,
                            src_inst: src.inst,
                            src_idx: src.idx,
                            gain,
                            offset,
                            noise,
                            record: t.record.filter(|_| self.record_rows),
                        })
                    }
                    _ => other.push(ti),
                }
            }
            split.links.push(links);
            split.other.push(other);
        }
        self.step_targets = split;
    }

    /// Set instance `i`'s plain Real connections into its input buffer (no FMI call), and
    /// record the samples of those that are recorded (the step loop only).
    #[inline(always)]
    pub(super) fn set_links(&mut self, i: usize) {
        let ins = &mut self.ins[i];
        for l in &self.step_targets.links[i] {
            let y = self.outs[l.src_inst].r_val[l.src_idx];
            // As `target_value`: (gain·y + offset) + noise; the random part is the noise.
            let (u, random) = match l.noise {
                Some(n) => {
                    let w = self.noise_samples[n];
                    ((l.gain * y + l.offset) + w, w)
                }
                None => (l.gain * y + l.offset, 0.0),
            };
            ins.r_val[l.slot] = u;
            if let Some(r) = l.record {
                // Capacity is the step count: a full column cannot happen here.
                let st = &self.trace.stimuli[r];
                let pushed = st.values.push(random) & st.applied.push(u);
                debug_assert!(pushed, "stimulus columns sized for the run");
            }
        }
    }
}
