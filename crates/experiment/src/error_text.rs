//! How a failed command's error reads: one line, its chain of causes (the CLI's `error: …`
//! and the Python package's exception messages are this text).

/// `outer: cause: root`, skipping a cause whose text its parent already shows (library errors
/// often print their source in their own message).
///
/// ```
/// let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
/// let e = anyhow::Error::new(io).context("reading gt.json: no such file").context("ardet eval");
/// assert_eq!(ardet_experiment::error_text::error_chain(&e), "ardet eval: reading gt.json: no such file");
/// ```
pub fn error_chain(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    let mut last = text.clone();
    for cause in e.chain().skip(1) {
        let message = cause.to_string();
        if !last.contains(&message) {
            text.push_str(": ");
            text.push_str(&message);
        }
        last = message;
    }
    text
}

#[cfg(test)]
mod tests {
    use super::error_chain;

    #[test]
    fn error_chain_skips_causes_the_message_already_shows() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = anyhow::Error::new(io)
            .context("reading gt.json: no such file")
            .context("ardet eval");
        assert_eq!(error_chain(&e), "ardet eval: reading gt.json: no such file");
        let e = anyhow::anyhow!("root").context("outer");
        assert_eq!(error_chain(&e), "outer: root");
    }
}
