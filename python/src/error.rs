//! The package's exceptions and the conversion of the Rust errors into them.

use pyo3::PyErr;
use pyo3::exceptions::PyException;

pyo3::create_exception!(
    ardet,
    ArdetError,
    PyException,
    "An error from ardet, with the message the `ardet` CLI prints for the same failure."
);
pyo3::create_exception!(
    ardet,
    InputError,
    ArdetError,
    "Invalid input: a non-finite pose, a zero focal length, a box outside the image, an array \
     of the wrong shape... The message names the argument and the field."
);

/// Invalid input, naming the argument.
pub fn input(message: impl Into<String>) -> PyErr {
    InputError::new_err(message.into())
}

/// `ardet_core::Error` (validation of frames, boxes, categories): invalid input.
pub fn core(e: ardet_core::Error) -> PyErr {
    match e {
        ardet_core::Error::Stage { .. } => ArdetError::new_err(e.to_string()),
        _ => InputError::new_err(e.to_string()),
    }
}

/// Any other library error, with its chain of causes exactly as the CLI prints it.
pub fn any(e: impl Into<anyhow::Error>) -> PyErr {
    ArdetError::new_err(ardet_experiment::error_text::error_chain(&e.into()))
}
