//! The quadrature behind the pieces' node values: Gauss–Legendre rules (with the substitution
//! `t = m − h cos θ` that makes the square-root kinks at a part's ends analytic), the integral of
//! a part halved towards nearby kinks, and the areas of a slice disc cut by one or two lines.

use super::POINTS;
use std::f64::consts::PI;
use std::sync::OnceLock;

/// `∫_p^q f` by `rule`, halving the part towards an end while a kink lies beyond that end
/// closer than the part is long (`before`, `after`: distances to the nearest kinks beyond p and
/// q): the substitution only smooths kinks at the ends themselves, and a kink just outside
/// would spoil the convergence.
pub(super) fn integrate(
    f: &impl Fn(f64) -> f64,
    p: f64,
    q: f64,
    before: f64,
    after: f64,
    rule: &[(f64, f64)],
    depth: u32,
) -> f64 {
    let (m, h) = (0.5 * (p + q), 0.5 * (q - p));
    if depth < MAX_HALVINGS && before.min(after) < KINK_CLEARANCE * (q - p) {
        return integrate(f, p, m, before, after + h, rule, depth + 1)
            + integrate(f, m, q, before + h, after, rule, depth + 1);
    }
    h * rule.iter().map(|&(c, w)| w * f(m + h * c)).sum::<f64>()
}

/// A part is integrated whole when the kinks beyond its ends are at least this many times its
/// length away.
const KINK_CLEARANCE: f64 = 0.5;
/// Most halvings of a part (a kink closer than 2^-12 of the part carries a negligible volume).
const MAX_HALVINGS: u32 = 12;

/// Gauss–Legendre rule for `∫_{m−h}^{m+h} f(t) dt ≈ h Σ w f(m + h c)` with `t = m − h cos θ`:
/// pairs (c, w) = (−cos θ_i, (π/2) w_i sin θ_i).
pub(super) fn rule() -> &'static [(f64, f64)] {
    static RULE: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    RULE.get_or_init(|| substituted_rule(POINTS))
}

/// The `n`-point rule of [`rule`].
pub(super) fn substituted_rule(n: usize) -> Vec<(f64, f64)> {
    gauss_legendre(n)
        .into_iter()
        .map(|(x, w)| {
            let theta = 0.5 * PI * (1.0 + x);
            (-theta.cos(), 0.5 * PI * w * theta.sin())
        })
        .collect()
}

/// Nodes and weights of the `n`-point Gauss–Legendre rule on [−1, 1] (Newton on P_n).
pub(crate) fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let k = k as f64;
                    let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                    p0 = p1;
                    p1 = p2;
                }
                let pn = if n == 0 { 1.0 } else { p1 };
                let pm = if n == 1 { 1.0 } else { p0 };
                dp = n as f64 * (x * pn - pm) / (x * x - 1.0);
                let step = pn / dp;
                x -= step;
                if step.abs() < 1e-16 {
                    break;
                }
            }
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// Area of the disc of radius² `rho2` centred at the origin on the side `n·p > d` of a line
/// at distance `d` (|n| = 1), m².
pub(super) fn segment_area(rho2: f64, d: f64) -> f64 {
    let q = rho2 - d * d;
    if q <= 0.0 {
        return if d < 0.0 { PI * rho2 } else { 0.0 };
    }
    let s = q.sqrt();
    rho2 * s.atan2(d) - d * s
}

/// Area of the disc of radius² `rho2` at the origin with `p·(1, 0) > d1` and `p·n2 > d2`
/// (|n2| = 1), m².
pub(crate) fn two_line_area(rho2: f64, d1: f64, n2: [f64; 2], d2: f64) -> f64 {
    let n1 = [1.0, 0.0];
    if d1 * d1 >= rho2 {
        return if d1 < 0.0 {
            segment_area(rho2, d2)
        } else {
            0.0
        };
    }
    if d2 * d2 >= rho2 {
        return if d2 < 0.0 {
            segment_area(rho2, d1)
        } else {
            0.0
        };
    }
    // Both lines cut the disc. Their crossing point P solves p·n1 = d1, p·n2 = d2.
    let cross = n1[0] * n2[1] - n1[1] * n2[0];
    let corner = (cross != 0.0).then(|| {
        let py = d1;
        let pz = (d2 - n2[0] * d1) / n2[1];
        [py, pz]
    });
    match corner {
        Some(p) if p[0] * p[0] + p[1] * p[1] < rho2 => wedge_area(rho2, p, n1, n2),
        _ => {
            // The chords do not cross inside the disc: each lies wholly on one side of the
            // other line (tested at its midpoint, the foot of the perpendicular d·n).
            let first_kept_by_second = d1 * (n1[0] * n2[0] + n1[1] * n2[1]) > d2;
            let second_kept_by_first = d2 * n2[0] > d1;
            let (s1, s2) = (segment_area(rho2, d1), segment_area(rho2, d2));
            match (first_kept_by_second, second_kept_by_first) {
                (true, true) => (s1 + s2 - PI * rho2).max(0.0),
                (true, false) => s1,
                (false, true) => s2,
                (false, false) => 0.0,
            }
        }
    }
}

/// Area of the disc of radius² `rho2` at the origin inside the wedge with apex `p` (inside the
/// disc) kept by `n1·x > n1·p` and `n2·x > n2·p`: Green's theorem over the two rays and the arc,
/// the arc split at the bisector so each part spans less than π.
fn wedge_area(rho2: f64, p: [f64; 2], n1: [f64; 2], n2: [f64; 2]) -> f64 {
    let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    // Ray along line 1 into the side kept by line 2, and vice versa.
    let along = |n: [f64; 2], other: [f64; 2]| {
        let e = [-n[1], n[0]];
        if dot(e, other) >= 0.0 {
            e
        } else {
            [-e[0], -e[1]]
        }
    };
    let mut w1 = along(n1, n2);
    let mut w2 = along(n2, n1);
    if cross(w1, w2) < 0.0 {
        std::mem::swap(&mut w1, &mut w2);
    }
    let p2 = dot(p, p);
    let exit = |w: [f64; 2]| {
        let pw = dot(p, w);
        let lambda = -pw + (pw * pw + (rho2 - p2)).max(0.0).sqrt();
        [p[0] + lambda * w[0], p[1] + lambda * w[1]]
    };
    let mid = {
        let s = [w1[0] + w2[0], w1[1] + w2[1]];
        let l = dot(s, s).sqrt();
        [s[0] / l, s[1] / l]
    };
    let (a1, am, a2) = (exit(w1), exit(mid), exit(w2));
    let angle = |x: [f64; 2], y: [f64; 2]| cross(x, y).atan2(dot(x, y)).max(0.0);
    let area = 0.5 * (cross(p, a1) + rho2 * (angle(a1, am) + angle(am, a2)) + cross(a2, p));
    area.clamp(0.0, PI * rho2)
}
