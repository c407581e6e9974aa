//! One module per subcommand.

pub(crate) mod dynamics;
pub(crate) mod models;
pub(crate) mod reproduce;
