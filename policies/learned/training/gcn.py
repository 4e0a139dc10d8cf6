"""`mjhot train gcn`: the GCN exploration scorer (`policies.learned.networks.gcn`) trained by Q-learning on the
object-finding reward of the paper's section 4.1, eq. (1).

The actor is HTP with F_A's node features (``encoder="autoencoder"``, the shipped checkpoint) and the GCN as
its scorer, epsilon-greedy (epsilon decays linearly from ``epsilon_start`` to ``epsilon_end`` over
``epsilon_steps`` env steps). ``composition`` says what else it runs: ``"colour"`` (the default, the shipped
GCN's) the colour closeness and servo object navigation; ``"paper"`` HTP-GCN's own modules, the learned
closeness F_O and the PPO object navigation (preset ``gcn``), so the scorer learns on the states it is
evaluated in. ``distances`` gives the network the distance features (`policies.learned.networks.gcn`). It plays
Long-HOT episodes of a train-split dataset, each cut after ``episode_steps`` steps (finding the objects is the
first part of an episode). Every ``decide_every`` steps in which HTP explores and a frontier exists, the graph,
its frontier mask and the node-direction the scorer chose are a decision; between two decisions the reward
sums the terms below. By default the scorer chooses afresh at every step in between, epsilon's random draw
included, as the shipped GCN was trained; ``held_decisions`` keeps each decision's node-direction, random or
greedy, until the next one (`GCNScorer`'s ``hold``), so a transition's action is the one HTP followed for its
steps and epsilon explores a frontier at a time:

- ``found_bonus`` for each of the K + 2 objects (targets, container, goal) seen for the first time in view and
  within 5 m (the simulator's segmentation render, `policies.learned.frames.true_view`: the closeness
  labels' ground truth),
- ``success_bonus`` once all K + 2 are found (the episode ends there),
- ``slack`` every step.

Q-learning: a replay buffer of ``buffer`` decisions (graph, action, reward, discount, next graph), one
update of a mini-batch of ``batch`` graphs (torch_geometric batching) per decision after ``warmup``
decisions, Huber loss on r + gamma^k max_{a' with a frontier} Q_target(s', a'), a target network copied
every ``target_every`` updates, Adam.

The run folder (default ``runs/train/gcn``) holds ``settings.json``, ``checkpoint.pt`` (networks, optimiser,
counters; not the replay buffer, which a resumed run fills again), ``train.jsonl`` (per episode: steps,
objects found, return, loss, epsilon), TensorBoard logs, and ``model.pt`` at the end. A rerun resumes; a larger
``--steps`` continues; other settings are refused unless ``--fresh``.
"""

from __future__ import annotations

import json
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from mjhot.agents import env_info, episode_seed
from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from policies.htp.agent import HTPAgent
from policies.htp.config import HTPConfig
from policies.htp.exploration import GCNScorer
from policies.htp.fsm import Kind
from policies.htp.graph import TopoGraph
from policies.learned.cards import code_text, plot_curves
from policies.learned.frames import true_view
from policies.learned.training.base import (
    Trainer,
    card_machine,
    check_disjoint,
    check_houses,
    check_types,
    dataset_sha,
    houses_of,
    jsonl,
    minutes,
    runs_code,
    spread_episodes,
)

# What HTP runs besides its scorer while the GCN learns: HTP-GCN's modules, or the colour agent's.
COMPOSITIONS: dict[str, dict] = {"paper": {"preset": "gcn"}, "colour": {}}


@dataclass(frozen=True)
class GCNTrainSettings:
    steps: int = 40_000  # env steps in all
    dataset: str = "train_mini"
    episode_steps: int = 500
    decide_every: int = 5
    gamma: float = 0.9  # per decision (decide_every steps)
    lr: float = 5e-4
    batch: int = 32
    buffer: int = 10_000
    warmup: int = 100
    target_every: int = 200
    epsilon_start: float = 1.0
    epsilon_end: float = 0.1
    epsilon_steps: int = 15_000
    found_bonus: float = 1.0
    success_bonus: float = 3.0
    slack: float = -0.01
    hidden: int = 128
    val: str = "val_mini"
    val_episodes: int = 6  # val houses (spread over the house list: every size class), once each at the end
    val_per_house: int = 2  # their first episodes
    seed: int = 0
    device: str = "cpu"
    # The shipped GCN's recipe (its card's command is `mjhot train gcn --export`). `--composition paper
    # --distances` trained worse on val (docs/design.md, "The GCN exploration scorer").
    composition: str = "colour"  # a key of COMPOSITIONS
    distances: bool = False
    held_decisions: bool = False  # keep each decision's node-direction until the next (module docstring)

    RESUMABLE = ("steps", "device", "val_episodes", "val_per_house")

    def __post_init__(self) -> None:
        check_types(self)
        for name in ("steps", "episode_steps", "decide_every", "batch", "buffer", "target_every", "hidden"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be a positive integer, got {getattr(self, name)!r}")
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma}")
        if self.composition not in COMPOSITIONS:
            raise ValueError(f"unknown composition {self.composition!r}: choose from {sorted(COMPOSITIONS)}")

    def agent_config(self, scorer: str = "nearest_frontier") -> dict:
        """The HTP config of the actor (and of the val runs) with ``scorer``; the trainer puts its own GCN in."""
        return {**COMPOSITIONS[self.composition], "encoder": "autoencoder", "scorer": scorer}

    def epsilon(self, step: int) -> float:
        frac = min(1.0, step / max(self.epsilon_steps, 1))
        return self.epsilon_start + frac * (self.epsilon_end - self.epsilon_start)


@dataclass
class Decision:
    x: np.ndarray
    edge_index: np.ndarray
    mask: np.ndarray  # (N, D) frontier mask
    action: int  # flat index i * D + j


class Replay:
    """A bounded buffer of transitions (decision, reward, discount to the next, next decision or None)."""

    def __init__(self, size: int, seed: int) -> None:
        self.items: deque = deque(maxlen=size)
        self.rng = np.random.default_rng(seed)

    def add(self, s: Decision, reward: float, discount: float, nxt: Decision | None) -> None:
        self.items.append((s, float(reward), float(discount), nxt))

    def __len__(self) -> int:
        return len(self.items)

    def sample(self, n: int) -> list:
        return [self.items[i] for i in self.rng.integers(len(self.items), size=n)]


def _batch(decisions: list[Decision], device: str):
    import torch
    from torch_geometric.data import Batch, Data

    data = [
        Data(x=torch.from_numpy(d.x), edge_index=torch.from_numpy(d.edge_index), mask=torch.from_numpy(d.mask))
        for d in decisions
    ]
    return Batch.from_data_list(data).to(device)


def td_loss(online, target, transitions: list, device: str = "cpu"):
    """Huber loss of Q(s, a) against r + discount * max over frontier node-directions of Q_target(s')."""
    import torch
    from torch.nn import functional as F
    from torch_geometric.utils import scatter

    states = _batch([t[0] for t in transitions], device)
    q = online(states.x, states.edge_index)  # (sum N, D)
    d = q.shape[1]
    offsets = states.ptr[:-1] * d
    actions = torch.tensor([t[0].action for t in transitions], device=device) + offsets
    q_sa = q.reshape(-1)[actions]
    rewards = torch.tensor([t[1] for t in transitions], dtype=torch.float32, device=device)
    discounts = torch.tensor([t[2] for t in transitions], dtype=torch.float32, device=device)
    following = [t[3] for t in transitions]
    best = torch.zeros(len(transitions), device=device)
    live = [i for i, n in enumerate(following) if n is not None and n.mask.any()]
    if live:
        nxt = _batch([following[i] for i in live], device)
        with torch.no_grad():
            qn = target(nxt.x, nxt.edge_index).masked_fill(~nxt.mask, -torch.inf)
            per_node = qn.max(dim=1).values
            best[live] = scatter(per_node, nxt.batch, dim=0, dim_size=len(live), reduce="max")
    targets = rewards + discounts * best
    return F.smooth_l1_loss(q_sa, targets)


def _found(task, physics, k: int) -> np.ndarray:
    return true_view(task, physics, k).closeness > 0


def finding_rate(make_agent, episodes: list, episode_steps: int, seed: int = 0) -> dict:
    """Objects (of the K + 2) an HTP agent finds per 1,000 steps over ``episodes``, each cut at
    ``episode_steps`` or when all are found: the GCN card's figure, and NearestFrontier's beside it."""
    found_total, steps_total, all_found = 0, 0, 0
    for ep in episodes:
        env = make_longhot_env(episodes=[ep])
        try:
            agent = make_agent()
            agent.configure(env_info(env))
            agent.seed((episode_seed(ep.episode_id) ^ seed) & 0x7FFFFFFF)
            ts = env.reset()
            agent.reset()
            found = np.zeros(ep.k + 2, dtype=bool)
            taken = 0
            for _ in range(episode_steps):
                ts = env.step(agent(ts))
                taken += 1
                found |= _found(env.task, env.physics, ep.k)
                if found.all() or ts.last():
                    break
        finally:
            env.close()
        found_total += int(found.sum())
        steps_total += taken
        all_found += bool(found.all())
    return {
        "episodes": len(episodes),
        "steps": steps_total,
        "found": found_total,
        "found_per_1000_steps": round(1000 * found_total / max(steps_total, 1), 2),
        "all_found": all_found,
    }


def _moving_mean(values: list[float], window: int) -> list[float]:
    v = np.asarray(values, dtype=np.float64)
    c = np.cumsum(np.insert(v, 0, 0.0))
    lo = np.maximum(np.arange(1, len(v) + 1) - window, 0)
    return list((c[1:] - c[lo]) / (np.arange(1, len(v) + 1) - lo))


def _gcn_actor(settings: dict) -> str:
    """What the GCN's actor ran, from its training settings (the first GCN's card predates both keys)."""
    features = "F_A node features" + (" and distances to the frontiers" if settings.get("distances") else "")
    others = {
        "paper": "the learned closeness F_O and PPO object navigation, as HTP-GCN",
        "colour": "colour closeness, servo object navigation",
    }[settings.get("composition", "colour")]
    return f"{features}, {others}"


def _net_kwargs(settings: GCNTrainSettings, feature_dim: int, directions: int) -> dict:
    kwargs = {"feature_dim": feature_dim, "directions": directions, "hidden": settings.hidden}
    return {**kwargs, "distances": settings.distances}


class GCNTrainer(Trainer):
    """`mjhot train gcn` (module docstring): Q-learning of the GCN scorer inside HTP."""

    name = "gcn"
    description = "the GCN exploration scorer (HTP-GCN's scorer='gcn'): Q-learning inside HTP on Long-HOT episodes"
    Settings = GCNTrainSettings
    RESUMABLE = GCNTrainSettings.RESUMABLE
    RUN_FILES = ("train.jsonl", "val.json", "model.pt")
    CHOICES: ClassVar[dict[str, Sequence[str]]] = {"composition": sorted(COMPOSITIONS)}
    HELP: ClassVar[dict[str, str]] = {"composition": "what HTP runs beside the GCN"}
    RECORD_KEYS = ("command", "steps", "updates", "episodes", "parameters", "cpu_inference_ms", "minutes", "val")
    RECORD_KEYS += ("settings",)

    def threads(self) -> int:
        return 1  # the actor steps one env; its networks run a frame at a time

    def inputs(self) -> dict:
        """The datasets' content and the actor's HTP configuration, resolved (presets expanded); the checkpoints
        its modules load are recorded once it is built (`fit`)."""
        s = self.settings
        return {
            "dataset train": dataset_sha(s.dataset),
            "dataset val": dataset_sha(s.val),
            "htp config": HTPConfig.from_dict(s.agent_config()).to_dict(),
        }

    def fit(self) -> dict:
        """Q-learning in HTP (module docstring), resumed from the checkpoint; the summary."""
        import torch

        from policies.learned.networks.gcn import GCNQNet

        settings, out = self.settings, self.out
        ds = load_dataset(settings.dataset)
        if ds.split == "test":
            raise ValueError(f"{settings.dataset} is a test-split dataset: train on train houses only")
        check_houses(ds, "train", "the GCN's training")
        if settings.val_episodes > 0:
            val = load_dataset(settings.val)
            check_houses(val, "val", "the GCN's val figures")
            check_disjoint(houses_of(ds.episodes), houses_of(val.episodes), f"--dataset {ds.name} --val {val.name}")
        from policies.learned.store import LOADED

        since = len(LOADED)
        agent = HTPAgent(settings.agent_config(), seed=settings.seed)
        self.check_inputs(self.loaded_checkpoints(since))  # the checkpoints of HTP's learned modules
        feature_dim = int(agent.encoder.dim)
        net_kwargs = _net_kwargs(settings, feature_dim, agent.config.directions)
        online = GCNQNet(**net_kwargs).to(settings.device)
        target = GCNQNet(**net_kwargs).to(settings.device)
        optim = torch.optim.Adam(online.parameters(), lr=settings.lr)
        state = {"steps": 0, "updates": 0, "episodes": 0}
        if self.resuming():
            saved = self.load_checkpoint()
            online.load_state_dict(saved["online"])
            target.load_state_dict(saved["target"])
            optim.load_state_dict(saved["optim"])
            state = saved["state"]
        else:
            target.load_state_dict(online.state_dict())
        hold = settings.decide_every if settings.held_decisions else 0
        scorer = GCNScorer(
            net=online, epsilon=settings.epsilon(state["steps"]), distance_weight=0.0, hold=hold, seed=settings.seed
        )
        agent.scorer = scorer
        replay = Replay(settings.buffer, settings.seed + state["episodes"])
        writer = self.tensorboard()
        start_steps = state["steps"]
        order = np.random.default_rng(settings.seed).permutation(len(ds.episodes))
        bar = self.progress_bar(settings.steps, state["steps"])
        env = None
        try:
            while state["steps"] < settings.steps and not self.out_of_time():
                ep = ds.episodes[int(order[state["episodes"] % len(order)])]
                if env is not None:
                    env.close()
                env = make_longhot_env(episodes=[ep])
                agent.configure(env_info(env))
                agent.seed((episode_seed(ep.episode_id) ^ settings.seed) & 0x7FFFFFFF)
                agent.scorer = scorer
                scorer.net = online
                ts = env.reset()
                agent.reset()
                k = ep.k
                found = np.zeros(k + 2, dtype=bool)
                pending: tuple[Decision, float, float] | None = None  # the last decision, its reward and discount
                ep_return, ep_loss, losses = 0.0, 0.0, 0
                online.eval()
                for t in range(settings.episode_steps):
                    scorer.epsilon = settings.epsilon(state["steps"])
                    action = agent(ts)
                    g = agent.graph
                    decide = (
                        (scorer.decided if hold else t % settings.decide_every == 0)
                        and agent.subtask is not None
                        and agent.subtask.kind is Kind.EXPLORE
                        and g is not None
                        and scorer.last_choice is not None
                        and g.frontier_mask.any()
                    )
                    if decide:
                        x, edge_index, mask = online.inputs(g, agent.ctx.t, agent.max_steps, agent.ctx.pose)
                        i, j = scorer.last_choice
                        now = Decision(x, edge_index, mask, int(i) * g.d + int(j))
                        if pending is not None:
                            replay.add(pending[0], pending[1], pending[2], now)
                        pending = (now, 0.0, 1.0)
                        if len(replay) >= max(settings.warmup, settings.batch):
                            online.train()
                            loss = td_loss(online, target, replay.sample(settings.batch), settings.device)
                            optim.zero_grad()
                            loss.backward()
                            optim.step()
                            online.eval()
                            state["updates"] += 1
                            ep_loss += loss.item()
                            losses += 1
                            if state["updates"] % settings.target_every == 0:
                                target.load_state_dict(online.state_dict())
                    ts = env.step(action)
                    state["steps"] += 1
                    bar.update(1)
                    new = _found(env.task, env.physics, k) & ~found
                    found |= new
                    reward = settings.slack + settings.found_bonus * int(new.sum())
                    done = bool(found.all())
                    if done:
                        reward += settings.success_bonus
                    ep_return += reward
                    if pending is not None:
                        s, r, disc = pending
                        pending = (s, r + disc * reward, disc * settings.gamma ** (1.0 / settings.decide_every))
                    if done or ts.last() or state["steps"] >= settings.steps:
                        break
                if pending is not None:  # the episode's last decision: terminal on success, else cut (bootstrap 0)
                    replay.add(pending[0], pending[1], 0.0, None)
                state["episodes"] += 1
                row = {
                    "steps": state["steps"],
                    "episode": ep.episode_id,
                    "episode_steps": t + 1,
                    "found": int(found.sum()),
                    "objects": k + 2,
                    "return": round(ep_return, 4),
                    "loss": round(ep_loss / losses, 5) if losses else None,
                    "epsilon": round(scorer.epsilon, 4),
                    "updates": state["updates"],
                    "minutes_this_run": round(self.minutes_so_far(), 2),
                }
                with open(out / "train.jsonl", "a") as f:
                    f.write(json.dumps(row) + "\n")
                writer.add_scalar("train/found", row["found"], state["steps"])
                writer.add_scalar("train/return", row["return"], state["steps"])
                if row["loss"] is not None:
                    writer.add_scalar("train/loss", row["loss"], state["steps"])
                nets = {"online": online.state_dict(), "target": target.state_dict()}
                self.save_checkpoint({**nets, "optim": optim.state_dict(), "state": state})
                self.log_invocation(start_steps, state["steps"])  # rewritten with every checkpoint
        finally:
            bar.close()
            writer.close()
            if env is not None:
                env.close()
        finished = state["steps"] >= settings.steps
        val = None
        if finished and state["steps"] == start_steps and (out / "model.pt").exists() and (out / "val.json").exists():
            val = json.loads((out / "val.json").read_text())  # a rerun of a finished run: nothing new to measure
        elif finished:
            val = self.validate(online)
            self.write_model(online, net_kwargs, state, val)
        return {
            "module": "gcn",
            "finished": finished,
            "steps": state["steps"],
            "steps_this_run": state["steps"] - start_steps,
            "updates": state["updates"],
            "episodes": state["episodes"],
            "val": val,
            "checkpoint": str(self.checkpoint),
        }

    def validate(self, online) -> dict | None:
        """Objects found per 1,000 steps on val houses: the GCN (greedy) beside HTP-NearestFrontier with the same
        other modules (``settings.composition``), the same episodes and budget; written to ``val.json``."""
        settings = self.settings
        if settings.val_episodes <= 0:
            return None
        episodes = spread_episodes(settings.val, settings.val_episodes, settings.val_per_house)

        def gcn_agent():
            agent = HTPAgent(settings.agent_config(), seed=settings.seed)
            agent.scorer = GCNScorer(net=online.eval(), distance_weight=0.0, seed=settings.seed)
            return agent

        def nearest_agent():
            return HTPAgent(settings.agent_config(), seed=settings.seed)

        val = {
            "dataset": settings.val,
            "episode_ids": [e.episode_id for e in episodes],
            "episode_steps": settings.episode_steps,
            "gcn": finding_rate(gcn_agent, episodes, settings.episode_steps, settings.seed),
            "nearest_frontier": finding_rate(nearest_agent, episodes, settings.episode_steps, settings.seed),
        }
        (self.out / "val.json").write_text(json.dumps(val, indent=2) + "\n")
        return val

    def write_model(self, online, kwargs: dict, state: dict, val: dict | None) -> None:
        """The finished run's ``model.pt``: the network and its card (settings, counts, val figures, code)."""
        from policies.learned.store import pack, save

        path = self.out / "model.pt"
        card = {
            "settings": asdict(self.settings),
            "steps": state["steps"],
            "updates": state["updates"],
            "episodes": state["episodes"],
            "parameters": int(sum(p.numel() for p in online.parameters())),
            "val": val,
            "code": runs_code(jsonl(path.parent / "runs.jsonl")),
            "machine": card_machine(),
        }
        save(path, pack(self.name, online.cpu(), kwargs, card))

    def shippable(self, command: str) -> dict:
        """The finished run's ``model.pt`` (written when the run finished, with its val figures), its card
        completed with the training curve, the minutes of every invocation and the CPU inference time."""
        import torch

        from policies.learned.store import load, pack

        out = self.out
        model_path = out / "model.pt"
        if not model_path.exists():
            raise FileNotFoundError(
                f"{out} holds no finished gcn run (model.pt): run `mjhot train gcn` to the end first"
            )
        net, card = load(self.name, model_path)
        if not card.get("val"):
            raise ValueError(f"{model_path} has no val figures (the run had --val-episodes 0): rerun with val episodes")
        # CPU inference on a graph of HTP's size in a large house (40 nodes along a corridor, every
        # node-direction a frontier): one scorer call per exploring step.
        g = TopoGraph(num_objects=6, feature_dim=net.feature_dim, d=net.directions)
        for i in range(40):
            g.localise((2.5 * i, 0.0, 0.0), 10 * i)
        g.features[:] = np.random.default_rng(0).normal(size=g.features.shape)
        g.frontier_mask[:] = True
        g.representative[:] = g.node_xy[:, None, :] + 1.0
        torch.set_num_threads(1)
        times = []
        for _ in range(40):
            t0 = time.perf_counter()
            net.q_values(g, 400, 2500, (50.0, 1.0, 0.0))
            times.append(time.perf_counter() - t0)
        card.update(
            command=command,
            train_curve=jsonl(out / "train.jsonl"),
            runs=jsonl(out / "runs.jsonl"),
            minutes=minutes(out),
            cpu_inference_ms=round(float(np.median(times[5:])) * 1e3, 3),
            graph_nodes=g.num_nodes,
        )
        kwargs = {"feature_dim": net.feature_dim, "directions": net.directions, "hidden": net.hidden}
        kwargs["distances"] = net.distances
        return pack(self.name, net, kwargs, card)

    def card_lines(self, card: dict, checkpoint: Path, curve: Path) -> list[str]:
        """The card of the GCN exploration scorer, its training curve beside it."""
        train = card["train_curve"]
        window = 20
        steps = [r["steps"] for r in train]
        series = {
            f"train: share of the K + 2 objects found (mean of {window} episodes)": _moving_mean(
                [r["found"] / r["objects"] for r in train], window
            ),
            f"train return (mean of {window} episodes)": _moving_mean([r["return"] for r in train], window),
        }
        with_loss = [r for r in train if r["loss"] is not None]
        xs = {k: steps for k in series}
        if with_loss:
            series["TD loss (mean of 20 episodes)"] = _moving_mean([r["loss"] for r in with_loss], window)
            xs["TD loss (mean of 20 episodes)"] = [r["steps"] for r in with_loss]
        plot_curves(series, curve, xs=xs, x_label=f"env steps 0 .. {card['steps']:,}")
        s, code, val, runs = card["settings"], card.get("code", {}), card["val"], card.get("runs", [])
        lines = [
            *self.card_header('The GCN exploration scorer (`scorer="gcn"`, HTP-GCN)', card, checkpoint),
            f"- CPU inference: {card['cpu_inference_ms']} ms per scorer call on a {card['graph_nodes']}-node graph "
            "(one thread)",
            f"- Training: Q-learning in HTP ({_gcn_actor(s)}), "
            f"{card['steps']:,} env steps, {card['updates']:,} updates of {s['batch']} graphs, {card['episodes']} "
            f"episodes of at most {s['episode_steps']} steps from `{s['dataset']}`; a decision every "
            f"{s['decide_every']} exploring steps"
            f"{', each held until the next' if s.get('held_decisions') else ''}, gamma {s['gamma']} per decision, "
            f"replay {s['buffer']:,}, target "
            f"network every {s['target_every']} updates, lr {s['lr']}, epsilon {s['epsilon_start']} -> "
            f"{s['epsilon_end']} over {s['epsilon_steps']:,} steps; reward +{s['found_bonus']} per object newly in "
            f"view within 5 m, +{s['success_bonus']} when all K + 2 are found, {s['slack']} a step; "
            f"{card['minutes']} minutes over {len(runs)} invocation(s) on "
            f"{', '.join(sorted({r['device'] for r in runs})) or '?'}",
            f"- Machine: {card.get('machine', {}).get('machine')}; code: {code_text(code)}",
            "",
            "## Quality on val",
            "",
            f"Objects (of the K + 2: targets, container, goal) first seen in view within 5 m, per 1,000 steps, on "
            f"{val['gcn']['episodes']} episodes of `{val['dataset']}` (the first {s['val_per_house']} of each of "
            f"{s['val_episodes']} houses, small to large), each cut at {val['episode_steps']} steps or when all are "
            "found; the same episodes, seeds and modules with the nearest-frontier scorer beside it:",
            "",
            "| scorer | episodes | steps | objects found | found per 1,000 steps | all found |",
            "|---|---|---|---|---|---|",
            *[
                f"| {who} | {r['episodes']} | {r['steps']:,} | {r['found']} | {r['found_per_1000_steps']:.2f} "
                f"| {r['all_found']} |"
                for who, r in (("GCN (greedy)", val["gcn"]), ("nearest frontier", val["nearest_frontier"]))
            ],
            "",
            "## Training curve",
            "",
            f"![training curve]({curve.name})",
        ]
        lines[5] += f": three GCNConv layers of {s['hidden']} and a two-layer head, one Q-value per node-direction"
        return lines
