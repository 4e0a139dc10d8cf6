"""`mjhot report`: the README's and docs/results.md's generated blocks, made from the JSONs under
docs/results/, docs/models/, docs/bench/ and docs/media/ (never typed by hand), and checked.

    mjhot report            # rewrite every block between its <!-- figures:NAME --> markers
    mjhot report --check    # fail unless every block is current (what the test suite runs)

``--check`` fails when a block's text differs from what its JSONs render to, when an agent result's agent
now behaves differently from when the result was made (its behaviour fingerprint, `mjhot.fingerprint`),
when a result records no fingerprint or was made with uncommitted changes, or when a card describes
another checkpoint than the one shipped. Benchmarks are never stale: they show their machine and date.
See `policies.report.pages` for the blocks and `policies.report.check` for the check.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from policies.report import check as staleness
from policies.report.pages import BLOCKS, PAGES
from policies.report.provenance import ROOT
from policies.report.remake import plan


def texts() -> dict[str, str]:
    """Each page's text (an error naming the page when it is missing: run from a checkout)."""
    out = {}
    for page in PAGES:
        path = ROOT / page
        if not path.exists():
            raise FileNotFoundError(f"{path}: mjhot report writes the pages of a git checkout of mjhot, not of a wheel")
        out[page] = path.read_text()
    return out


def write(names: set[str] | None = None) -> list[str]:
    """Rewrite the blocks (all, or those ``names``) on their pages; returns what was skipped and why."""
    pages = texts()
    skipped = []
    for block in BLOCKS:
        if names and block.name not in names:
            continue
        if not block.sources():
            skipped.append(f"{block.name}: no source JSON (run its command first)")
            continue
        pattern = staleness.marker(block.name)
        if not pattern.search(pages[block.page]):
            raise ValueError(
                f"{block.page} has no <!-- figures:{block.name} --> ... <!-- /figures:{block.name} --> block"
            )
        body = block.render()
        pages[block.page] = pattern.sub(lambda m, b=body: m.group(1) + b + "\n" + m.group(3), pages[block.page])
    for page, text in pages.items():
        (ROOT / page).write_text(text)
    return skipped


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="mjhot report", description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="check the blocks instead of writing them")
    ap.add_argument("--only", nargs="+", default=None, metavar="NAME", help="only these blocks")
    ap.add_argument(
        "--agents", nargs="+", default=None, help="--check replays only the results of these agents (a quick check)"
    )
    ap.add_argument("--list", action="store_true", help="list the blocks, their pages and kinds")
    ap.add_argument(
        "--remake",
        metavar="NAME",
        default=None,
        help="make block NAME's JSONs again with this code, from what each records (prints the plan; --run does it); "
        "'all': every block, as the pages show them",
    )
    ap.add_argument("--run", action="store_true", help="with --remake: run the plan, then rewrite the block")
    ap.add_argument("--json", nargs="+", default=None, help="with --remake: only these of the block's JSONs")
    ap.add_argument("--workers", type=int, default=2, help="with --remake: evaluation worker processes")
    args = ap.parse_args(argv)
    known = {b.name for b in BLOCKS}
    unknown = sorted(set(args.only or ()) - known)
    if unknown:
        ap.error(f"unknown blocks {unknown}: the blocks are {', '.join(sorted(known))}")
    if args.list:
        for b in BLOCKS:
            print(f"{b.name:20} {b.page:16} {b.kind}")
        return 0
    os.environ.setdefault("MUJOCO_GL", "egl")
    if args.remake:
        names = [b.name for b in BLOCKS] if args.remake == "all" else [args.remake]
        if args.json and len(names) > 1:
            ap.error("--json names JSONs of one block: give --remake NAME")
        done: set[str] = set()  # a JSON several blocks show is remade once
        for name in names:
            steps, by_hand = plan(name, args.workers, args.json)
            for step in (s for s in steps if s.what not in done):
                done.add(step.what)
                print(f"{'remake' if args.run else 'would remake'} {step.what}")
                if args.run:
                    step.run()
            for line in by_hand:
                print(f"by hand: {line}")
        if args.run:
            write(set(names))
            print(f"{', '.join(names)} rewritten: check with mjhot report --check --only {' '.join(names)}")
        return 0
    if args.check:
        t0 = time.process_time()
        blocks = [b for b in BLOCKS if not args.only or b.name in args.only]
        problems = staleness.check(texts(), blocks, set(args.agents) if args.agents else None)
        for p in problems:
            print(p, file=sys.stderr)
        seconds = time.process_time() - t0
        status = f"{len(problems)} problems" if problems else "all current"
        print(f"{len(blocks)} blocks checked in {seconds:.0f} s of CPU: {status}")
        return 1 if problems else 0
    for line in write(set(args.only) if args.only else None):
        print(f"skip {line}")
    print("README.md and docs/results.md blocks written")
    return 0
