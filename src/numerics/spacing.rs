//! Sample points of an interval.

/// Points `lo..=hi`, `count` of them, evenly spaced.
pub fn linspace(lo: f64, hi: f64, count: usize) -> impl Iterator<Item = f64> {
    let last = count.saturating_sub(1).max(1) as f64;
    (0..count).map(move |i| {
        if i + 1 == count {
            hi
        } else {
            lo + (hi - lo) * i as f64 / last
        }
    })
}
