//! Integration tests of neuromotor-som.
