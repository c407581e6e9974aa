//! Map quality: quantization error, topographic error, U-matrix, hit counts.

use rayon::prelude::*;

use crate::lattice::Connectivity;
use crate::map::Som;

fn rows(som: &Som, data: &[f64]) -> usize {
    data.len() / som.dim()
}

/// Mean Euclidean distance from each sample to its winner's weights (default matching mask,
/// NaN components skipped).
pub fn quantization_error(som: &Som, data: &[f64]) -> f64 {
    let d = som.dim();
    let n = rows(som, data);
    if n == 0 {
        return f64::NAN;
    }
    let errs: Vec<f64> = (0..n)
        .into_par_iter()
        .with_min_len(256)
        .map(|r| {
            let x = &data[r * d..(r + 1) * d];
            let w = som.weight(som.winner(x));
            w.iter()
                .zip(x)
                .filter(|(_, b)| !b.is_nan())
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    errs.iter().sum::<f64>() / n as f64
}

/// Share of samples whose best and second-best neurons are not adjacent on the lattice under
/// `conn` (wrapping on a toroidal lattice; the six neighbours on a hexagonal one).
pub fn topographic_error(som: &Som, data: &[f64], conn: Connectivity) -> f64 {
    let d = som.dim();
    let n = rows(som, data);
    if n == 0 || som.len() < 2 {
        return f64::NAN;
    }
    let bad: Vec<bool> = (0..n)
        .into_par_iter()
        .with_min_len(256)
        .map(|r| {
            let (b, s) = som.best_two(&data[r * d..(r + 1) * d]);
            !som.lattice().adjacent(b, s, conn)
        })
        .collect();
    bad.iter().filter(|&&x| x).count() as f64 / n as f64
}

/// Per neuron, the mean weight-space distance to its lattice neighbours.
pub fn u_matrix(som: &Som, conn: Connectivity) -> Vec<f64> {
    let mut nb = Vec::new();
    (0..som.len())
        .map(|i| {
            som.lattice().neighbours(i, conn, &mut nb);
            if nb.is_empty() {
                return 0.0;
            }
            let wi = som.weight(i);
            nb.iter()
                .map(|&j| {
                    wi.iter().zip(som.weight(j)).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt()
                })
                .sum::<f64>()
                / nb.len() as f64
        })
        .collect()
}

/// How many samples each neuron wins.
pub fn hits(som: &Som, data: &[f64]) -> Vec<usize> {
    let d = som.dim();
    let mut h = vec![0; som.len()];
    for r in 0..rows(som, data) {
        h[som.winner(&data[r * d..(r + 1) * d])] += 1;
    }
    h
}
