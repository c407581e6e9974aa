//! One module per subcommand.

pub(crate) mod dynamics;
pub(crate) mod fit;
pub(crate) mod models;
pub(crate) mod plan;
pub(crate) mod reproduce;
pub(crate) mod som;
