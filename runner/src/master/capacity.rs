//! The sizes of a run's trace buffers under a [`Retention`], the memory limit checked before a
//! run, and their fallible allocation (the step loop only writes into them).

use std::sync::Arc;

use super::{Kind, SetupError, Trace, STRING_CAPACITY};
use crate::column::{Column, Retention, StringColumn};

/// Default bound on a run's preallocated trace buffers; `DIPC_TRACE_LIMIT_GIB` overrides it.
pub const TRACE_MEMORY_LIMIT: u64 = 8 << 30;

pub(super) fn trace_memory_limit() -> u64 {
    std::env::var("DIPC_TRACE_LIMIT_GIB")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|g| *g > 0.0)
        .map_or(TRACE_MEMORY_LIMIT, |g| (g * (1u64 << 30) as f64) as u64)
}

/// The sizes of a run's preallocated buffers (the step loop only writes into them).
#[derive(Debug, Clone, Copy)]
pub(super) struct TraceCapacity {
    pub(super) n_steps: u64,
    pub(super) n_rows: u64,
    /// Recorded stimulus targets (two values per point each).
    pub(super) stimuli: u64,
    /// Logged variables over all instances (one value per logged row each).
    pub(super) logged_values: u64,
    /// Logged String variables (an arena and two values per logged row each, on top).
    pub(super) logged_strings: u64,
}

/// Bytes of logged String values kept per variable: [`STRING_CAPACITY`] per logged row, at most
/// this (values are stored when they change; the run's `/log` says when a variable ran out).
pub const STRING_LOG_BYTES: u64 = 1 << 20;

/// Logged String values (changes) kept per variable when streaming: at most this many.
pub const STRING_LOG_ENTRIES: u64 = 1 << 16;

impl TraceCapacity {
    /// Points (stimulus samples) and rows each buffer holds under `retention`.
    fn held(&self, retention: Retention) -> (u64, u64) {
        match retention {
            Retention::Whole => (self.n_steps, self.n_rows),
            Retention::Stream { points } => {
                let ring = (points.max(1) as u64).next_power_of_two();
                (self.n_steps.min(ring), self.n_rows.min(ring))
            }
            Retention::Discard => (0, 0),
        }
    }

    /// String values (changes) kept per logged String.
    fn string_entries(&self, retention: Retention) -> u64 {
        match retention {
            Retention::Whole => self.n_rows,
            Retention::Stream { .. } => self.n_rows.min(STRING_LOG_ENTRIES),
            Retention::Discard => 0,
        }
    }

    /// Bytes of all buffers, computed without overflow (the metrics' bounded state aside).
    pub(super) fn bytes(&self, retention: Retention) -> u128 {
        let (n, rows) = self.held(retention);
        let (n, rows) = (n as u128, rows as u128);
        8 * (2 * self.stimuli as u128 * n
            + rows * self.logged_values as u128
            + rows
            + 2 * self.string_entries(retention) as u128 * self.logged_strings as u128)
            + self.logged_strings as u128 * self.string_arena(retention) as u128
    }

    fn string_arena(&self, retention: Retention) -> u64 {
        if retention == Retention::Discard {
            return 0;
        }
        self.n_rows
            .saturating_mul(STRING_CAPACITY as u64)
            .min(STRING_LOG_BYTES)
    }

    pub(super) fn check(&self, limit: u64, retention: Retention) -> Result<(), SetupError> {
        let bytes = self.bytes(retention);
        if bytes <= limit as u128 {
            return Ok(());
        }
        Err(SetupError::TooLarge {
            needed_gib: bytes as f64 / (1u64 << 30) as f64,
            limit_gib: limit as f64 / (1u64 << 30) as f64,
            n_steps: self.n_steps,
            full_rate: 2 * self.stimuli,
            n_rows: self.n_rows,
            logged: self.logged_values,
        })
    }

    /// Allocate every buffer now, reporting an allocation failure instead of aborting.
    pub(super) fn reserve(
        &self,
        trace: &mut Trace,
        retention: Retention,
    ) -> Result<(), SetupError> {
        let oom = |_| SetupError::OutOfMemory {
            needed_gib: self.bytes(retention) as f64 / (1u64 << 30) as f64,
        };
        let (n, rows) = self.held(retention);
        let n = usize::try_from(n).map_err(|_| oom(()))?;
        let rows = usize::try_from(rows).map_err(|_| oom(()))?;
        let column = |len: usize| {
            match retention {
                Retention::Whole => Column::with_capacity(len),
                Retention::Stream { .. } => Column::ring(len),
                Retention::Discard => Some(Column::discard()),
            }
            .map(Arc::new)
            .ok_or_else(|| oom(()))
        };
        for s in &mut trace.stimuli {
            s.values = column(n)?;
            s.applied = column(n)?;
        }
        let arena = usize::try_from(self.string_arena(retention)).map_err(|_| oom(()))?;
        let entries = usize::try_from(self.string_entries(retention)).map_err(|_| oom(()))?;
        for i in &mut trace.instances {
            // A ring of whole rows: `rows` (a power of two) times the width.
            i.rows = column(rows.saturating_mul(i.vars.len()))?;
            i.strings = i
                .vars
                .iter()
                .map(|v| match v.kind {
                    Kind::Str => StringColumn::with_capacity(arena, entries)
                        .map(|c| Some(Arc::new(c)))
                        .ok_or_else(|| oom(())),
                    _ => Ok(None),
                })
                .collect::<Result<_, _>>()?;
        }
        trace.logged_k = column(rows)?;
        Ok(())
    }
}
