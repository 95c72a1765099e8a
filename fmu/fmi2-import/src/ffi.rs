//! The table of the 34 Co-Simulation entry points resolved from a loaded binary (their types
//! are `fmi2-sys`'s), the [`Capabilities`] that let an FMU leave some out, and [`Status`], the
//! checked form of the status an FMU returns.

use fmi2_sys::*;

/// `fmi2Status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
    /// A value outside the enumeration, returned by a broken FMU.
    Invalid(i32),
}

impl Status {
    #[inline]
    pub fn from_raw(s: RawStatus) -> Status {
        match s {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            other => Status::Invalid(other),
        }
    }
    /// OK and Warning let the simulation go on.
    #[inline]
    pub fn is_success(self) -> bool {
        matches!(self, Status::Ok | Status::Warning)
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Status::Ok => f.write_str("fmi2OK"),
            Status::Warning => f.write_str("fmi2Warning"),
            Status::Discard => f.write_str("fmi2Discard"),
            Status::Error => f.write_str("fmi2Error"),
            Status::Fatal => f.write_str("fmi2Fatal"),
            Status::Pending => f.write_str("fmi2Pending"),
            Status::Invalid(v) => write!(f, "invalid status {v}"),
        }
    }
}

/// Capability flags that allow an FMU to leave some functions out.
#[derive(Debug, Clone, Copy, Default)]
pub struct Capabilities {
    pub get_set_state: bool,
    pub serialize_state: bool,
    pub directional_derivative: bool,
    pub input_derivatives: bool,
    pub output_derivatives: bool,
}

impl Capabilities {
    pub fn of(cs: &fmi2_md::CoSimulation) -> Capabilities {
        Capabilities {
            get_set_state: cs.can_get_and_set_fmu_state.unwrap_or(false),
            serialize_state: cs.can_serialize_fmu_state.unwrap_or(false),
            directional_derivative: cs.provides_directional_derivative.unwrap_or(false),
            input_derivatives: cs.can_interpolate_inputs.unwrap_or(false),
            output_derivatives: cs.max_output_derivative_order.unwrap_or(0) > 0,
        }
    }
}

macro_rules! function_table {
    (
        required { $($rname:ident : $rty:ty = $rsym:literal),* $(,)? }
        optional { $($oname:ident : $oty:ty = $osym:literal if $flag:ident),* $(,)? }
    ) => {
        /// Every FMI 2.0 CS function of one binary. Optional entries are `None` only when the
        /// capability flag that allows leaving them out is false.
        #[derive(Debug, Clone, Copy)]
        pub struct Functions {
            $(pub $rname: $rty,)*
            $(pub $oname: Option<$oty>,)*
        }

        /// All 34 symbol names, in the order of the standard's header.
        pub const ALL_SYMBOLS: &[&str] = &[$($rsym,)* $($osym,)*];

        impl Functions {
            /// Resolve every symbol; `Err` lists the missing functions that are required (always
            /// required, or optional but allowed by a capability flag).
            ///
            /// # Safety
            /// `lib` must be an FMI 2.0 binary whose symbols have the standard's signatures.
            pub unsafe fn resolve(
                lib: &libloading::Library,
                caps: Capabilities,
            ) -> Result<Functions, Vec<&'static str>> {
                let mut missing: Vec<&'static str> = Vec::new();
                $(
                    let $rname: Option<$rty> = unsafe {
                        lib.get::<$rty>(concat!($rsym, "\0").as_bytes()).ok().map(|s| *s)
                    };
                    if $rname.is_none() { missing.push($rsym); }
                )*
                $(
                    let $oname: Option<$oty> = unsafe {
                        lib.get::<$oty>(concat!($osym, "\0").as_bytes()).ok().map(|s| *s)
                    };
                    if $oname.is_none() && caps.$flag { missing.push($osym); }
                )*
                if !missing.is_empty() {
                    return Err(missing);
                }
                Ok(Functions {
                    $($rname: $rname.expect("checked above"),)*
                    $($oname,)*
                })
            }
        }
    };
}

function_table! {
    required {
        get_types_platform: fmi2GetTypesPlatformTYPE = "fmi2GetTypesPlatform",
        get_version: fmi2GetVersionTYPE = "fmi2GetVersion",
        set_debug_logging: fmi2SetDebugLoggingTYPE = "fmi2SetDebugLogging",
        instantiate: fmi2InstantiateTYPE = "fmi2Instantiate",
        free_instance: fmi2FreeInstanceTYPE = "fmi2FreeInstance",
        setup_experiment: fmi2SetupExperimentTYPE = "fmi2SetupExperiment",
        enter_initialization_mode: fmi2EnterInitializationModeTYPE = "fmi2EnterInitializationMode",
        exit_initialization_mode: fmi2ExitInitializationModeTYPE = "fmi2ExitInitializationMode",
        terminate: fmi2TerminateTYPE = "fmi2Terminate",
        reset: fmi2ResetTYPE = "fmi2Reset",
        get_real: fmi2GetRealTYPE = "fmi2GetReal",
        get_integer: fmi2GetIntegerTYPE = "fmi2GetInteger",
        get_boolean: fmi2GetBooleanTYPE = "fmi2GetBoolean",
        get_string: fmi2GetStringTYPE = "fmi2GetString",
        set_real: fmi2SetRealTYPE = "fmi2SetReal",
        set_integer: fmi2SetIntegerTYPE = "fmi2SetInteger",
        set_boolean: fmi2SetBooleanTYPE = "fmi2SetBoolean",
        set_string: fmi2SetStringTYPE = "fmi2SetString",
        do_step: fmi2DoStepTYPE = "fmi2DoStep",
        cancel_step: fmi2CancelStepTYPE = "fmi2CancelStep",
        get_status: fmi2GetStatusTYPE = "fmi2GetStatus",
        get_real_status: fmi2GetRealStatusTYPE = "fmi2GetRealStatus",
        get_integer_status: fmi2GetIntegerStatusTYPE = "fmi2GetIntegerStatus",
        get_boolean_status: fmi2GetBooleanStatusTYPE = "fmi2GetBooleanStatus",
        get_string_status: fmi2GetStringStatusTYPE = "fmi2GetStringStatus",
    }
    optional {
        get_fmu_state: fmi2GetFMUstateTYPE = "fmi2GetFMUstate" if get_set_state,
        set_fmu_state: fmi2SetFMUstateTYPE = "fmi2SetFMUstate" if get_set_state,
        free_fmu_state: fmi2FreeFMUstateTYPE = "fmi2FreeFMUstate" if get_set_state,
        serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE = "fmi2SerializedFMUstateSize" if serialize_state,
        serialize_fmu_state: fmi2SerializeFMUstateTYPE = "fmi2SerializeFMUstate" if serialize_state,
        de_serialize_fmu_state: fmi2DeSerializeFMUstateTYPE = "fmi2DeSerializeFMUstate" if serialize_state,
        get_directional_derivative: fmi2GetDirectionalDerivativeTYPE = "fmi2GetDirectionalDerivative" if directional_derivative,
        set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE = "fmi2SetRealInputDerivatives" if input_derivatives,
        get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE = "fmi2GetRealOutputDerivatives" if output_derivatives,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_table_names_all_34_functions_of_fmi2_cs() {
        assert_eq!(super::ALL_SYMBOLS.len(), 34);
        let unique: std::collections::BTreeSet<_> = super::ALL_SYMBOLS.iter().collect();
        assert_eq!(unique.len(), 34);
    }
}
