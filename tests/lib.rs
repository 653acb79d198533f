//! End-to-end integration tests of ardet; each file in this folder tests one behaviour.
