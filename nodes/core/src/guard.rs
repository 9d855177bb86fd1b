//! A panic inside a dependency on data from outside (a malformed ONNX file
//! that trips an `unwrap` in tract, a damaged bag in the mcap crate) is that
//! input's error, not the node's end: [`catch_panic`] turns it into an
//! `Err` with the panic's message.

use std::panic::{catch_unwind, AssertUnwindSafe};

/// Runs `f`; a panic in it becomes `Err("{what}: {message}")`. Use it only
/// around code whose state is thrown away when it fails (a model being
/// loaded, one inference), since nothing is unwound back to consistency.
pub fn catch_panic<T>(what: &str, f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        let message = panic_message(payload.as_ref()).unwrap_or_else(|| "unknown panic".into());
        format!("{what}: {message} (a panic in a dependency, caught)")
    })
}

/// The message a panic was raised with (`panic!("...")` gives a `&str` or a
/// `String` payload), if it has one.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> Option<String> {
    payload.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| payload.downcast_ref::<String>().cloned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_an_error_with_its_message() {
        assert_eq!(catch_panic("adding", || 2 + 2), Ok(4));
        let err = catch_panic("loading", || -> u8 { panic!("no entry found for key") }).unwrap_err();
        assert!(err.starts_with("loading: no entry found for key"), "{err}");
    }
}
