"""``encircle certify --version 1|2|3 --n N --gains K_phi=..,Omega=..,s=..,K_Omega=..
--method full|reduced|all-n --out FILE.npz`` (DESIGN.md section 5).

Writes ``A`` (Appendix error dynamics; ``(e_Omega, e_phi)`` stacked for Version 3), ``P``,
``alpha`` with ``P > 0`` and ``A'P + PA + 2 alpha P <= 0`` on ``1'e = 0``, the subspace
``basis``, the exact spectral rate ``exact``, ``ratio = alpha/exact``, ``seconds`` and the
independent-check residuals ``check_*``. Above a state dimension of 2048 the dense
matrices are not written (``dense = False``); ``A_blocks``/``P_blocks`` (frequencies
``k = 1 .. n//2`` in the real Fourier basis, see ``proofs.lyapunov.ring``) always are for
the reduced and all-n methods.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from analysis.io import write_atomic
from encircle_core.errors import ConfigError

GAIN_KEYS = ("K_phi", "Omega", "s", "K_Omega")
FULL_LIMIT = 60  # the naive SDP stalls beyond this n (about 40 s at n = 40, see the bench)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("certify", help="Lyapunov certificate (SDP) for the planner")
    p.add_argument("--version", required=True, help="planner version 1, 2 or 3")
    p.add_argument("--n", required=True, help="number of robots (>= 1)")
    p.add_argument("--gains", default="", help="K_phi=..,Omega=..,s=..,K_Omega=..")
    p.add_argument("--method", default="reduced", help="full | reduced | all-n")
    p.add_argument("--out", required=True, metavar="FILE.npz")
    p.set_defaults(func=run)


def parse_gains(text: str):
    """``K_phi=1,s=10`` -> :class:`proofs.lyapunov.ring.Gains` (defaults elsewhere)."""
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
        vals[key] = val
    return Gains(**vals)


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
    gains = parse_gains(args.gains)
    cert = certify(version, n, gains, args.method)
    out: dict[str, np.ndarray] = {
        "alpha": np.float64(cert.alpha), "exact": np.float64(cert.exact),
        "ratio": np.float64(cert.ratio), "seconds": np.float64(cert.seconds),
        "version": np.int64(version), "n": np.int64(n), "method": np.str_(args.method),
        "gains": np.str_(json.dumps(gains.as_dict())),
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
    print(f"version {version}  n {n}  method {args.method}: alpha = {cert.alpha:.6g}  "
          f"exact = {cert.exact:.6g}  ratio = {cert.ratio:.4f}  time = {cert.seconds:.2f} s  "
          f"check {'passed' if ok else 'FAILED'}")
    print(f"wrote {args.out}")
    return 0 if ok else 1
