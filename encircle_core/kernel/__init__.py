"""Compiled (numba, ``@njit(cache=True)``) kernels of the simulator, each held to its numpy
reference by the tests: the control period (:mod:`~encircle_core.kernel.period`, built from
:mod:`~encircle_core.kernel.control`), the ring from the radio
(:mod:`~encircle_core.kernel.ring`), and the on-board localizer's filter bank and
registration (:mod:`~encircle_core.kernel.localization`). The kernels import nothing from
the simulation package: the loop (:mod:`encircle_core.sim.simulate`) calls them. The first
call compiles them (about 35 s of CPU on a fresh clone, measured; cached in ``__pycache__``
afterwards; :mod:`~encircle_core.kernel.cache` drops that cache when the sources change);
:mod:`encircle_core.sim.warmup` compiles them ahead, and ``make`` runs it."""

from pathlib import Path

from encircle_core.kernel.cache import refresh_cache

refresh_cache(Path(__file__).parent)
