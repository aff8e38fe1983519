//! Derivatives of sampled signals.

/// The derivative of `values` sampled at strictly increasing `time`: at each
/// sample the slope of the least-squares line through the `window` samples
/// centred on it (fewer at the record's ends, at least two). `window = 3` on
/// uniform samples is the central difference `(x[i+1] − x[i−1]) / (t[i+1] − t[i−1])`;
/// a wider window smooths, its noise falling as `window^(-3/2)`, at the cost of
/// rounding corners shorter than the window.
pub fn slope_over_window(time: &[f64], values: &[f64], window: usize) -> Vec<f64> {
    let n = time.len().min(values.len());
    let half = window.max(3) / 2;
    (0..n)
        .map(|i| {
            let (from, to) = (i.saturating_sub(half), (i + half + 1).min(n));
            let (t, x) = (&time[from..to], &values[from..to]);
            let count = t.len() as f64;
            // Centred on the window's mean time, so the sums do not cancel.
            let t_mean = t.iter().sum::<f64>() / count;
            let x_mean = x.iter().sum::<f64>() / count;
            let (mut stt, mut stx) = (0.0, 0.0);
            for (tk, xk) in t.iter().zip(x) {
                let dt = tk - t_mean;
                stt += dt * dt;
                stx += dt * (xk - x_mean);
            }
            if stt > 0.0 {
                stx / stt
            } else {
                0.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_samples_are_central_differences_and_a_line_is_exact() {
        let t: Vec<f64> = (0..50).map(|i| 0.01 * i as f64 + 0.001 * (i % 3) as f64).collect();
        let x: Vec<f64> = t.iter().map(|t| 3.0 - 2.0 * t).collect();
        for w in [3, 7, 21] {
            for s in slope_over_window(&t, &x, w) {
                assert!((s + 2.0).abs() < 1e-9, "{s}");
            }
        }
        let u: Vec<f64> = (0..10).map(|i| 0.5 * i as f64).collect();
        let y: Vec<f64> = u.iter().map(|t| t * t).collect();
        let d = slope_over_window(&u, &y, 3);
        assert!((d[4] - (y[5] - y[3]) / (u[5] - u[3])).abs() < 1e-12);
    }
}
