"""Numbers the documentation quotes, measured when the documentation is built.

``.. gyricstab-measure:: NAME`` inserts the table returned by the function NAME of this
module, so the validation and accuracy pages cannot drift from the code.  Each function is
the same check a test makes (tests/...), printing the number reached rather than asserting a
bound on it.
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np
from docutils import nodes
from sphinx.util.docutils import SphinxDirective

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))


def _rows(rows, header) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = "  ".join("-" * w for w in widths)
    def fmt(r) -> str:
        return "  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True))

    return "\n".join([fmt(header), line, *map(fmt, rows)])


def eq54_vs_complex_step() -> str:
    """tests/test_linearize.py: each Eq. 54 matrix against complex step, asymmetric system."""
    import test_linearize as t
    from systems import asymmetric_system

    import gyricstab as gs

    system = asymmetric_system()
    lin = gs.linearize(system)
    eom = gs.EquationsOfMotion(system)
    q0 = np.concatenate([np.zeros(3), lin.equilibrium.p1, lin.equilibrium.p2])
    rows = []
    for name, part, which in [("mass M0", "inertial", 2), ("gyric G", "inertial", 1),
                              ("centrifugal C", "inertial", 0), ("gravity g", "gravity", 0),
                              ("elastic K", "tether", 0), ("damping D", "tether", 1)]:
        attr = name.split()[0]
        num = t.cs_jacobian(t.residual_part(eom, part), q0, which)
        rows.append((name, f"{t.rel_err(getattr(lin, attr), num):.1e}", "1e-12"))
    return _rows(rows, ("matrix", "max |closed form - complex step| / max |.|", "test bound"))


def limits() -> str:
    """tests/test_linearize.py: rigid-body and dumbbell limits."""
    import test_linearize as t
    from systems import dumbbell

    import gyricstab as gs

    rows = []
    for k in (1e4, 1e5, 1e6, 1e7):
        lin = gs.linearize(gs.plate_antenna(length=120.0, width=80.0, stiffness=k, damping=0.0))
        exp = t._gravity_gradient_frequencies(lin.system_inertia, 1.0)
        got = t._lowest_frequencies(lin)
        rows.append((f"rigid limit, k = {k:.0e} N/m",
                     f"{np.max(np.abs(got - exp) / exp):.2e}",
                     "max rel. error of the 3 attitude frequencies vs the rigid body"))
    for k in (1e3, 1e5, 1e6):
        lam = gs.linearize(dumbbell(stiffness=k)).eigenvalues()
        w = lam.imag[lam.imag > 1e-6]
        rows.append((f"dumbbell, k = {k:.0e} N/m",
                     f"{np.min(np.abs(w - 2.0)):.1e} / {np.min(np.abs(w - np.sqrt(3))):.1e}",
                     "|w - 2 w_c| out of plane / |w - sqrt(3) w_c| in plane"))
    return _rows(rows, ("case", "error", "what"))


def conditioning() -> str:
    """Accuracy limits measured on the shipped systems."""
    import gyricstab as gs

    rows = []
    eps = np.finfo(float).eps
    for stem in ("reference-antenna", "plate-120x80", "leo-plate-120x80"):
        s = gs.load_system(ROOT / "sweeps" / "systems" / f"{stem}.toml")
        lin = gs.linearize(s)
        eq = lin.equilibrium
        t0 = s.body_tethers[0]
        pm = eq.positions[t0.mass_index]
        span = float(np.linalg.norm(pm - np.array(t0.attach)))
        stretch = (span - t0.length) / t0.length
        A = lin.state_matrix()
        report = gs.assess(lin)
        att = [m for m in report.modes if m.label in ("roll", "pitch", "yaw")]
        worst = max(att, key=lambda m: m.resolution) if att else None
        rows.append((
            stem,
            f"{stretch:.1e}",
            f"{eps / stretch:.0e}",
            f"{np.linalg.cond(lin.mass):.1e}",
            f"{eps * np.linalg.norm(A):.1e}",
            f"{max(abs(m.growth_rate) for m in att):.1e}" if att else "-",
            worst.growth_source if worst else "-",
        ))
    return _rows(rows, ("system", "stretch (s-l)/l", "tension rel. error ~eps/stretch",
                        "cond(M0)", "eps ||A|| [rad/s]", "attitude |Re| [rad/s]", "source"))


def simulation() -> str:
    """tests/test_simulate.py: the nonlinear model against the linear one and its integral."""
    import gyricstab as gs
    from gyricstab.analysis.simulate import jacobi_integral

    rows = []
    s = gs.plate_antenna(length=120.0, width=80.0, damping=0.0)
    for rtol in (1e-7, 1e-9):
        r = gs.simulate(s, orbits=3, initial={"theta1": 1e-3, "p1_x_dot": 0.05}, rtol=rtol)
        Y0 = gs.EquationsOfMotion(s).equilibrium_state(gs.equilibrium(s))
        j_eq = jacobi_integral(s, Y0[None])[0]
        drift = np.max(np.abs(r.jacobi - r.jacobi[0])) / abs(r.jacobi[0] - j_eq)
        rows.append((f"Jacobi integral, undamped 120 x 80 plate, 3 orbits, rtol {rtol:g}",
                     f"{drift:.1e}", "max |J - J(0)| / (J(0) - J_equilibrium)"))
    for stem in ("plate-120x80", "light-masses", "reference-antenna"):
        rep = gs.confirm(gs.load_system(ROOT / "sweeps" / "systems" / f"{stem}.toml"))
        done = [r for r in rep.rows if r["resolved"]]
        f = [r["freq_rel_diff"] for r in done if not np.isnan(r["freq_rel_diff"])]
        g = [r["real_rel_diff"] for r in done if not np.isnan(r["real_rel_diff"])]
        d = [r["drift_rel_diff"] for r in done if not np.isnan(r["drift_rel_diff"])]
        parts = [f"freq {max(f):.1e}" if f else "", f"real part {max(g):.1e}" if g else "",
                 f"drift rate {max(d):.1e}" if d else ""]
        rows.append((f"confirm(): {stem} ({rep.linear_verdict})",
                     ", ".join(p for p in parts if p),
                     f"{len(done)} attitude modes, {'agree' if rep.agree else 'DISAGREE'}"))
    return _rows(rows, ("check", "reached (relative)", "what"))


def tilted() -> str:
    """tests/test_tilted.py: tilted equilibria of random asymmetric designs, both models."""
    import test_tilted as t

    rows = []
    H = 1e-30
    for seed in (0, 1, 6):
        c = t.random_case(seed)
        lin = c.lin
        T, R = lin.to_absolute()
        q0 = np.concatenate([c.theta, c.p.ravel()])

        def jac(which, along, c=c, q0=q0):
            out = np.zeros((9, 9))
            for j in range(9):
                args = [q0.astype(complex), np.zeros(9, complex), np.zeros(9, complex)]
                args[which] = args[which] + 1j * H * along[:, j]
                out[:, j] = c.eom.residual(0.0, *args).imag / H
            return out

        want = {2: lin.mass, 1: lin.gyric + lin.damping, 0: lin.stiffness}
        mat = max(np.abs(R.T @ jac(k, T) - W).max() / np.abs(W).max() for k, W in want.items())
        M_abs = jac(2, np.eye(9))
        m, x = c.independent
        P = m.centroid_split()
        internal = (P @ m.jacobian(x) @ np.linalg.inv(P))[6:, 6:]
        lam = lin.eigenvalues()
        e_eom = t.assert_eigenvalues_match(lam, c.A_eom)
        e_ind = t.assert_eigenvalues_match(lam, internal)
        deg = ", ".join(f"{v:.3f}" for v in c.eq.attitude_deg)
        rows.append((f"random-{seed}", f"({deg})", str(c.eq.iterations), f"{mat:.1e}",
                     f"{np.abs(M_abs - M_abs.T).max() / np.abs(M_abs).max():.3f}",
                     f"{e_eom:.1e}", f"{e_ind:.1e}"))
    return _rows(rows, ("design", "attitude [deg]", "Newton it.",
                        "Eq. 54 vs complex step", "asym. of absolute M",
                        "eig. vs EOM", "eig. vs independent"))


def stiff() -> str:
    """tests/test_tilted.py: stiff tethers in LEO against the 40-digit equilibrium."""
    import test_tilted as t

    from gyricstab.core.eq53 import solve_positions
    from gyricstab.core.tethers import tether_forces

    rows = []
    for name in t.STIFF:
        for scale in (0.0, 1.0):
            s, a, sol, _, _, T_m = t.stiff_case(name, scale)
            err = np.max(np.abs(sol.tensions - T_m) / T_m)
            p0, _, _, ok0 = solve_positions(a, t.guess_of(s, scale))
            _, T0 = tether_forces(a, p0, tension_only=False)
            plain = (f"{np.max(np.abs(T0 - T_m) / T_m):.1e}" if ok0 else "no convergence")
            if sol.method == "tilted" and not np.allclose(sol.attitude, 0.0, atol=1e-20):
                plain = "(tilted)"
            rows.append((name, "designed" if scale == 0.0 else "1 m off", str(sol.method),
                         str(int(sol.iterations)), f"{err:.1e}", plain))
    return _rows(rows, ("design", "guess", "method", "Newton it.", "tensions vs 40 digits",
                        "double solve alone"))


class Measure(SphinxDirective):
    required_arguments = 1

    def run(self):
        fn = globals()[self.arguments[0]]
        return [nodes.literal_block(text=fn())]


def setup(app):
    app.add_directive("gyricstab-measure", Measure)
    return {"parallel_read_safe": True, "version": "1"}
