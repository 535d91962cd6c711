"""`tethers.<field>` names the body tethers only (issue 11 item 5), and says so once."""

import subprocess
import sys
import warnings

import numpy as np
import pytest

import gyricstab as gs
from gyricstab.errors import PathMeaningWarning
from gyricstab.model.presets import reference_systems

WITH_P1P2 = reference_systems()["with-mass-tether"][1]


def test_a_length_sweep_keeps_the_p1p2_tether_and_its_equilibrium():
    # Before 0.2.0 every point here was a slack-tether error: tethers.length also gave the
    # P1-P2 tether (574 m) a body tether's length (~297 m), so it pulled the masses together.
    base = WITH_P1P2.mass_tether.length
    with pytest.warns(PathMeaningWarning) as caught:
        df = gs.sweep(WITH_P1P2, {"tethers.stiffness": [1e4, 2e4, 4e4],
                                  "tethers.length": [296.0, 297.37, 299.0]},
                      progress=False)
    assert len(caught) == 2  # once per tethers.* axis, not once per point
    assert "tether_P1P2.length" in str(caught[1].message)
    assert (df["status"] == "ok").all(), df["message"].tolist()
    assert df["verdict"].notna().all()
    # the P1-P2 tether kept its length: the sweep's point equals the hand-built system
    point = WITH_P1P2.replace("tethers.length", 299.0).replace("tethers.stiffness", 4e4)
    assert point.mass_tether.length == base
    rep = gs.assess(gs.linearize(point))
    row = df[(df["tethers.length"] == 299.0) & (df["tethers.stiffness"] == 4e4)].iloc[0]
    assert row["verdict"] == rep.verdict
    assert np.isclose(row["max_real_per_wc"], rep.max_real, rtol=1e-6,  # w_c = 1
                      atol=1e-9 * np.abs(rep.eigenvalues).max())


def test_no_note_without_a_p1p2_tether():
    with warnings.catch_warnings():
        warnings.simplefilter("error", PathMeaningWarning)
        df = gs.sweep(gs.plate_antenna(), {"tethers.length": [290.0, 310.0]}, progress=False)
    assert (df["status"] == "ok").all()


def test_the_cli_says_it_in_one_line(tmp_path):
    spec = tmp_path / "s.toml"
    system = tmp_path / "sys.toml"
    WITH_P1P2.to_toml(system)
    spec.write_text('system = "sys.toml"\n[[axes]]\npath = "tethers.length"\n'
                    'values = [297.0, 298.0]\n[output]\ncsv = "out.csv"\n')
    run = subprocess.run([sys.executable, "-m", "gyricstab", "sweep", str(spec)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    lines = [ln for ln in run.stderr.splitlines() if "P1-P2" in ln]
    assert lines == ["gyricstab sweep: warning: tethers.length sets the 8 body tethers only, "
                     "not the P1-P2 tether (changed in 0.2.0: it used to set every tether); "
                     "to vary the P1-P2 tether too, add an axis tether_P1P2.length"]
    assert "Traceback" not in run.stderr and "warnings.warn" not in run.stderr
