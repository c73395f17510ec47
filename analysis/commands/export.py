"""``encircle export RUN_DIR --out PATH [--format mcap|sqlite3]``: a run as a ROS 2 bag."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export", help="write a run as a ROS 2 bag (scans, odometry, "
                                      "commands, estimates, /tf)")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a folder with run.npz and run.json")
    p.add_argument("--out", required=True, metavar="PATH",
                   help="the bag folder to write (metadata.yaml and the storage file)")
    p.add_argument("--format", default="mcap", choices=("mcap", "sqlite3"),
                   help="storage plugin (default mcap, which Foxglove opens)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from analysis.ros.bagfile import storage_file
    from analysis.ros.export import export_run

    done = export_run(args.run_dir, args.out, args.format)
    print(f"wrote {done.path} ({sum(done.messages.values())} messages on "
          f"{len(done.messages)} topics; storage {storage_file(done.path)})")
    return 0
