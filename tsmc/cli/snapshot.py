"""``tsmc snapshot``: the animated 3D replay (HTML) of a result saved by ``tsmc run``."""

from __future__ import annotations

import argparse
import zipfile

from ..robots.robot import load_robot
from ..simulation.loop import SimulationResult


def snapshot_command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run ``tsmc snapshot`` with its parsed ``args``; return the exit status (0).

    A missing or unreadable result, or an ``--out`` that exists, is a one-line error
    (``parser.error``): tsmc never overwrites.
    """
    from ..views.snapshot import write_snapshot

    if not args.result.is_file():
        parser.error(f"argument RESULT.npz: no such file: {args.result}")
    if args.out.exists():
        parser.error(
            f"argument --out: {args.out} already exists; tsmc never overwrites (choose another "
            "file or remove it)"
        )
    try:
        result = SimulationResult.from_npz(args.result)
    except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile) as exc:
        parser.error(f"argument RESULT.npz: not a tsmc result ({exc})")
    folders = args.package_dir or []
    robot = None if args.robot is None else load_robot(args.robot, package_dirs=folders)
    path = write_snapshot(
        result,
        args.out,
        robot=robot,
        geometry=args.geometry,
        package_dirs=folders if robot is None else (),
    )
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB): replay of {result.law}")
    return 0
