//! The running sums of the primary quantities and the per-value batch statistics (Welford) behind
//! the averages and their standard errors.

use crate::analysis::fields::Derived;
use serde::Serialize;

/// Welford running mean and squared deviations, value by value; non-finite values are skipped.
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
pub(super) struct RunningStatistics {
    pub(super) count: Vec<u32>,
    pub(super) mean: Vec<f64>,
    pub(super) squared_deviations: Vec<f64>,
}

impl RunningStatistics {
    pub(super) fn add(&mut self, values: &[f64]) {
        if self.mean.len() != values.len() {
            // First batch (the derived layout is fixed by the selection).
            *self = Self {
                count: vec![0; values.len()],
                mean: vec![0.0; values.len()],
                squared_deviations: vec![0.0; values.len()],
            };
        }
        for (k, &x) in values.iter().enumerate() {
            if !x.is_finite() {
                continue;
            }
            self.count[k] += 1;
            let delta = x - self.mean[k];
            self.mean[k] += delta / f64::from(self.count[k]);
            self.squared_deviations[k] += delta * (x - self.mean[k]);
        }
    }

    /// Standard error of the mean of value `k`.
    pub(super) fn standard_error(&self, k: usize) -> f64 {
        match self.count.get(k) {
            Some(&n) if n >= 2 => {
                let n = f64::from(n);
                (self.squared_deviations[k] / (n - 1.0) / n).sqrt()
            }
            _ => f64::NAN,
        }
    }
}

/// All values of a [`Derived`] in one fixed order: cell fields, y profiles, z profiles,
/// scalars.
pub(super) fn flatten(d: &Derived) -> Vec<f64> {
    let mut out = Vec::new();
    for f in d
        .cell_fields
        .iter()
        .chain(&d.y_profiles)
        .chain(&d.z_profiles)
    {
        out.extend_from_slice(&f.values);
    }
    out.extend(d.scalars.iter().map(|s| s.value));
    out
}

/// Sums of the primary quantities over some samples.
#[derive(Debug, Clone, Default, PartialEq, Serialize, serde::Deserialize)]
pub(super) struct PrimarySums {
    pub(super) sum: Vec<f64>,
    pub(super) samples: u64,
}

impl PrimarySums {
    pub(super) fn add(&mut self, values: &[f64]) {
        if self.sum.len() != values.len() {
            self.sum = vec![0.0; values.len()];
            self.samples = 0;
        }
        for (s, v) in self.sum.iter_mut().zip(values) {
            *s += v;
        }
        self.samples += 1;
    }

    pub(super) fn mean(&self) -> Vec<f64> {
        let n = self.samples.max(1) as f64;
        self.sum.iter().map(|s| s / n).collect()
    }

    pub(super) fn clear(&mut self) {
        self.sum.iter_mut().for_each(|s| *s = 0.0);
        self.samples = 0;
    }
}
