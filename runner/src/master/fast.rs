//! The step loop's view of the input targets ([`StepTargets`]): the targets that are a plain
//! Real connection from a Real output — `u = gain·y + offset (+ noise)`, nothing added, nothing
//! recorded — in a flat table per instance, and the others, which [`Prepared::set_inputs`]
//! handles target by target as before. Why: those connections are most targets of a co-simulation
//! (every sensor and actuator signal), and the general path pays for a lookup of the target, a
//! match on its drive, a stimulus loop and the recording test for each of them at every step.
//! The arithmetic is the general path's, in the same order: the same bits.

use super::{Drive, Kind, Prepared};

/// One plain Real connection: the input's slot, the source's Real slot, gain, offset, noise.
#[derive(Debug, Clone, Copy)]
pub(super) struct RealLink {
    slot: usize,
    src_inst: usize,
    src_idx: usize,
    gain: f64,
    offset: f64,
    noise: Option<usize>,
}

/// Per instance: the plain Real connections, and the indices of every other target.
#[derive(Debug, Default)]
pub(super) struct StepTargets {
    pub(super) links: Vec<Vec<RealLink>>,
    pub(super) other: Vec<Vec<usize>>,
}

impl Prepared {
    /// Split the targets for the step loop (after `record_rows` is known: a target whose
    /// stimulus samples are recorded stays on the general path).
    pub(super) fn split_step_targets(&mut self) {
        let mut split = StepTargets::default();
        for of in &self.targets_of {
            let (mut links, mut other) = (Vec::new(), Vec::new());
            for &ti in of {
                let t = &self.targets[ti];
                let recorded = self.record_rows && t.record.is_some();
                match t.drive {
                    Drive::Connection {
                        src,
                        gain,
                        offset,
                        noise,
                    } if t.kind == Kind::Real
                        && src.kind == Kind::Real
                        && t.adds.is_empty()
                        && !recorded =>
                    {
                        links.push(RealLink {
                            slot: t.slot,
                            src_inst: src.inst,
                            src_idx: src.idx,
                            gain,
                            offset,
                            noise,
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

    /// Set instance `i`'s plain Real connections into its input buffer (no FMI call).
    #[inline(always)]
    pub(super) fn set_links(&mut self, i: usize) {
        let ins = &mut self.ins[i];
        for l in &self.step_targets.links[i] {
            let y = self.outs[l.src_inst].r_val[l.src_idx];
            // As `target_value`: (gain·y + offset) + noise.
            ins.r_val[l.slot] = match l.noise {
                Some(n) => (l.gain * y + l.offset) + self.noise_samples[n],
                None => l.gain * y + l.offset,
            };
        }
    }
}
