//! How serde errors name the field of a session file.

/// The field path and the reason of a serde error, as [`crate::SessionError::Format`] names
/// them: `detections[0].bbox` and `invalid length 3, …`; a missing field is named itself
/// (`detections[0].p`, "missing"), and the document root is the empty field.
pub(crate) fn serde_field(e: &serde_path_to_error::Error<serde_json::Error>) -> (String, String) {
    let path = e.path().to_string();
    let path = if path == "." { String::new() } else { path };
    let message = e.inner().to_string();
    let message = match message.find(" at line ") {
        Some(i) => message[..i].to_owned(),
        None => message,
    };
    if let Some(name) = message
        .strip_prefix("missing field `")
        .and_then(|m| m.strip_suffix('`'))
    {
        let field = if path.is_empty() {
            name.to_owned()
        } else {
            format!("{path}.{name}")
        };
        return (field, "missing".to_owned());
    }
    (path, message)
}
