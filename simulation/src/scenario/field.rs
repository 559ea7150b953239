//! A field of a file and what is wrong with it: what every check of the scenario returns, and
//! the scenario turns into an error that names the file too.

pub(crate) use files::FieldError;

/// The [`FieldError`] of a field's dotted path and the reason.
pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> FieldError {
    FieldError::new(field, reason)
}

/// The plausible range of a scenario's number: inclusive bounds and the unit, for messages.
pub(crate) type Range = (f64, f64, &'static str);

/// `v` within `range`, else the error naming `field` and the range.
pub(crate) fn in_range(field: &str, v: f64, (min, max, unit): Range) -> Result<f64, FieldError> {
    files::in_range(field, v, min, max, unit)
}
