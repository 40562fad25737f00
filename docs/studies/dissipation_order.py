#!/usr/bin/env python3
"""Why the visco-elastic Hertz damping cannot be made second order by a velocity predictor.

An independent integration (pure Python, no engine code) of the normal impact of two free spheres
of the paper's material (E = 1e7 Pa, nu = 0.35, rho = 850 kg/m^3, A_n = 3e-4 s, d = 8.55 mm),
with the law the engine uses, F = max(0, rho* sqrt(xi) (xi + 1.5 A_n dxi/dt)), in velocity Verlet
with the damping evaluated at

  half: the half-step velocity v(n+1/2)                    (the engine today), and
  pred: the predicted end-of-step velocity v(n+1/2) + (dt/2) a(n)  (a second-order predictor).

It prints, per impact speed, the restitution error at dt = t_c/50 (t_c the elastic Hertz contact
time at that speed) against a dt = t_c/40000 run, the observed orders, the same for a control law
whose damping onset is smooth (F ~ xi instead of sqrt(xi) at contact start), and the damping
stability limit of both schemes for a linear contact with the paper's damping (c = 1.5 A_n k).

Findings (run it: `python3 docs/studies/dissipation_order.py`, about a minute):
- pred cuts the error about 3x but its observed order is only 1.3-1.45 (tending to 1.5): the
  damping term grows like sqrt(t - t0) from the contact's start, a singularity no fixed-step
  scheme integrates to second order; the smooth-onset control law reaches order 2 with pred.
- pred halves the damping's stability limit (c dt < ~1 instead of < ~2), so stiff modes of a
  bed (rod tips, many contacts) that are damped today would be amplified.
"""
import math

E, NU, DENSITY, A_N, D = 1e7, 0.35, 850.0, 3e-4, 8.55e-3
R = D / 2
E_STAR = E / (2 * (1 - NU * NU))
R_STAR = R / 2
MASS = DENSITY * 4 / 3 * math.pi * R**3
M_STAR = MASS / 2
RHO = 4 / 3 * E_STAR * math.sqrt(R_STAR)


def hertz(xi, rate):
    return max(0.0, RHO * math.sqrt(xi) * (xi + 1.5 * A_N * rate)) if xi > 0 else 0.0


def smooth_onset(xi, rate):
    # The same size of force near xi = 1e-5 m, but growing like xi from the contact's start.
    return max(0.0, RHO * xi * (xi + 1.5 * A_N * rate) / math.sqrt(1e-5)) if xi > 0 else 0.0


def contact_time(speed):
    return 2.868 * (M_STAR**2 / (R_STAR * E_STAR**2 * speed)) ** 0.2


def restitution(speed, dt, scheme, force):
    """Velocity Verlet on the overlap xi (approach rate u > 0); returns -u_out / u_in."""
    xi, u, a, touched = -1e-9, speed, 0.0, False
    while True:
        u_half = u + 0.5 * dt * a
        xi += dt * u_half
        u_damp = u_half if scheme == "half" else u_half + 0.5 * dt * a
        touched |= xi > 0
        a = -force(xi, u_damp) / M_STAR
        u = u_half + 0.5 * dt * a
        if touched and xi < 0 and u < 0:
            return -u / speed


def orders(errors):
    return " ".join(f"{math.log2(abs(errors[k] / errors[k + 1])):.2f}" for k in range(len(errors) - 1))


def damping_stability_limit(scheme):
    """Largest c dt (c = 1.5 A_n k / m) at which a linear contact with the paper's damping stays
    bounded (omega dt scanned; c dt = 1.5 A_n omega^2 dt at dt = 1e-5 s)."""
    dt = 1e-5
    lam = 0.5 if scheme == "half" else 1.0
    best = 0.0
    for k in range(1, 400):
        w = k * 0.001 / dt
        c = 1.5 * A_N * w * w
        x, v, a = 1.0, 0.0, 0.0
        grew = False
        for _ in range(4000):
            x_new = x + dt * v + 0.5 * dt * dt * a
            v_damp = v + lam * dt * a
            a_new = -w * w * x_new - c * v_damp
            v = v + 0.5 * dt * (a + a_new)
            x, a = x_new, a_new
            if abs(x) > 1e6:
                grew = True
                break
        if grew:
            return best
        best = c * dt
    return best


def main():
    print("restitution error at dt = t_c/50 (against t_c/40000), paper material, two free spheres")
    print(f"{'v (m/s)':>8} {'e':>9} {'half':>9} {'pred':>9}")
    for v in (0.01, 0.038, 0.5, 2.0):
        t = contact_time(v)
        ref = restitution(v, t / 40000, "pred", hertz)
        errs = [restitution(v, t / 50, s, hertz) / ref - 1 for s in ("half", "pred")]
        print(f"{v:8.3f} {ref:9.6f} {errs[0]:+9.2%} {errs[1]:+9.2%}")
    print("\nobserved orders at 0.5 m/s, dt = t_c/50 .. t_c/800")
    t = contact_time(0.5)
    for name, law in (("hertz (sqrt onset)", hertz), ("control (smooth onset)", smooth_onset)):
        ref = restitution(0.5, t / 40000, "pred", law)
        for s in ("half", "pred"):
            errs = [restitution(0.5, t / k, s, law) / ref - 1 for k in (50, 100, 200, 400, 800)]
            print(f"  {name:24} {s}: errors {' '.join(f'{e:+.2e}' for e in errs)}  orders {orders(errs)}")
    print("\ndamping stability limit, largest c dt that stays bounded:")
    for s in ("half", "pred"):
        print(f"  {s}: {damping_stability_limit(s):.2f}")


if __name__ == "__main__":
    main()
