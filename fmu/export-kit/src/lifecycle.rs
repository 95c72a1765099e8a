//! The lifecycle of an FMU instance: the states of the FMI 2.0 Co-Simulation state machine and
//! which states each function (and each kind of variable's setter) may be called in. The
//! instance's checks and the per-step fast paths (`access`) both read these tables; this module
//! uses neither.

/// The states of the FMI 2.0 Co-Simulation state machine (FMI 2.0 section 4.2.4). `stepInProgress`
/// does not occur: the kit's doStep is synchronous.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum State {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    StepFailed = 8,
    StepCanceled = 16,
    Terminated = 32,
    Error = 64,
    Fatal = 128,
}

impl State {
    /// Every state, in the order of their bits.
    pub(crate) const ALL: [State; 8] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    pub(crate) fn from_u8(v: u8) -> Option<State> {
        State::ALL.into_iter().find(|s| *s as u8 == v)
    }
}

/// Which states each function may be called in.
pub(crate) mod allowed {
    use super::State::*;
    pub const ANY_BUT_FATAL: u8 = Instantiated as u8
        | InitializationMode as u8
        | StepComplete as u8
        | StepFailed as u8
        | StepCanceled as u8
        | Terminated as u8
        | Error as u8;
    pub const SETUP: u8 = Instantiated as u8;
    pub const ENTER_INIT: u8 = Instantiated as u8;
    pub const EXIT_INIT: u8 = InitializationMode as u8;
    pub const TERMINATE: u8 = StepComplete as u8 | StepFailed as u8;
    pub const GET: u8 = InitializationMode as u8
        | StepComplete as u8
        | StepFailed as u8
        | StepCanceled as u8
        | Terminated as u8
        | Error as u8;
    pub const SET: u8 = Instantiated as u8 | InitializationMode as u8 | StepComplete as u8;
    pub const SET_INPUT_DERIVATIVES: u8 = SET;
    pub const GET_OUTPUT_DERIVATIVES: u8 =
        StepComplete as u8 | StepFailed as u8 | StepCanceled as u8 | Terminated as u8 | Error as u8;
    pub const DO_STEP: u8 = StepComplete as u8;
    /// Only during an asynchronous step, which never happens here.
    pub const CANCEL_STEP: u8 = 0;
    pub const STATUS: u8 =
        StepComplete as u8 | StepFailed as u8 | StepCanceled as u8 | Terminated as u8;

    /// The states in which a variable of this causality and variability may be set (FMI 2.0
    /// CS): inputs and tunable parameters whenever `fmi2Set*` may be called, fixed parameters
    /// until initialization ends, nothing else ever. The one statement of the rule: the
    /// instance's checks and the fast path's tables ([`crate::access`]) both read it.
    pub fn settable_in(causality: fmi2_md::Causality, variability: fmi2_md::Variability) -> u8 {
        use fmi2_md::{Causality, Variability};
        match (causality, variability) {
            (_, Variability::Constant) => 0,
            (Causality::Input, _) | (Causality::Parameter, Variability::Tunable) => SET,
            (Causality::Parameter, _) => Instantiated as u8 | InitializationMode as u8,
            _ => 0,
        }
    }
}
