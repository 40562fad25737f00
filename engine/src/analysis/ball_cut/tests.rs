use super::*;
use crate::analysis::piece::tests::Rng;

const BALL: f64 = 4.0 * PI / 3.0;

fn cut(normal: [f64; 3], offset: f64) -> HalfSpace {
    let n = norm(normal);
    HalfSpace {
        normal: normal.map(|x| x / n),
        offset,
    }
}

fn close(got: Option<f64>, want: f64) {
    let got = got.expect("a closed form");
    assert!((got - want).abs() < 1e-14 * BALL, "{got} vs {want}");
}

#[test]
fn analytic_cuts() {
    let (x, y, z) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    let minus = |v: [f64; 3]| v.map(|c: f64| -c);
    close(cut_ball_volume(1.0, &[]), BALL);
    // A cap of height h: π h² (3 − h) / 3, also on a ball of radius 2 (× 8).
    let cap = |d: f64| PI * (1.0 - d) * (1.0 - d) * (2.0 + d) / 3.0;
    for d in [-0.7, -0.2, 0.0, 0.3, 0.9] {
        close(cut_ball_volume(1.0, &[cut([1.0, 2.0, -0.5], d)]), cap(d));
        close(cut_ball_volume(2.0, &[cut(y, 2.0 * d)]), 8.0 * cap(d));
    }
    // Half, quarter and eighth of the ball.
    close(cut_ball_volume(1.0, &[cut(x, 0.0)]), BALL / 2.0);
    close(
        cut_ball_volume(1.0, &[cut(x, 0.0), cut(y, 0.0)]),
        BALL / 4.0,
    );
    close(
        cut_ball_volume(1.0, &[cut(x, 0.0), cut(y, 0.0), cut(z, 0.0)]),
        BALL / 8.0,
    );
    // A wedge through the centre whose normals are π − α apart opens by α: α / 2π of the ball.
    let alpha: f64 = 1.1;
    close(
        cut_ball_volume(
            1.0,
            &[cut(y, 0.0), cut([0.0, -alpha.cos(), alpha.sin()], 0.0)],
        ),
        BALL * alpha / (2.0 * PI),
    );
    // Slab |x| ≤ 1/2: π (1 − 1/12); disjoint caps left by three planes; nothing left.
    close(
        cut_ball_volume(1.0, &[cut(x, -0.5), cut(minus(x), -0.5)]),
        PI * (1.0 - 1.0 / 12.0),
    );
    close(
        cut_ball_volume(1.0, &[cut(x, -0.75), cut(y, -0.75), cut(z, -0.75)]),
        BALL - 3.0 * cap(0.75),
    );
    close(
        cut_ball_volume(1.0, &[cut(x, 0.5), cut(minus(x), -0.3)]),
        0.0,
    );
    close(cut_ball_volume(1.0, &[cut(x, 1.5)]), 0.0);
    close(cut_ball_volume(1.0, &[cut(x, -1.5), cut(z, -2.0)]), BALL);
    // Beyond three planes, or exactly degenerate: the caller integrates.
    let four = [cut(x, 0.0), cut(y, 0.0), cut(z, 0.0), cut(minus(x), -0.5)];
    assert_eq!(cut_ball_volume(1.0, &four), None);
    let s = 0.5f64.sqrt();
    // The line of two planes tangent to the sphere.
    assert_eq!(cut_ball_volume(1.0, &[cut(x, s), cut(y, s)]), None);
}

/// Monte Carlo volume of the unit ball inside `cuts` with `n` points, and its standard error.
fn monte_carlo(rng: &mut Rng, cuts: &[HalfSpace], n: usize) -> (f64, f64) {
    let mut hits = 0usize;
    for _ in 0..n {
        let p = [
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        ];
        if dot(p, p) <= 1.0 && cuts.iter().all(|c| dot(c.normal, p) >= c.offset) {
            hits += 1;
        }
    }
    // The error of a count of k hits is taken as √(k + 1): a tiny volume may get no hit.
    let n = n as f64;
    (8.0 * hits as f64 / n, 8.0 * (hits as f64 + 1.0).sqrt() / n)
}

#[test]
fn random_cuts_match_monte_carlo() {
    // Any branch or Euler-characteristic error is of order one; Monte Carlo at 2e5 points
    // resolves 1e-2 of the ball.
    let mut rng = Rng(7);
    let mut closed = 0;
    for case in 0..300 {
        let planes = 1 + case % 3;
        let cuts: Vec<HalfSpace> = (0..planes)
            .map(|_| cut(rng.axis(), rng.range(-0.9, 0.7)))
            .collect();
        let Some(v) = cut_ball_volume(1.0, &cuts) else {
            continue;
        };
        closed += 1;
        let (mc, se) = monte_carlo(&mut rng, &cuts, 200_000);
        assert!(
            (v - mc).abs() < 5.0 * se,
            "case {case}: {cuts:?}: closed form {v}, Monte Carlo {mc} ± {se}"
        );
    }
    assert!(closed > 290, "{closed} of 300 in closed form");
}

#[test]
fn faces_cut_by_two_lines_match_the_disc_areas_and_arcs() {
    // Area against the disc-area routine of the quadrature (`two_line_area`), arc against the
    // fraction of 2e5 points on the circle kept by both lines.
    let mut rng = Rng(11);
    let mut crossing = 0;
    for case in 0..2000 {
        let rho2 = rng.range(0.05, 1.0);
        let rho = rho2.sqrt();
        let gap = rng.range(-PI, PI);
        let n2 = [gap.cos(), gap.sin()];
        let (d1, d2) = (rng.range(-1.2, 1.2) * rho, rng.range(-1.2, 1.2) * rho);
        let (angle, area) =
            two_line_face(rho2, Chord::new(rho2, d1), Chord::new(rho2, d2), n2, gap);
        let want = crate::analysis::piece::quadrature::two_line_area(rho2, d1, n2, d2);
        assert!(
            (area - want).abs() < 1e-14 * PI,
            "case {case}: area {area} vs {want}"
        );
        let p = [d1, (d2 - n2[0] * d1) / n2[1]];
        crossing += usize::from(p[0] * p[0] + p[1] * p[1] < rho2);
        let points = 200_000;
        let kept = (0..points)
            .filter(|&k| {
                let phi = 2.0 * PI * (k as f64 + 0.5) / points as f64;
                let u = [rho * phi.cos(), rho * phi.sin()];
                u[0] > d1 && u[0] * n2[0] + u[1] * n2[1] > d2
            })
            .count();
        let sampled = 2.0 * PI * kept as f64 / points as f64;
        assert!(
            (angle - sampled).abs() < 4.0 * PI / points as f64,
            "case {case}: arc {angle} vs {sampled}"
        );
    }
    assert!(crossing > 300, "{crossing} of 2000 cross inside the disc");
}

/// The preparation of a cap against the grid planes y and z, as [`crate::analysis::piece`]
/// makes it.
fn grid_cut(normal: [f64; 3]) -> CutBall {
    CutBall::new(&[normal, [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
}

#[test]
fn grid_lines_give_the_node_values_bit_for_bit() {
    // Every node of a cap from its grid lines against the plain closed form with the three
    // offsets: the same bits (or both `None`), with either grid plane missing too.
    let mut rng = Rng(31);
    let (mut served, mut compared, mut closed) = (0, 0, 0);
    for _ in 0..3000 {
        let normal = rng.axis();
        let cut = grid_cut(normal);
        if !cut.serves_grid_lines() {
            continue;
        }
        served += 1;
        let radius = rng.range(0.5, 2.0);
        let own = rng.range(-0.95, 0.95) * radius;
        let (a, b) = (rng.range(-1.1, 1.1) * radius, rng.range(-1.1, 1.1) * radius);
        let y = cut.grid_line(radius, own, 1, a);
        let z = cut.grid_line(radius, own, 2, b);
        let miss = -2.0 * radius;
        for (yl, zl, offsets) in [
            (Some(&y), Some(&z), [own, a, b]),
            (Some(&y), None, [own, a, miss]),
            (None, Some(&z), [own, miss, b]),
        ] {
            let got = cut.grid_node_volume(radius, own, yl, zl);
            let want = cut.volume(radius, &offsets);
            assert_eq!(
                got.map(f64::to_bits),
                want.map(f64::to_bits),
                "normal {normal:?}, radius {radius}, offsets {offsets:?}: {got:?} vs {want:?}"
            );
            compared += 1;
            closed += usize::from(want.is_some());
        }
    }
    assert!(served > 2000, "{served} of 3000 normals served");
    assert!(
        closed > compared * 99 / 100,
        "{closed} of {compared} in closed form"
    );
    // A normal along a grid axis makes parallel planes: the plain closed form serves it.
    assert!(!grid_cut([0.0, 1.0, 0.0]).serves_grid_lines());
    assert!(!grid_cut([0.0, 0.0, -1.0]).serves_grid_lines());
}

#[test]
fn a_reversed_first_plane_matches_a_fresh_preparation() {
    let mut rng = Rng(37);
    let mut compared = 0;
    for _ in 0..2000 {
        let normal = rng.axis();
        let reversed = grid_cut(normal).with_first_reversed();
        let fresh = grid_cut(normal.map(|x| -x));
        assert_eq!(reversed.serves_grid_lines(), fresh.serves_grid_lines());
        for _ in 0..4 {
            let offsets = [
                rng.range(-0.95, 0.95),
                rng.range(-1.1, 1.1),
                rng.range(-1.1, 1.1),
            ];
            if let (Some(got), Some(want)) =
                (reversed.volume(1.0, &offsets), fresh.volume(1.0, &offsets))
            {
                assert!(
                    (got - want).abs() < 1e-14 * BALL,
                    "normal {normal:?}, offsets {offsets:?}: {got} vs {want}"
                );
                compared += 1;
            }
        }
    }
    assert!(compared > 7800, "{compared} of 8000 compared");
}
