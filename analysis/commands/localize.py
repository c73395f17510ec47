"""``encircle localize BAG --out DIR``: the mutual localizer run offline on a bag's scans
and odometry."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("localize", help="run the detector and mutual localizer on the "
                                        "scans and odometry of a ROS 2 bag")
    p.add_argument("bag", metavar="BAG", help="a bag folder, or its .mcap / .db3 file")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="folder for estimates.npz and estimates.json")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from analysis.ros.localize import localize_bag

    npz, js, est = localize_bag(args.bag, args.out)
    have = np.isfinite(est.est_polar[..., 0])
    print(f"wrote {npz}")
    print(f"wrote {js}")
    for a, rid in enumerate(est.ids):
        first = est.t[have[:, a]]
        when = f"first estimate at {first[0]:.2f} s" if len(first) else "no estimate"
        print(f"  robot {rid}: {int(have[:, a].sum())} of {len(est.t)} steps, {when}")
    return 0
