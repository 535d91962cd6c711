"""Regenerate the golden values: ``python tests/data/make_golden.py`` (from the repository root).

Writes tests/data/golden.json: for each shipped system, the eigenvalues of its Eq. 54 state
matrix and its equilibrium.  Regenerate only after a change that is *meant* to change them,
and say why in the commit.
"""

import json
import pathlib

import gyricstab as gs

HERE = pathlib.Path(__file__).parent
SYSTEMS = ["reference-antenna", "plate-120x80", "leo-antenna", "light-masses",
           "with-mass-tether"]


def main() -> None:
    out = {"command": "python tests/data/make_golden.py", "systems": {}}
    for stem in SYSTEMS:
        system = gs.load_system(HERE.parents[1] / "sweeps" / "systems" / f"{stem}.toml")
        lin = gs.linearize(system)
        lam = lin.eigenvalues()
        out["systems"][stem] = {
            "eigenvalues": [[float(z.real), float(z.imag)] for z in lam],
            "p1": lin.equilibrium.p1.tolist(),
            "p2": lin.equilibrium.p2.tolist(),
            "tensions": lin.equilibrium.tensions.tolist(),
        }
    (HERE / "golden.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
