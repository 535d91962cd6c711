"""The benchmark's structure: what it measures and what it prints (never a time)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from gyricstab.bench import (
    BEGIN,
    END,
    SweepCase,
    bench_sweep_case,
    format_table,
    sweep_cases,
    write_markdown,
)
from gyricstab.model.presets import reference_systems

ROOT = Path(__file__).resolve().parents[1]


def test_sweep_cases_cover_every_shipped_system_and_sweep_file():
    cases = sweep_cases(n=2)
    systems = {c.system for c in cases}
    assert set(reference_systems()) <= systems
    # two typical sweeps per shipped system, each n x n
    for name in reference_systems():
        assert sum(c.system == name for c in cases) >= 2
    files = {c.sweep.split(":")[0] for c in cases if ".toml" in c.sweep}
    assert files == {p.name for p in (ROOT / "sweeps").glob("*.toml")}
    kinds = {c.sweep for c in cases}
    assert {"altitude x EA", "altitude x damping", "rate x damping", "rate x stiffness",
            "stiffness x length", "heavy damping to critical x rate"} <= kinds


@pytest.mark.slow
@pytest.mark.parametrize("name", list(reference_systems()))
def test_every_shipped_system_is_decided_on_the_batched_path(name):
    """A 3 x 3 typical sweep of each shipped system: every point with an equilibrium is
    decided by the batched classifier (none through assess one by one), and the timed state
    matrices are exactly those points."""
    case = next(c for c in sweep_cases(n=3, specs=False) if c.system == name)
    row = bench_sweep_case(case, runs=1)
    assert row["points"] == 9
    assert row["with_equilibrium"] + row["no_equilibrium"] == 9
    assert row["with_equilibrium"] >= 6
    assert row["fallback"] == 0 and row["fallback_fraction"] == 0.0


def test_fallback_counts_points_without_equilibrium_apart():
    """A slack point (stiffness 100 N/m) has no batched equilibrium: it is counted as such,
    not as a point with an equilibrium that left the batch."""
    plate = reference_systems()["plate-120x80"][1]
    row = bench_sweep_case(SweepCase("plate", "k", plate, {"tethers.stiffness":
                                                           [2e4, 100.0, 3e4]}), runs=1)
    assert (row["with_equilibrium"], row["no_equilibrium"], row["fallback"]) == (2, 1, 0)


def _fake_results():
    sweeps = [{"system": name, "sweep": "rate x damping", "points": 4, "with_equilibrium": 4,
               "sweep_us": 10.0, "eigvals_us": 5.0, "ratio": 2.0, "classify_ratio": 1.5,
               "fallback": 1, "fallback_fraction": 0.25, "no_equilibrium": 0}
              for name in reference_systems()]
    return {"machine": {"cpu": "CPU X", "cores": 2, "python": "3", "numpy": "2", "scipy": "1",
                        "blas": "openblas", "blas_threads": "1", "load": 0.5,
                        "date": "2026-01-01 00:00 UTC"},
            "quick": False, "full": False, "grid": 2, "runs": 1, "sweeps": sweeps,
            "assess": [{"system": n, "ms": 1.0} for n in reference_systems()],
            "confirm": [{"system": n, "s": 0.5, "outcome": "confirmed", "modes": 3,
                         "nfev": 100} for n in reference_systems()],
            "simulate": {"orbits": 1.0, "analytic_s_per_orbit": 0.1, "fd_s_per_orbit": 10.0,
                         "nfev_analytic": 10, "nfev_fd": 1000, "ratio": 100.0},
            "floquet": None, "boundary": {"s": 0.05, "evaluations": 14, "assessments": 12,
                                          "crossings": 1},
            "workers": None}


def test_an_eccentric_sweep_is_timed_once_without_an_eigenvalue_ratio():
    """An eccentric sweep's points are Floquet analyses, with no Eq. 54 state matrix: one
    timed run, no ratio, none counted as without equilibrium."""
    plate = reference_systems()["plate-120x80"][1]
    row = bench_sweep_case(SweepCase("plate", "e", plate, {"orbit.eccentricity": [0.01]}),
                           runs=3)
    assert row["sweep"] == "e (Floquet, one run)"
    assert row["with_equilibrium"] == 0 and row["no_equilibrium"] == 0
    assert all(math.isnan(row[k]) for k in ("ratio", "classify_ratio", "eigvals_us"))
    assert row["sweep_us"] > 0


def test_markdown_table_has_a_row_per_shipped_system_with_its_fallback_fraction():
    text = format_table(_fake_results(), markdown=True)
    lines = text.splitlines()
    for name in reference_systems():
        sweep_rows = [ln for ln in lines if ln.startswith(f"| {name} | rate x damping |")]
        assert len(sweep_rows) == 1 and "| 25.00 % |" in sweep_rows[0]
        per_system = [ln for ln in lines if ln.startswith(f"| {name} | 1.00 | 0.50 |")]
        assert len(per_system) == 1 and "confirmed" in per_system[0]
    assert "CPU X, 2 cores" in text and "2026-01-01" in text
    assert "ratio 100" in text and "14 evaluations" in text


def test_write_markdown_replaces_only_between_the_markers(tmp_path):
    page = tmp_path / "performance.md"
    page.write_text(f"# P\n\nintro\n\n{BEGIN}\nold table\n{END}\n\n## Memory\n\nkept\n")
    write_markdown(page, "new table\n")
    text = page.read_text()
    assert "old table" not in text and text.count("new table") == 1
    assert text.startswith("# P\n\nintro\n\n") and text.endswith("## Memory\n\nkept\n")
    write_markdown(page, "newer\n")  # again: still one block
    assert page.read_text().count(BEGIN) == 1 and "newer" in page.read_text()
    fresh = tmp_path / "new.md"
    write_markdown(fresh, "t\n")
    assert fresh.read_text() == f"{BEGIN}\nt\n{END}\n"


@pytest.mark.slow
def test_worker_benchmark_measures_work_done_in_the_worker_processes():
    """The 2-worker run's chunks are evaluated by the workers (their CPU time is counted),
    and the 1-worker run in this process."""
    from gyricstab.bench import bench_workers

    out = bench_workers(points=64, runs=1, chunk_size=16)
    assert out["points"] == 64 and out["workers"] == 2
    assert out["cpu_children_s"] > 0.0 and out["cpu1_s"] > 0.0
