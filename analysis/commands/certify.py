"""``encircle certify --version 1|2|3 --n N --gains K_phi=..,Omega=..,s=..,K_Omega=..
--method full|reduced|all-n --out FILE.npz`` (docs/architecture.md, "Contracts").

Writes ``A`` (Appendix error dynamics; ``(e_Omega, e_phi)`` stacked for Version 3), ``P``,
``alpha`` with ``P > 0`` and ``A'P + PA + 2 alpha P <= 0`` on ``1'e = 0``, the subspace
``basis``, the exact spectral rate ``exact``, ``ratio = alpha/exact``, ``seconds`` and the
independent-check residuals ``check_*``. Above a state dimension of 2048 the dense
matrices are not written (``dense = False``); ``A_blocks``/``P_blocks`` (frequencies
``k = 1 .. n//2`` in the real Fourier basis, see ``proofs.lyapunov.ring``) always are for
the reduced and all-n methods.

Only the gains that enter a version are accepted and recorded (Version 1: K_phi, Omega;
Version 2: K_phi, s; Version 3: K_phi, K_Omega); ``--gains`` is required unless
``--default-gains`` asks for the defaults, which are then printed. The output says what
``alpha`` is: a decay rate in 1/s of the error on the invariant subspace, with its time
constant ``1/alpha``.
"""

from __future__ import annotations

import argparse
import json
import math

from analysis.io import write_atomic
from encircle_core.errors import ConfigError

GAIN_KEYS = ("K_phi", "Omega", "s", "K_Omega")
VERSION_GAINS = {1: ("K_phi", "Omega"), 2: ("K_phi", "s"), 3: ("K_phi", "K_Omega")}
UNITS = {"K_phi": "1/s", "Omega": "rad/s", "s": "s", "K_Omega": "1/s^2"}
FULL_LIMIT = 60  # the naive SDP stalls beyond this n (about 40 s at n = 40, see the bench)
METHOD_HELP = {
    "full": "one SDP on the whole error space (n <= 60; exact rational re-check for small n)",
    "reduced": "symmetry-reduced: one small LMI per Fourier mode k = 1..n/2 (any n)",
    "all-n": "one polynomial Lyapunov family in the mode parameter, valid for every n, "
             "instantiated at n",
}
_EPILOG = ("Gains per version: " + "; ".join(f"Version {v}: {', '.join(k)}"
                                             for v, k in VERSION_GAINS.items())
           + " (others are refused and never recorded). alpha is a decay rate in 1/s of the "
             "Appendix error: |e(t)| <= c exp(-alpha t) |e(0)| on 1'e = 0; 1/alpha is its "
             "time constant.")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("certify", help="Lyapunov certificate (SDP) for the planner",
                       description="Lyapunov certificate P > 0 and decay rate alpha (1/s) "
                                   "for the Appendix error dynamics of one planner version.",
                       epilog=_EPILOG)
    p.add_argument("--version", required=True, help="planner version 1, 2 or 3")
    p.add_argument("--n", required=True, help="number of robots (>= 1)")
    p.add_argument("--gains", default=None,
                   help="the version's gains, e.g. K_phi=1,K_Omega=0.25 for Version 3 "
                        "(Version 1: K_phi, Omega; 2: K_phi, s; 3: K_phi, K_Omega)")
    p.add_argument("--default-gains", action="store_true",
                   help="use the default gains of the version (printed) instead of --gains")
    p.add_argument("--method", default="reduced",
                   help="full | reduced | all-n (default reduced): " +
                        "; ".join(f"{k}: {v}" for k, v in METHOD_HELP.items()))
    p.add_argument("--out", required=True, metavar="FILE.npz")
    p.set_defaults(func=run)


def parse_gains(text: str, version: int | None = None):
    """``K_phi=1,s=10`` -> :class:`proofs.lyapunov.ring.Gains` (defaults elsewhere).

    With ``version``, a gain that does not enter that version is a ``ConfigError``.
    """
    from proofs.lyapunov.ring import Gains

    vals: dict[str, float] = {}
    for item in filter(None, (t.strip() for t in text.split(","))):
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep:
            raise ConfigError(f"gain {item!r} is not KEY=VALUE")
        if key not in GAIN_KEYS:
            raise ConfigError(f"unknown gain {key!r} (known: {', '.join(GAIN_KEYS)})")
        try:
            val = float(raw)
        except ValueError:
            raise ConfigError(f"gain {key}={raw!r} is not a number") from None
        if not math.isfinite(val) or val <= 0:
            raise ConfigError(f"gain {key}={raw} must be positive and finite")
        if version is not None and key not in VERSION_GAINS[version]:
            raise ConfigError(f"gain {key} does not apply to Version {version} (its gains: "
                              f"{', '.join(VERSION_GAINS[version])})")
        vals[key] = val
    return Gains(**vals)


def applicable(gains, version: int) -> dict[str, float]:
    """The gains that enter ``version``'s error dynamics (the only ones recorded)."""
    return {k: v for k, v in gains.as_dict().items() if k in VERSION_GAINS[version]}


def describe(version: int, n: int, method: str, gains: dict[str, float], given: set[str],
             alpha: float, exact: float, ratio: float, seconds: float, ok: bool) -> str:
    """The certify report: what alpha is, with its time constant, and the gains used."""
    g = ", ".join(f"{k} = {v:g} {UNITS[k]}" + ("" if k in given else " (default)")
                  for k, v in gains.items())
    tau = f"{1 / alpha:.4g} s" if alpha > 0 and math.isfinite(alpha) else "n/a"
    tau_x = f"{1 / exact:.4g} s" if exact > 0 and math.isfinite(exact) else "n/a"
    lines = [f"version {version}  n {n}  method {method} ({METHOD_HELP[method]})",
             f"gains: {g}",
             f"alpha = {alpha:.6g} 1/s: certified decay rate of the error e on 1'e = 0, "
             f"|e(t)| <= c exp(-alpha t) |e(0)|; time constant 1/alpha = {tau}",
             f"exact spectral rate = {exact:.6g} 1/s (time constant {tau_x}); "
             f"ratio alpha/exact = {ratio:.4f}; {seconds:.2f} s",
             f"independent check {'passed' if ok else 'FAILED'} (P > 0 and A'P + PA + "
             f"2 alpha P <= 0 re-checked without the solver)"]
    return "\n".join(lines)


def _int(name: str, raw: str, choices: tuple[int, ...] | None = None) -> int:
    try:
        val = int(raw)
    except ValueError:
        raise ConfigError(f"--{name} {raw!r} is not an integer") from None
    if choices is not None and val not in choices:
        raise ConfigError(f"--{name} must be one of {choices}, not {val}")
    return val


def run(args: argparse.Namespace) -> int:
    from proofs.lyapunov import METHODS, certify, check

    version = _int("version", str(args.version), (1, 2, 3))
    n = _int("n", str(args.n))
    if n < 1:
        raise ConfigError(f"--n must be >= 1, not {n}")
    if args.method not in METHODS:
        raise ConfigError(f"--method must be one of {', '.join(METHODS)}, not "
                          f"{args.method!r}")
    if args.method == "full" and n > FULL_LIMIT:
        raise ConfigError(f"--method full is limited to n <= {FULL_LIMIT} (it stalls); "
                          f"use --method reduced")
    if args.gains is None and not args.default_gains:
        raise ConfigError(f"--gains is required (Version {version}: "
                          f"{', '.join(VERSION_GAINS[version])}); pass --default-gains to use "
                          f"and print the defaults")
    if args.gains is not None and args.default_gains:
        raise ConfigError("give either --gains or --default-gains, not both")
    gains = parse_gains(args.gains or "", version)
    given = {t.partition("=")[0].strip() for t in (args.gains or "").split(",") if t.strip()}
    used = applicable(gains, version)
    cert = certify(version, n, gains, args.method)
    import numpy as np

    out: dict[str, np.ndarray] = {
        "alpha": np.float64(cert.alpha), "exact": np.float64(cert.exact),
        "ratio": np.float64(cert.ratio), "seconds": np.float64(cert.seconds),
        "version": np.int64(version), "n": np.int64(n), "method": np.str_(args.method),
        "gains": np.str_(json.dumps(used)),
        "dense": np.bool_(cert.P is not None),
    }
    res: dict[str, float | bool] = {}
    if cert.P is not None:
        out.update(A=cert.A, P=cert.P, basis=cert.basis)
        res.update(check.check_dense(cert.A, cert.P, cert.alpha, version, n))
        if cert.A.shape[0] <= 24:  # small n: also exactly, in rationals
            ex = check.check_exact(cert.A, cert.P, cert.alpha, version, n)
            res.update({"exact_ok": ex["ok"], "exact_lmi_min_pivot": ex["lmi_min_pivot"]})
    if cert.P_blocks is not None:
        out.update(A_blocks=cert.A_blocks, P_blocks=cert.P_blocks)
        blk = check.check_blocks(cert.A_blocks, cert.P_blocks, cert.alpha, version, n, gains)
        res.update({f"blocks_{k}": v for k, v in blk.items()})
    for key, val in res.items():
        out[f"check_{key}"] = np.float64(val)
    write_atomic(args.out, lambda fh: np.savez_compressed(fh, **out))
    ok = all(bool(v) for k, v in res.items() if k.endswith("ok"))
    print(describe(version, n, args.method, used, given, cert.alpha, cert.exact, cert.ratio,
                   cert.seconds, ok))
    print(f"wrote {args.out}")
    return 0 if ok else 1
