//! One module per subcommand.

pub mod categories;
