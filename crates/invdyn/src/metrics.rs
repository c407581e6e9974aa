//! Error measures shared by the methods and the comparison.

/// Normalised mean squared error per output: MSE / variance of the target.
pub fn nmse(y: &[f64], pred: &[f64], outputs: usize) -> Vec<f64> {
    (0..outputs)
        .map(|o| {
            let t: Vec<f64> = y.iter().skip(o).step_by(outputs).copied().collect();
            let p: Vec<f64> = pred.iter().skip(o).step_by(outputs).copied().collect();
            let mean = t.iter().sum::<f64>() / t.len().max(1) as f64;
            let var = t.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / t.len().max(1) as f64;
            let mse =
                t.iter().zip(&p).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / t.len().max(1) as f64;
            mse / var.max(1e-300)
        })
        .collect()
}

/// Mean squared error over all outputs.
pub fn mse(y: &[f64], pred: &[f64]) -> f64 {
    y.iter().zip(pred).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / y.len().max(1) as f64
}

/// Per-column mean and (population) standard deviation of a row-major block `w` wide (a
/// constant column gets scale 1, so standardising it cannot divide by zero).
pub fn column_moments(v: &[f64], w: usize) -> (Vec<f64>, Vec<f64>) {
    let n = (v.len() / w.max(1)).max(1) as f64;
    let mean: Vec<f64> = (0..w).map(|k| v.iter().skip(k).step_by(w).sum::<f64>() / n).collect();
    let sd = (0..w)
        .map(|k| {
            let s = (v.iter().skip(k).step_by(w).map(|x| (x - mean[k]).powi(2)).sum::<f64>() / n)
                .sqrt();
            if s > 1e-12 {
                s
            } else {
                1.0
            }
        })
        .collect();
    (mean, sd)
}
