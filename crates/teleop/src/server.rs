//! The server (to come).
