//! A fixed-size latency histogram: 100 ns buckets up to 1 ms, then 10 us buckets up to 100 ms,
//! and an overflow bucket. Recording never allocates.

/// Bucket counts and the maximum seen.
pub struct Histogram {
    fine: [u64; 10_000],
    coarse: [u64; 9_900],
    overflow: u64,
    max_ns: u64,
    count: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram {
            fine: [0; 10_000],
            coarse: [0; 9_900],
            overflow: 0,
            max_ns: 0,
            count: 0,
        }
    }
}

impl Histogram {
    /// Records one value, ns.
    pub fn record(&mut self, ns: u64) {
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
        if ns < 1_000_000 {
            self.fine[(ns / 100) as usize] += 1;
        } else if ns < 100_000_000 {
            self.coarse[((ns - 1_000_000) / 10_000) as usize] += 1;
        } else {
            self.overflow += 1;
        }
    }

    /// Values recorded.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The largest value, ns.
    pub fn max(&self) -> u64 {
        self.max_ns
    }

    /// The `q`-quantile (0..1), ns: the upper edge of the bucket holding it.
    pub fn quantile(&self, q: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let rank = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0;
        for (i, c) in self.fine.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return (i as u64 + 1) * 100;
            }
        }
        for (i, c) in self.coarse.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return 1_000_000 + (i as u64 + 1) * 10_000;
            }
        }
        self.max_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_land_in_the_right_bucket() {
        let mut h = Histogram::default();
        for ns in 1..=1000u64 {
            h.record(ns * 1000);
        }
        assert_eq!(h.quantile(0.5), 500_100);
        assert_eq!(h.quantile(0.99), 990_100);
        assert_eq!(h.max(), 1_000_000);
        h.record(500_000_000);
        assert_eq!(h.quantile(1.0), 500_000_000);
    }
}
