"""``gains.json``: the file ``encircle design`` writes and ``encircle simulate --gains``
reads (docs/architecture.md, second-wave contracts)::

    {"gains": {"K_rho": .., "K_phi": .., "Kp": .., "Kd": ..}, "objective": ..,
     "predicted": {"settle_time": ..}, "solver": {..}}

Only ``gains`` is needed to apply a file; its names are the scenario's gain names
(:data:`encircle_core.sim.scenario.GAIN_NAMES`), each a finite positive number
(``Omega`` may be negative: the direction of the encirclement).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from encircle_core.errors import ConfigError
from encircle_core.io import write_json_atomic
from encircle_core.sim.scenario import GAIN_NAMES

__all__ = ["load_gains", "save_gains"]


def load_gains(path: str | Path) -> dict[str, float]:
    """The ``gains`` mapping of a gains file, validated.

    Raises
    ------
    ConfigError
        A missing or unreadable file, bad JSON, no ``gains`` mapping, an unknown gain name
        or a value that is not a finite number (positive, except ``Omega``: nonzero).
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"gains file {str(p)!r} does not exist")
    try:
        data = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"gains file {str(p)!r} cannot be read: {exc}") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"gains file {str(p)!r} is not valid JSON (line {exc.lineno}, "
                          f"column {exc.colno}: {exc.msg})") from None
    gains = data.get("gains") if isinstance(data, dict) else None
    if not isinstance(gains, dict) or not gains:
        raise ConfigError(f"gains file {str(p)!r} has no non-empty \"gains\" mapping")
    out: dict[str, float] = {}
    for name, value in gains.items():
        if name not in GAIN_NAMES:
            raise ConfigError(f"gains file {str(p)!r}: unknown gain {name!r} (gains are "
                              f"{', '.join(GAIN_NAMES)})")
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        ok = ok and math.isfinite(value) and (value != 0 if name == "Omega" else value > 0)
        if not ok:
            want = "a finite nonzero number" if name == "Omega" else "a positive finite number"
            raise ConfigError(f"gains file {str(p)!r}: {name} must be {want}, not {value!r}")
        out[name] = float(value)
    return out


def save_gains(path: str | Path, content: dict[str, Any]) -> Path:
    """Write a gains file atomically (``content`` as :meth:`DesignResult.to_json` gives)."""
    return write_json_atomic(path, content)
