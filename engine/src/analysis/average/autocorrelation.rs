//! The integrated autocorrelation time of a time series by Sokal's automatic windowing, with the
//! Madras–Sokal standard error: how many independent samples a correlated series is worth, and
//! so how long a batch of the batch-means error has to be.
//!
//! Convention: for a series x₁ … x_N at spacing Δt,
//! τ_int = Δt (½ + Σ_{t=1}^{M} ρ(t)), with ρ(t) = C(t)/C(0) and
//! C(t) = (1/N) Σ_{i=1}^{N−t} (xᵢ − x̄)(x_{i+t} − x̄), the window M the smallest with
//! M ≥ c τ_int(M)/Δt, c = [`WINDOW_FACTOR`] = 5 (A. D. Sokal, "Monte Carlo methods in
//! statistical mechanics: foundations and new algorithms", Cargèse lectures 1996, §3). Then the
//! variance of the mean of the series is 2 τ_int σ²/T with T = N Δt: white noise has
//! τ_int = Δt/2 and N_eff = T/(2 τ_int) = N independent samples; an AR(1) series of coefficient
//! φ has τ_int = Δt (1 + φ)/(2 (1 − φ)). Standard error (N. Madras, A. D. Sokal, J. Stat. Phys.
//! 50, 109 (1988)): var τ_int ≈ 2 (2M + 1)/N · τ_int². An anti-correlated series can give
//! τ_int below Δt/2 (for one alternating in sign, ≤ 0: its mean is known better than white
//! noise's); the estimate is returned as it comes.

use serde::Serialize;
use std::fmt;

/// The window factor c of Sokal's automatic windowing (M ≥ c τ_int): 5 makes the bias of the
/// cut-off tail e^{−c}-small for an exponential decay while keeping the variance ∝ M low.
pub const WINDOW_FACTOR: f64 = 5.0;

/// Fewest points for an estimate.
pub const MIN_POINTS: usize = 32;

/// The window M may reach at most this fraction of the points: beyond it the series is too short
/// for the Madras–Sokal error (which assumes M ≪ N) and the subtracted mean biases ρ(t) low.
pub const MAX_WINDOW_FRACTION: f64 = 0.1;

/// An integrated autocorrelation time, in units of the series' spacing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IntegratedAutocorrelation {
    /// τ_int / Δt = ½ + Σ_{t=1}^{M} ρ(t).
    pub tau_steps: f64,
    /// Madras–Sokal standard error of `tau_steps`, √(2 (2M + 1)/N) τ_int/Δt.
    pub standard_error_steps: f64,
    /// The window M, points.
    pub window: usize,
    /// Points of the series, N.
    pub points: usize,
}

impl IntegratedAutocorrelation {
    /// Effective number of independent points, N/(2 τ_int/Δt) (= T/(2 τ_int)).
    pub fn effective_samples(&self) -> f64 {
        self.points as f64 / (2.0 * self.tau_steps)
    }
}

/// Why a series gives no estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CannotEstimate {
    /// Fewer than [`MIN_POINTS`] points.
    TooFewPoints,
    /// A point is NaN or infinite (undefined in its block).
    NotFinite,
    /// Every point the same: no fluctuation to correlate.
    NoSpread,
    /// No window up to [`MAX_WINDOW_FRACTION`] of the series satisfies M ≥ c τ_int: the series
    /// is too short for its correlation time (or drifts).
    SeriesTooShort,
}

impl fmt::Display for CannotEstimate {
    /// What a reader is told.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::TooFewPoints => "fewer than 32 points",
            Self::NotFinite => "a point is undefined",
            Self::NoSpread => "no spread (every point equal)",
            Self::SeriesTooShort => {
                "series too short for its correlation time (no window M <= N/10 with M >= 5 tau_int)"
            }
        })
    }
}

/// τ_int of `series` (equally spaced, in time order, every point finite) by Sokal's automatic
/// windowing with the Madras–Sokal error (see the module documentation); the reason when it
/// cannot be estimated.
pub fn integrated_autocorrelation_time(
    series: &[f64],
) -> Result<IntegratedAutocorrelation, CannotEstimate> {
    let n = series.len();
    if n < MIN_POINTS {
        return Err(CannotEstimate::TooFewPoints);
    }
    if series.iter().any(|v| !v.is_finite()) {
        return Err(CannotEstimate::NotFinite);
    }
    let mean = series.iter().sum::<f64>() / n as f64;
    let centred: Vec<f64> = series.iter().map(|v| v - mean).collect();
    let lagged = |t: usize| -> f64 {
        centred[..n - t]
            .iter()
            .zip(&centred[t..])
            .map(|(a, b)| a * b)
            .sum::<f64>()
    };
    let c0 = lagged(0);
    if c0 <= 0.0 {
        return Err(CannotEstimate::NoSpread);
    }
    let max_window = (MAX_WINDOW_FRACTION * n as f64).floor() as usize;
    let mut tau = 0.5;
    for m in 1..=max_window {
        tau += lagged(m) / c0;
        if m as f64 >= WINDOW_FACTOR * tau {
            return Ok(IntegratedAutocorrelation {
                tau_steps: tau,
                standard_error_steps: (2.0 * (2 * m + 1) as f64 / n as f64).sqrt() * tau,
                window: m,
                points: n,
            });
        }
    }
    Err(CannotEstimate::SeriesTooShort)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// A deterministic standard normal stream (splitmix64 and Box–Muller).
    struct Normal(u64);

    impl Normal {
        fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }

        fn next(&mut self) -> f64 {
            let (u, v) = (self.uniform(), self.uniform());
            (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
        }
    }

    /// xₖ = φ xₖ₋₁ + εₖ started from its stationary distribution.
    pub(in crate::analysis::average) fn ar1(phi: f64, n: usize, seed: u64) -> Vec<f64> {
        let mut normal = Normal(seed);
        let mut x = normal.next() / (1.0 - phi * phi).sqrt();
        (0..n)
            .map(|_| {
                x = phi * x + normal.next();
                x
            })
            .collect()
    }

    #[test]
    fn ar1_series_give_their_known_integrated_autocorrelation_time() {
        // τ_int/Δt = (1 + φ)/(2 (1 − φ)): 0.5, 1.5, 4.5, 9.5, 19.5. Tolerance: 4 Madras–Sokal
        // standard errors of the estimate itself (plus the cut-off tail φ^{M+1}/(1 − φ), below
        // 1 % of τ at c = 5), for each of three seeds.
        for phi in [0.0, 0.5, 0.8, 0.9, 0.95] {
            let exact = (1.0 + phi) / (2.0 * (1.0 - phi));
            for seed in [1, 2, 3] {
                let est = integrated_autocorrelation_time(&ar1(phi, 200_000, seed))
                    .unwrap_or_else(|e| panic!("φ = {phi}: {e}"));
                let tail = phi.powi(est.window as i32 + 1) / (1.0 - phi);
                assert!(
                    (est.tau_steps - exact).abs() < 4.0 * est.standard_error_steps + tail,
                    "φ = {phi}, seed {seed}: {est:?} against {exact}"
                );
                assert!(est.window as f64 >= WINDOW_FACTOR * est.tau_steps);
                assert!(est.standard_error_steps < 0.05 * exact, "{est:?}");
            }
        }
    }

    #[test]
    fn white_noise_has_half_a_step_and_every_point_independent() {
        let est = integrated_autocorrelation_time(&ar1(0.0, 100_000, 9))
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(
            (est.tau_steps - 0.5).abs() < 4.0 * est.standard_error_steps,
            "{est:?}"
        );
        // c τ = 2.5: the window is the first M ≥ 2.5 up to noise.
        assert!(est.window <= 4, "{est:?}");
        let n_eff = est.effective_samples();
        assert!((n_eff / 100_000.0 - 1.0).abs() < 0.05, "{n_eff}");
    }

    #[test]
    fn too_short_or_flat_series_cannot_be_estimated() {
        // φ = 0.95 (τ_int = 19.5 steps, window ≈ 100) over 300 points: no window ≤ 30 fits.
        assert_eq!(
            integrated_autocorrelation_time(&ar1(0.95, 300, 4)),
            Err(CannotEstimate::SeriesTooShort)
        );
        // A drift never decorrelates.
        let ramp: Vec<f64> = (0..1000).map(f64::from).collect();
        assert_eq!(
            integrated_autocorrelation_time(&ramp),
            Err(CannotEstimate::SeriesTooShort)
        );
        assert_eq!(
            integrated_autocorrelation_time(&ar1(0.0, MIN_POINTS - 1, 5)),
            Err(CannotEstimate::TooFewPoints)
        );
        assert_eq!(
            integrated_autocorrelation_time(&[]),
            Err(CannotEstimate::TooFewPoints)
        );
        let mut gap = ar1(0.0, 100, 6);
        gap[50] = f64::NAN;
        assert_eq!(
            integrated_autocorrelation_time(&gap),
            Err(CannotEstimate::NotFinite)
        );
        assert_eq!(
            integrated_autocorrelation_time(&[2.0; 100]),
            Err(CannotEstimate::NoSpread)
        );
    }
}
