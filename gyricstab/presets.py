"""Regenerate the shipped system files: ``python -m gyricstab.presets sweeps/systems``.

The presets themselves live in :mod:`gyricstab.model.presets`; this module is only the
command the shipped files quote, kept out of ``import gyricstab`` so that running it does not
import it twice.
"""

from __future__ import annotations

import sys

from .model.presets import write_reference_systems


def main(argv: list[str] | None = None) -> int:
    """Write the shipped systems into the directory given (default ``sweeps/systems``)."""
    args = sys.argv[1:] if argv is None else argv
    for path in write_reference_systems(args[0] if args else "sweeps/systems"):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
