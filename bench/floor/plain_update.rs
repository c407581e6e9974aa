//! The floor the fused plan must beat by 3× (issue: the on-line update): a plain hand-written
//! Rust loop over the Newton–Xu network 5 → 13 → 20 → 1 — no engine, fixed-size arrays,
//! libm's `tanh`, forward, backward and the SGD step fused by hand in the obvious order. It is
//! what a careful engineer writes without SIMD; compiled into `time_online` (crates/nn/examples)
//! and timed beside the engine and the plan in one process.

/// The network's parameters, row-major per unit as the engine stores them.
#[derive(Debug, Clone)]
pub struct Plain {
    pub w1: [[f64; 5]; 13],
    pub b1: [f64; 13],
    pub w2: [[f64; 13]; 20],
    pub b2: [f64; 20],
    pub w3: [f64; 20],
    pub b3: f64,
}

impl Plain {
    /// From the engine's parameter vector (row-major `units × (inputs + bias)` per layer).
    pub fn from_params(p: &[f64]) -> Plain {
        let mut s = Plain {
            w1: [[0.0; 5]; 13],
            b1: [0.0; 13],
            w2: [[0.0; 13]; 20],
            b2: [0.0; 20],
            w3: [0.0; 20],
            b3: 0.0,
        };
        let mut k = 0;
        for u in 0..13 {
            for i in 0..5 {
                s.w1[u][i] = p[k];
                k += 1;
            }
            s.b1[u] = p[k];
            k += 1;
        }
        for u in 0..20 {
            for i in 0..13 {
                s.w2[u][i] = p[k];
                k += 1;
            }
            s.b2[u] = p[k];
            k += 1;
        }
        for i in 0..20 {
            s.w3[i] = p[k];
            k += 1;
        }
        s.b3 = p[k];
        s
    }

    /// One on-line update toward target `t` with step `lr`; returns the output before it.
    #[inline(never)]
    pub fn update(&mut self, x: &[f64; 5], t: f64, lr: f64) -> f64 {
        let mut h1 = [0.0; 13];
        for u in 0..13 {
            let mut z = self.b1[u];
            for i in 0..5 {
                z += self.w1[u][i] * x[i];
            }
            h1[u] = z.tanh();
        }
        let mut h2 = [0.0; 20];
        for u in 0..20 {
            let mut z = self.b2[u];
            for i in 0..13 {
                z += self.w2[u][i] * h1[i];
            }
            h2[u] = z.tanh();
        }
        let mut y = self.b3;
        for i in 0..20 {
            y += self.w3[i] * h2[i];
        }
        let d3 = y - t;
        let mut d2 = [0.0; 20];
        for u in 0..20 {
            d2[u] = self.w3[u] * d3 * (1.0 - h2[u] * h2[u]);
            self.w3[u] -= lr * d3 * h2[u];
        }
        self.b3 -= lr * d3;
        let mut g1 = [0.0; 13];
        for u in 0..20 {
            for i in 0..13 {
                g1[i] += self.w2[u][i] * d2[u];
                self.w2[u][i] -= lr * d2[u] * h1[i];
            }
            self.b2[u] -= lr * d2[u];
        }
        for u in 0..13 {
            let d1 = g1[u] * (1.0 - h1[u] * h1[u]);
            for i in 0..5 {
                self.w1[u][i] -= lr * d1 * x[i];
            }
            self.b1[u] -= lr * d1;
        }
        y
    }
}
