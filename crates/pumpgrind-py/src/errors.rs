//! pumpgrind's typed errors as Python exceptions: bad input → `PumpgrindInputError` (a
//! `ValueError`), a computation that could not be completed → `PumpgrindNumericalError` (a
//! `RuntimeError`). The message is the CLI's one line with each refused parameter named by
//! the Python keyword argument that sets it (`bore_mm = 0.5: …` where the CLI says
//! `--bore = 0.5: …`), or by the library's key where no keyword sets it.

use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};

use pumpgrind::error::{CoreParam, Dimension, Names};

create_exception!(
    _pumpgrind,
    PumpgrindInputError,
    PyValueError,
    "Bad input: a refused argument or parameter, in one line naming it, its value and the accepted range."
);
create_exception!(
    _pumpgrind,
    PumpgrindNumericalError,
    PyRuntimeError,
    "A computation on valid input that could not be completed."
);

/// The keyword argument of the Python API that sets a core parameter.
fn core_keyword(p: CoreParam) -> Option<String> {
    let k = match p {
        CoreParam::TargetSettle => "target_settle",
        CoreParam::Overshoot => "overshoot",
        CoreParam::PhaseMargin => "phase_margin",
        CoreParam::GainMargin => "gain_margin_db",
        CoreParam::SettleBand => "band",
        CoreParam::Kp => "kp",
        CoreParam::Ki => "ki",
        CoreParam::Kd => "kd",
        CoreParam::Tf => "tf",
        _ => return None,
    };
    Some(k.to_string())
}

/// The keyword argument of the Python API that sets a domain parameter.
fn domain_keyword(p: pumpgrind::Param) -> Option<String> {
    use pumpgrind::Param;
    let k = match p {
        Param::Cylinder(Dimension::Bore) => "bore_mm",
        Param::Cylinder(Dimension::Rod) => "rod_mm",
        Param::Cylinder(Dimension::Stroke) => "stroke_mm",
        Param::Load => "load_n",
        _ => return None,
    };
    Some(k.to_string())
}

/// A bad-input exception with `msg`.
pub fn input(msg: impl Into<String>) -> PyErr {
    PumpgrindInputError::new_err(msg.into())
}

/// The exception of a domain error, by its cause.
pub fn domain(e: pumpgrind::Error) -> PyErr {
    let names = Names {
        core: &core_keyword,
        domain: &domain_keyword,
    };
    let msg = e.message_with(&names);
    if e.is_bad_input() {
        PumpgrindInputError::new_err(msg)
    } else {
        PumpgrindNumericalError::new_err(msg)
    }
}

/// The exception of a core error, by its cause.
pub fn core(e: ctrlkit::Error) -> PyErr {
    domain(e.into())
}
