"""Episode datasets: a versioned json.gz file, train/val/test splits on disjoint house seeds, the shipped
sets, and parallel generation with a progress bar.

Loading checks the schema version, the house generator version and every record, so a stale or damaged
file fails with a message that says what is wrong and how to rebuild it.
"""

from __future__ import annotations

import gzip
import io
import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mjhot.episodes.distractors import sample_distractors
from mjhot.episodes.episode import Episode, check_scene
from mjhot.episodes.errors import DatasetError
from mjhot.episodes.levels import check_k, get_level
from mjhot.episodes.sampling import sample_episode
from mjhot.geodesic import GeodesicCache
from mjhot.house import GENERATOR_VERSION, generate_house
from mjhot.house.spec import SIZE_CLASSES
from mjhot.parallel import process_pool

SCHEMA_VERSION = 2  # 2: episodes list their distractors; sets follow the paper's protocol
SPLITS = {"train": 0, "val": 1_000_000, "test": 2_000_000}  # house seeds of a split start here
DATA_DIR = Path(__file__).resolve().parent.parent / "data"

# The shipped sets (mjhot/data/NAME.json.gz) and the commands that make their full-size versions.
# The paper's protocol: test houses of every size class, about 30 % of them with a side over 40 m (the
# share of such scenes in Matterport3D; every large house has one), and 26 or more test houses per large
# set. Each shipped set is the first ``per_house`` episodes of the house list; ``full_per_house`` gives the
# full-size set, a command away (`full_command`). Distractors: ``distractors`` per episode, ``hue_distance``
# degrees from the target palette.
STANDARD_HOUSES = {"small": 7, "medium": 7, "large": 6}
SHIPPED: dict[str, dict] = {
    "standard": dict(split="test", level="default", houses=STANDARD_HOUSES, per_house=10, full_per_house=50),
    "large_default": dict(split="test", level="default", houses={"large": 40}, per_house=5, full_per_house=25),
    "large_hard": dict(split="test", level="hard", houses={"large": 40}, per_house=5, full_per_house=25),
    "large_harder": dict(split="test", level="harder", houses={"large": 40}, per_house=5, full_per_house=25),
    "train_mini": dict(split="train", level="default", houses={"small": 6, "medium": 6, "large": 6}, per_house=3),
    "val_mini": dict(split="val", level="default", houses={"small": 6, "medium": 6, "large": 6}, per_house=3),
}
SHIPPED_DISTRACTORS = 8
SHIPPED_HUE_DISTANCE = 20.0


def generate_shipped(
    name: str, k: int = 4, workers: int = 1, command: str = "", progress: bool = True, out_name: str | None = None
) -> EpisodeDataset:
    """Shipped set ``name`` as `mjhot generate --shipped` makes it, with ``k`` targets (the shipped sets have
    4; another K gives the same recipe, houses and episodes per house, named ``out_name``)."""
    spec = SHIPPED[name]
    return generate_dataset(
        out_name or name,
        spec["split"],
        spec["level"],
        tuple(spec["houses"]),
        spec["houses"],
        spec["per_house"],
        k=k,
        workers=workers,
        progress=progress,
        command=command,
        distractors=SHIPPED_DISTRACTORS,
        hue_distance=SHIPPED_HUE_DISTANCE,
    )


def full_command(name: str) -> str:
    """The `mjhot generate` command of shipped set ``name``'s full-size version."""
    spec = SHIPPED[name]
    houses = ",".join(f"{size}={n}" for size, n in spec["houses"].items())
    per = spec.get("full_per_house", spec["per_house"])
    return (
        f"mjhot generate --split {spec['split']} --level {spec['level']} --houses {houses} "
        f"--episodes-per-house {per} --distractors {SHIPPED_DISTRACTORS} --hue-distance {SHIPPED_HUE_DISTANCE:g} "
        f"--name {name}_full --out {name}_full.json.gz"
    )


def house_seed(split: str, index: int) -> int:
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}: accepted splits are {', '.join(SPLITS)}")
    if not 0 <= index < 1_000_000:
        raise ValueError(f"house index {index} out of range 0..999999")
    return SPLITS[split] + index


def split_of(seed: int) -> str:
    for name, base in sorted(SPLITS.items(), key=lambda kv: -kv[1]):
        if seed >= base:
            return name
    raise ValueError(f"house seed {seed} belongs to no split")


@dataclass
class EpisodeDataset:
    name: str
    split: str
    level: str
    k: int
    episodes: list[Episode]
    sizes: tuple[str, ...] = ()
    command: str = ""
    schema_version: int = SCHEMA_VERSION
    generator_version: str = GENERATOR_VERSION
    meta: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.episodes)

    def by_house(self) -> dict[tuple[str, int], list[Episode]]:
        """Episodes grouped by house, in dataset order (an evaluation builds each house once)."""
        out: dict[tuple[str, int], list[Episode]] = {}
        for ep in self.episodes:
            out.setdefault((ep.house_size, ep.house_seed), []).append(ep)
        return out

    def to_json(self) -> dict:
        return {
            "schema_version": self.schema_version,
            "generator_version": self.generator_version,
            "name": self.name,
            "split": self.split,
            "level": self.level,
            "k": self.k,
            "sizes": list(self.sizes),
            "command": self.command,
            "meta": self.meta,
            "episodes": [ep.to_json() for ep in self.episodes],
        }

    def save(self, path: str | Path) -> Path:
        """Write json.gz deterministically (no timestamp in the gzip header): same data, same bytes."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        raw = json.dumps(self.to_json(), sort_keys=True, separators=(",", ":")).encode()
        buf = io.BytesIO()
        with gzip.GzipFile(fileobj=buf, mode="wb", mtime=0, filename="") as gz:
            gz.write(raw)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_bytes(buf.getvalue())
        tmp.replace(path)
        return path


def resolve_dataset_path(name_or_file: str | Path) -> Path:
    p = Path(name_or_file)
    if p.suffix in (".gz", ".json") or p.exists():
        if not p.exists():
            raise FileNotFoundError(f"dataset file {p} does not exist")
        return p
    shipped = DATA_DIR / f"{name_or_file}.json.gz"
    if shipped.exists():
        return shipped
    known = sorted(q.name.removesuffix(".json.gz") for q in DATA_DIR.glob("*.json.gz"))
    raise FileNotFoundError(
        f"no dataset named {str(name_or_file)!r}: shipped datasets are {known}; or pass a .json.gz path "
        "made by `mjhot generate`"
    )


def load_dataset(name_or_file: str | Path) -> EpisodeDataset:
    path = resolve_dataset_path(name_or_file)
    try:
        with gzip.open(path, "rb") if path.suffix == ".gz" else open(path, "rb") as f:
            data = json.loads(f.read())
    except (OSError, EOFError, json.JSONDecodeError, UnicodeDecodeError) as e:
        raise DatasetError(f"{path}: not a readable json.gz episode dataset ({type(e).__name__}: {e})") from None
    if not isinstance(data, dict):
        raise DatasetError(f"{path}: expected a JSON object at the top level")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise DatasetError(
            f"{path}: schema_version {version!r}, this mjhot reads {SCHEMA_VERSION}; regenerate it "
            "with `mjhot generate` (the command it was made by is in its 'command' field; `mjhot generate "
            "--shipped` rebuilds the shipped sets)"
        )
    gen = data.get("generator_version")
    if gen != GENERATOR_VERSION:
        raise DatasetError(
            f"{path}: made with house generator {gen!r}, this mjhot generates houses with {GENERATOR_VERSION!r}, "
            "so its points may not be in the same houses; regenerate it with `mjhot generate`"
        )
    try:
        k = int(data["k"])
        level = get_level(data["level"])
        episodes = [Episode.from_json(rec, f"{path.name}: episodes[{i}]") for i, rec in enumerate(data["episodes"])]
    except KeyError as e:
        raise DatasetError(f"{path}: missing field {e.args[0]!r}") from None
    except ValueError as e:
        if isinstance(e, DatasetError):
            raise
        raise DatasetError(f"{path}: {e}") from None
    for ep in episodes:
        if ep.k != k:
            raise DatasetError(f"{path}: episode {ep.episode_id} has {ep.k} objects, the dataset says k={k}")
    ids = [ep.episode_id for ep in episodes]
    if len(set(ids)) != len(ids):
        raise DatasetError(f"{path}: duplicate episode ids")
    split = data.get("split")
    check_split(split, episodes, str(path))
    return EpisodeDataset(
        name=str(data.get("name", path.stem)),
        split=split,
        level=level.name,
        k=k,
        episodes=episodes,
        sizes=tuple(data.get("sizes", ())),
        command=str(data.get("command", "")),
        meta=dict(data.get("meta", {})),
    )


def check_split(split: object, episodes: list[Episode], where: str) -> None:
    """Raise `DatasetError` unless ``split`` is a split name and every episode's house is of that split (its
    seed in the split's range, `split_of`): a label alone does not make a test set a training set."""
    if split not in SPLITS:
        raise DatasetError(
            f"{where}: split {split!r} is not one of {', '.join(SPLITS)}; regenerate it with `mjhot generate`"
        )
    ranges = ", ".join(f"{name} from {base}" for name, base in SPLITS.items())
    for ep in episodes:
        actual = split_of(ep.house_seed) if ep.house_seed >= 0 else None
        if actual != split:
            house = f"a {actual} house" if actual else "of no split"
            raise DatasetError(
                f"{where}: the dataset says split {split!r}, but episode {ep.episode_id}'s house seed "
                f"{ep.house_seed} is {house} (house seeds: {ranges}); a dataset holds houses of its own split "
                "only: make it with `mjhot generate --split`"
            )


def check_episode_points(ep: Episode) -> None:
    """Regenerate the episode's house and check every point is in its reachable free space."""
    try:
        check_scene(generate_house(ep.house_seed, ep.house_size), ep)
    except ValueError as e:
        raise DatasetError(str(e)) from None


# ------------------------------------------------------------------------------------------------------
# Generation


def _episodes_for_house(job: tuple) -> list[dict]:
    split, size, index, level_name, k, per_house, distractors, hue_distance = job
    seed = house_seed(split, index)
    house = generate_house(seed, size)
    cache = GeodesicCache(house.grid, house.reachable)
    level = get_level(level_name)
    key = [seed, sum(map(ord, size)), sum(map(ord, level_name)), k]
    rng = np.random.default_rng(np.random.SeedSequence(key))
    # Distractors draw from a stream of their own: the episodes are those of the same call without them.
    rng_distractors = np.random.default_rng(np.random.SeedSequence([*key, 0xD157]))
    out = []
    for j in range(per_house):
        ep = sample_episode(house, level, k, rng, f"{split}-{size}-{seed}-{level_name}-k{k}-{j:03d}", cache)
        if distractors:
            taken = [ep.start[:2], ep.goal, ep.container, *ep.objects]
            ep = replace(ep, distractors=sample_distractors(house, taken, distractors, rng_distractors, hue_distance))
        out.append(ep.to_json())
    return out


def generate_dataset(
    name: str,
    split: str,
    level: str,
    sizes: tuple[str, ...] | list[str],
    houses: int | dict[str, int],
    per_house: int,
    k: int = 4,
    workers: int = 1,
    first_house: int = 0,
    progress: bool = True,
    command: str = "",
    distractors: int = 0,
    hue_distance: float = 20.0,
) -> EpisodeDataset:
    """``houses`` houses per size class (a number for every class in ``sizes``, or a count per class),
    ``per_house`` episodes each with ``distractors`` distractors ``hue_distance`` degrees from the target
    palette; the same arguments give the same bytes. A house's first episodes do not depend on
    ``per_house``, so a shipped set is a prefix, house by house, of its full-size version."""
    check_k(k)
    get_level(level)
    house_seed(split, first_house)
    for size in sizes:
        if size not in SIZE_CLASSES:
            raise ValueError(f"unknown size class {size!r}: accepted values are {sorted(SIZE_CLASSES)}")
    counts = {size: houses for size in sizes} if isinstance(houses, int) else dict(houses)
    if set(counts) != set(sizes):
        raise ValueError(f"houses per size {counts} must name exactly the sizes {list(sizes)}")
    if any(n < 1 for n in counts.values()) or per_house < 1:
        raise ValueError("houses and per_house must be positive")
    if not (isinstance(distractors, int) and 0 <= distractors <= 32):
        raise ValueError(f"distractors must be an integer in 0..32 per episode, got {distractors!r}")
    jobs = [
        (split, size, first_house + i, level, k, per_house, distractors, float(hue_distance))
        for size in sizes
        for i in range(counts[size])
    ]
    desc = f"generate {name}"
    if workers > 1:
        with process_pool(workers) as pool:
            results = list(tqdm(pool.map(_episodes_for_house, jobs), total=len(jobs), desc=desc, disable=not progress))
    else:
        results = [_episodes_for_house(j) for j in tqdm(jobs, desc=desc, disable=not progress)]
    episodes = [Episode.from_json(rec) for batch in results for rec in batch]
    return EpisodeDataset(
        name=name,
        split=split,
        level=level,
        k=k,
        episodes=episodes,
        sizes=tuple(sizes),
        command=command,
        meta={
            "houses_per_size": counts,
            "episodes_per_house": per_house,
            "distractors": distractors,
            "hue_distance": float(hue_distance),
        },
    )
