"""Move learned-module checkpoints from store format 1 to format 2 (`policies.learned.store`), tensors unchanged.

Format 2 records the digest of a checkpoint's content (every tensor byte, its constructor arguments, its card),
which `store.load` checks. This reads each format-1 file with ``weights_only=True`` (nothing in it can run
code), checks its weights are finite, writes it back with the digest, and checks that the file reloads to the
same tensors, bit for bit. For the shipped checkpoints (the default) it then rewrites each one's card under
docs/models/ through its trainer's own `write_card` (the export's path): the card's figures are the
checkpoint's own, only the file's sha and size change.

    python experiments/migrate_checkpoints.py            # every shipped checkpoint, and its card
    python experiments/migrate_checkpoints.py my.pt      # a candidate kept elsewhere (no card)
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from policies.learned import safe, store

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs" / "models"


def migrate(path: Path) -> str | None:
    """Rewrite ``path`` in format 2 (None: it already is); the module's name."""
    packed = safe.read_torch(path, "it is not a checkpoint this script moves")
    if not isinstance(packed, dict) or "name" not in packed:
        raise ValueError(f"{path} is not a learned-module checkpoint")
    if packed.get("format") == store.FORMAT:
        store.load(packed["name"], path)  # already moved: it must check out
        return None
    if packed.get("format") != 1:
        raise ValueError(f"{path} is a format-{packed.get('format')} checkpoint; this script moves format 1")
    bad = safe.non_finite(packed["state_dict"])
    if bad:
        raise ValueError(f"{path}: weights {bad[:3]} are not finite; retrain it instead")
    before = {k: v.clone() for k, v in packed["state_dict"].items()}
    store.save(path, {**packed, "format": store.FORMAT})
    again = safe.read_torch(path, "")
    assert again["state_dict"].keys() == before.keys()
    for k, v in before.items():
        w = again["state_dict"][k]
        assert (
            v.dtype == w.dtype
            and v.shape == w.shape
            and torch.equal(v.view(-1).view(torch.uint8), w.view(-1).view(torch.uint8))
        ), k
    assert {k: v for k, v in again.items() if k not in ("state_dict", "format", safe.DIGEST)} == {
        k: v for k, v in packed.items() if k not in ("state_dict", "format")
    }
    store.load(packed["name"], path)
    return packed["name"]


def write_card(name: str) -> None:
    """The shipped ``name``'s card (docs/models/<stem>.md, its JSON record and curve) from its checkpoint's card,
    through its trainer's `write_card`."""
    from policies.learned.training.registry import trainer

    cls = trainer(name)
    _, card = store.load(name)
    with tempfile.TemporaryDirectory() as out:
        if name in store.PERCEPTION:
            settings = cls.settings((), ())
        else:
            settings = cls.Settings(**card["settings"])
        run = cls.trainer_of(settings)(settings, out)
        stem = store.default_stem(name)
        if card.get("reconstructions"):  # the auto-encoder's val reconstructions, kept as they are
            shutil.copyfile(DOCS / card["reconstructions"], Path(out) / "reconstructions.png")
        run.write_card(card, store.checkpoint_path(name), DOCS / f"{stem}.md")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("paths", nargs="*", help="checkpoints to move (default: the shipped ones, and their cards)")
    p.add_argument("--cards-only", action="store_true", help="rewrite the shipped cards, move nothing")
    args = p.parse_args(argv)
    shipped = not args.paths
    paths = [Path(x) for x in args.paths] or [store.checkpoint_path(n) for n in store.SHIPPED]
    for path in paths:
        if not args.cards_only:
            name = migrate(path)
            print(f"{path}: {'moved to format 2' if name else 'already format 2'}")
    if shipped:
        for name in store.SHIPPED:
            write_card(name)
            print(f"docs/models/{store.default_stem(name)}.md: written")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
