//! The bench loop's timing statistics in fixed memory: a log-linear histogram of durations
//! (ns), so a run of any length is summarised (median, 99th percentile, maximum) without
//! keeping one value per cycle.

/// Sub-buckets per power of two: values below it are exact, above it within 1/256 (0.4 %).
const SUB_BITS: u32 = 8;
const SUB: u64 = 1 << SUB_BITS;
/// Enough buckets for every `u64`.
const BUCKETS: usize = ((64 - SUB_BITS as usize) + 1) * SUB as usize;

/// A histogram of durations in nanoseconds, allocated once.
#[derive(Debug, Clone)]
pub struct Histogram {
    counts: Vec<u64>,
    total: u64,
    max: u64,
}

/// Percentiles of the recorded durations, in µs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Jitter {
    /// The median.
    pub p50_us: f64,
    /// The 99th percentile.
    pub p99_us: f64,
    /// The largest value (exact).
    pub max_us: f64,
}

fn bucket(v: u64) -> usize {
    if v < SUB {
        return v as usize;
    }
    let shift = 63 - v.leading_zeros() - SUB_BITS;
    let mantissa = (v >> shift) - SUB;
    ((u64::from(shift) + 1) * SUB + mantissa) as usize
}

/// The middle of a bucket's range of values.
fn value(index: usize) -> f64 {
    let i = index as u64;
    if i < SUB {
        return i as f64;
    }
    let shift = i / SUB - 1;
    let low = (SUB + i % SUB) << shift;
    low as f64 + ((1u64 << shift) as f64 - 1.0) / 2.0
}

impl Default for Histogram {
    fn default() -> Self {
        Self {
            counts: vec![0; BUCKETS],
            total: 0,
            max: 0,
        }
    }
}

impl Histogram {
    /// Adds one duration (ns). Allocates nothing.
    pub fn record(&mut self, ns: u64) {
        self.counts[bucket(ns)] += 1;
        self.total += 1;
        self.max = self.max.max(ns);
    }

    /// The median, the 99th percentile (nearest rank, as a bucket's middle, capped at the
    /// exact maximum) and the maximum, in µs; zeros when nothing was recorded.
    pub fn jitter(&self) -> Jitter {
        if self.total == 0 {
            return Jitter::default();
        }
        let at = |q: f64| {
            // The value of rank round((n - 1) q), counting from 0.
            let rank = ((self.total - 1) as f64 * q).round() as u64;
            let mut seen = 0u64;
            for (i, &c) in self.counts.iter().enumerate() {
                seen += c;
                if seen > rank {
                    return value(i).min(self.max as f64) / 1e3;
                }
            }
            self.max as f64 / 1e3
        };
        Jitter {
            p50_us: at(0.5),
            p99_us: at(0.99),
            max_us: self.max as f64 / 1e3,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_exact_and_bucketed_values() {
        let mut h = Histogram::default();
        assert_eq!(h.jitter(), Jitter::default());
        for x in 1..=100u64 {
            h.record(x);
        }
        let j = h.jitter();
        assert_eq!((j.p50_us, j.p99_us, j.max_us), (0.051, 0.099, 0.1));
        // Microseconds: within the bucket width (0.4 %).
        let mut h = Histogram::default();
        for x in 1..=100u64 {
            h.record(x * 1000);
        }
        let j = h.jitter();
        assert!((j.p50_us - 51.0).abs() <= 51.0 / 256.0, "{j:?}");
        assert!((j.p99_us - 99.0).abs() <= 99.0 / 256.0, "{j:?}");
        assert_eq!(j.max_us, 100.0);
    }

    #[test]
    fn every_value_lands_in_a_bucket_that_holds_it() {
        for v in [
            0,
            1,
            255,
            256,
            257,
            1000,
            123_456_789,
            u64::MAX / 3,
            u64::MAX,
        ] {
            let i = bucket(v);
            assert!(i < BUCKETS, "{v}");
            let mid = value(i);
            let width = if v < SUB { 0.0 } else { (v >> SUB_BITS) as f64 };
            assert!((mid - v as f64).abs() <= width.max(0.5), "{v} -> {mid}");
        }
    }
}
