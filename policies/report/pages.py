"""Which generated blocks the README and docs/results.md hold, what each is made from, and how it is checked.

A page marks a block ``<!-- figures:NAME -->`` ... ``<!-- /figures:NAME -->``; `mjhot report` rewrites what
lies between from the block's JSONs. Each block has a kind, which says what keeps it current:

- ``results``: agents' results. Each JSON (or each of its rows) records the agent's setting and its
  behaviour fingerprint (`mjhot.fingerprint`); the block is current while every one of those agents still
  behaves as it did (``mjhot report --check`` plays each again on the probe).
- ``cards``: the learned modules' cards; current while each describes the checkpoint that ships.
- ``benchmark``: measurements of a machine on a day; they show commit, machine and date and are never
  stale (rerun them when the code they time changes).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from policies.report import benchmarks as bench
from policies.report import results as res
from policies.report.provenance import ROOT

README = "README.md"
RESULTS = "docs/results.md"
PAGES = (README, RESULTS)
K_SWEEP = "docs/results/k_sweep.json"
FAILURES = "docs/media/failures.json"


@dataclass(frozen=True)
class Block:
    """One generated block: its page, its kind, the JSONs it is made from, and its text."""

    name: str
    page: str
    kind: str  # "results", "cards" or "benchmark"
    sources: Callable[[], list[Path]]
    text: Callable[[], str]

    def render(self) -> str:
        """The block's text as its page shows it (links relative to the page)."""
        text = self.text()
        return text.replace("](docs/", "](") if self.page.startswith("docs/") else text


def _glob(pattern: str) -> Callable[[], list[Path]]:
    return lambda: sorted(ROOT.glob(pattern))


def _file(path: str) -> Callable[[], list[Path]]:
    return lambda: [ROOT / path] if (ROOT / path).exists() else []


def _one(render: Callable[[dict], str], path: str) -> Callable[[], str]:
    return lambda: render(json.loads((ROOT / path).read_text()))


def _many(render: Callable[[dict], str]) -> Callable[[], str]:
    return lambda: render({})


def _bench(name: str, path: str, render: Callable[[dict], str], page: str = RESULTS) -> Block:
    return Block(name, page, "benchmark", _file(path), _one(render, path))


def _paired(name: str, file: str) -> Block:
    path = f"docs/results/{file}"
    return Block(name, RESULTS, "results", _file(path), _one(res.paired_block, path))


BLOCKS: tuple[Block, ...] = (
    # The README: what a user reads first.
    Block("summary", README, "results", res.summary_sources, _many(res.summary_block)),
    _bench("media", "docs/media/media.json", bench.media_block, page=README),
    # docs/results.md: every table, with the commands that make them.
    Block("results", RESULTS, "results", _glob("docs/results/oracle_*.json"), _many(res.results_block)),
    Block("htp", RESULTS, "results", _glob("docs/results/htp_*.json"), _many(res.htp_block)),
    _paired("paired", "paired_standard.json"),
    _paired("paired-large", "paired_large_default.json"),
    _paired("paired-oracle", "paired_oracle_standard.json"),
    _paired("paired-oracle-large", "paired_oracle_large_default.json"),
    _paired("paired-task-prior-large", "paired_task_prior_large_default.json"),
    _paired("paired-task-prior", "paired_task_prior_standard.json"),
    _paired("val-potential-large", "val/val_large_potential.json"),
    Block("ablations", RESULTS, "results", res._ablation_sources, _many(res.ablations_block)),
    Block("k-sweep", RESULTS, "results", _file(K_SWEEP), _one(res.k_sweep_block, K_SWEEP)),
    Block("baselines", RESULTS, "results", res._baseline_selection, _many(res.baselines_block)),
    Block("a1", RESULTS, "results", _glob("docs/results/a1_*.json"), _many(res.a1_block)),
    Block("failures", RESULTS, "results", _file(FAILURES), _one(res.failures_block, FAILURES)),
    Block("models", RESULTS, "cards", _glob("docs/models/*.json"), _many(res.models_block)),
    _bench("world", "docs/bench/world.json", bench.world_block),
    Block("validate", RESULTS, "benchmark", _glob("docs/bench/world_validate_*.json"), _many(bench.validate_block)),
    _bench("task", "docs/bench/task.json", bench.task_block),
    _bench("planners", "docs/bench/planners.json", bench.planners_block),
    _bench("pointnav", "docs/bench/pointnav.json", bench.pointnav_block),
    _bench("htp-bench", "docs/bench/htp.json", bench.htp_bench_block),
    _bench("objectnav-bench", "docs/bench/objectnav.json", bench.objectnav_bench_block),
)
