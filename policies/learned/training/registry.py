"""`mjhot train NAME`: train one of the learned modules, resuming from its run folder. Every trainable module
is a `policies.learned.training.base.Trainer` subclass, listed here once (`TRAINERS`): `mjhot train --help`
lists them, `mjhot train NAME --help` gives that module's options.

    mjhot train closeness --export       # resumes runs/train/closeness; --device cuda on a GPU
    mjhot train objectnav --export       # the CPU default (the shipped recipe)
"""

from __future__ import annotations

import argparse
import sys

from policies.learned.training.base import Trainer
from policies.learned.training.flat import (
    NoMapTrainer,
    OracleMapOccObjTrainer,
    OracleMapOccTrainer,
    OracleMapWaypointsTrainer,
)
from policies.learned.training.gcn import GCNTrainer
from policies.learned.training.objectnav import ObjectNavTrainer
from policies.learned.training.perception import AutoEncoderTrainer, ClosenessTrainer, ExplorationTrainer
from policies.learned.training.potential import PotentialTrainer

TRAINERS: dict[str, type[Trainer]] = {
    t.name: t
    for t in (
        ClosenessTrainer,
        ExplorationTrainer,
        AutoEncoderTrainer,
        ObjectNavTrainer,
        GCNTrainer,
        PotentialTrainer,
        NoMapTrainer,
        OracleMapOccTrainer,
        OracleMapOccObjTrainer,
        OracleMapWaypointsTrainer,
    )
}


def trainer(name: str) -> type[Trainer]:
    if name not in TRAINERS:
        raise ValueError(f"unknown trainable module {name!r}: choose from {list(TRAINERS)}")
    return TRAINERS[name]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="mjhot train", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = p.add_subparsers(dest="module", metavar="NAME", required=True, title="trainable modules")
    for name, t in TRAINERS.items():
        sub.add_parser(name, help=t.description, add_help=False)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in TRAINERS:
        return TRAINERS[argv[0]].main(argv[1:])
    build_parser().parse_args(argv)  # --help, or the error naming the modules
    return 2
