//! The window of an update on a square lattice: the rows and columns it covers and their
//! separable factors, filled by `Som::square_window` and read by the row-major and the
//! column-wise updates.

/// The widest window of the square path (2 · 32 + 1 neurons a side).
pub(super) const WINDOW_MAX: usize = 65;

/// The rows and columns an update on a square lattice covers: `ri[..nr]`, `ci[..nc]`, with
/// their separable neighbourhood factors `fr`, `fc`.
pub(super) struct SquareWindow {
    pub(super) nr: usize,
    pub(super) nc: usize,
    pub(super) ri: [usize; WINDOW_MAX],
    pub(super) ci: [usize; WINDOW_MAX],
    pub(super) fr: [f64; WINDOW_MAX],
    pub(super) fc: [f64; WINDOW_MAX],
}

impl SquareWindow {
    /// An empty window, to be filled by `Som::square_window`.
    pub(super) fn new() -> SquareWindow {
        SquareWindow {
            nr: 0,
            nc: 0,
            ri: [0; WINDOW_MAX],
            ci: [0; WINDOW_MAX],
            fr: [0.0; WINDOW_MAX],
            fc: [0.0; WINDOW_MAX],
        }
    }
}
