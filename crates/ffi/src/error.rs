//! Status codes, the thread-local last error, and the guard every exported function runs in:
//! no panic crosses the boundary.

use std::cell::RefCell;
use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// What an `ardet_*` function returns. On anything but `ARDET_STATUS_OK`,
/// `ardet_last_error()` says what went wrong, naming the argument and the field.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArdetStatus {
    /// Success.
    Ok = 0,
    /// A required pointer argument is null.
    NullArgument = 1,
    /// An argument or one of its fields is invalid (the message names it).
    InvalidArgument = 2,
    /// An output buffer is too small; the call says how large it must be.
    BufferTooSmall = 3,
    /// A file could not be read or written (the message names it).
    Io = 4,
    /// The call needs something this build or configuration does not have (an ONNX model
    /// without the `onnx` feature, a map without the semantic-map module).
    Unsupported = 5,
    /// The pipeline failed on valid input (a stage's error).
    Pipeline = 6,
    /// A bug: Rust code panicked. The panic was caught; the pipeline handle is poisoned.
    Panic = 7,
    /// The pipeline handle was poisoned by an earlier panic: free it and make a new one.
    Poisoned = 8,
}

/// An error on its way to the caller.
#[derive(Debug)]
pub(crate) struct FfiError {
    pub(crate) status: ArdetStatus,
    pub(crate) message: String,
}

impl FfiError {
    pub(crate) fn new(status: ArdetStatus, message: String) -> Self {
        FfiError { status, message }
    }
    pub(crate) fn invalid(message: String) -> Self {
        Self::new(ArdetStatus::InvalidArgument, message)
    }
    pub(crate) fn null(argument: &str) -> Self {
        Self::new(ArdetStatus::NullArgument, format!("{argument} is null"))
    }
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_last_error(message: &str) {
    // An interior NUL cannot reach C: it is replaced.
    let message = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = message);
}

/// The message of the last failed call on this thread ("" when none failed yet).
///
/// Thread safety: per thread. Ownership: the string belongs to ardet and stays valid until
/// the next `ardet_*` call on the same thread; copy it to keep it. Never null.
#[unsafe(no_mangle)]
pub extern "C" fn ardet_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// Runs `body`, turning its error or panic into a status and the last error.
pub(crate) fn guard(body: impl FnOnce() -> Result<(), FfiError>) -> ArdetStatus {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => ArdetStatus::Ok,
        Ok(Err(e)) => {
            set_last_error(&e.message);
            e.status
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_last_error(&format!(
                "internal error (a bug in ardet, please report): {what}"
            ));
            ArdetStatus::Panic
        }
    }
}
