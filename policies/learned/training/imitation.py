"""Imitation before PPO for `mjhot train objectnav`: DAgger (Ross et al., 2011) from a geodesic expert.

PPO from SB3's initialisation learns object navigation slowly at a CPU budget (half the val starts after
300k env steps here), because the success bonus is rare until the policy already heads for the object. A
policy that first imitates an expert starts PPO where the reward is dense. The expert is privileged and used
in training houses only: it reads the task's geodesic field to the object (the one eq. (2)'s progress term
uses) and the robot's true pose, and picks the move that heads down the field (`expert_move`). It never runs
at evaluation time.

DAgger: round 0 drives the expert and records (observation, expert move); each later round drives a mixture
(the expert's move with probability ``beta``, else the learner's sampled move, ``beta`` halving per round),
still labels every frame with the expert's move, adds the frames to the data of all rounds before, and
trains the policy on all of it: cross-entropy of the policy's action distribution against the expert's move,
and the value head against the discounted return of eq. (2) the rollout received (so the critic PPO starts
from is not random: a random critic's advantages would undo the imitation in PPO's first updates).

A recurrent policy (RecurrentPPO's LSTM policy) carries its state through a round's episodes while it
collects, whoever drives, and is fitted on stretches of ``sequence`` consecutive frames of one env (its state
reset where an episode starts, and at the start of each stretch), so it learns from what it saw before a frame,
not the frame alone: out of sight of the object, which way the expert goes depends on the map, and one frame
does not tell it.

Resumable: each round's frames (``imitation/round_<i>.npz``) and the policy after it (``imitation/policy.pt``)
are written before the next round starts; ``imitation.jsonl`` holds one row per round (frames, beta, loss,
agreement with the expert, val success). A rerun picks up after the last finished round.
"""

from __future__ import annotations

import json
import math
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

from mjhot.geodesic import GeodesicField
from planners.follower import FORWARD, TURN_LEFT, TURN_RIGHT
from policies.learned.safe import read_npz, read_torch
from policies.learned.training.base import invocation_code

if TYPE_CHECKING:
    import torch

EXPERT_KEY = "expert_action"
FOLDER = "imitation"
ROWS = "imitation.jsonl"


def expert_move(
    field: GeodesicField, pose: tuple[float, float, float], turn_rad: float, horizon_m: float = 0.75
) -> int:
    """The move that heads down ``field`` (geodesic metres to the object) from ``pose`` (x, y, yaw).

    The candidate headings are the ones the robot's turns reach (yaw + k x turn); along each, the ray up to
    ``horizon_m`` must stay in reachable space (sampled every 5 cm), and the heading whose ray end is nearest
    the object by the field wins (ties to the smaller turn, then to the left). Straight ahead is FORWARD, a
    heading to the left TURN_LEFT, else TURN_RIGHT. Where no ray is free (the base pressed against a wall,
    its own cell inside the inflated obstacles), the ray ends are compared by the nearest reachable cell."""
    x, y, yaw = (float(v) for v in pose)
    n = max(int(round(2 * math.pi / turn_rad)), 1)
    ks = np.array(sorted(range(-(n // 2) + (1 - n % 2), n // 2 + 1), key=lambda k: (abs(k), -k)))
    headings = yaw + ks * turn_rad
    s = np.arange(0.05, horizon_m + 1e-9, 0.05)
    pts = np.stack([x + np.cos(headings)[:, None] * s, y + np.sin(headings)[:, None] * s], axis=-1)
    d = np.asarray(field.at(pts))  # (headings, samples)
    free = np.isfinite(d).all(axis=1)
    if free.any():
        value = np.where(free, d[:, -1], np.inf)
    else:
        value = np.array([field.at_nearest((float(p[0]), float(p[1]))) for p in pts[:, -1]])
    k = int(ks[int(np.argmin(value))])  # argmin keeps the first of ties: ks is in preference order
    return FORWARD if k == 0 else TURN_LEFT if k > 0 else TURN_RIGHT


class ExpertLabels(gym.Wrapper):
    """Adds the expert's move for the current state (`expert_move`) to the info of every reset and step of
    an ObjectNav Gymnasium env (`mjhot.gym.DmEnvToGym` over ObjectNav, one house or several), while
    ``labelling`` (the trainer turns it off for PPO, which reads no label: a label costs about 4% of a step)."""

    labelling = True

    def _label(self, info: dict) -> dict:
        if not self.labelling:
            return info
        inner = self.env.unwrapped.dm_env
        task, physics = inner.task, inner.physics
        field = task.geodesics.field(task.episode.target_xy)
        pose = task.robot.true_pose(physics)
        info[EXPERT_KEY] = expert_move(field, pose, task.robot.drive_params.turn_rad)
        return info

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs, self._label(dict(info))

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, self._label(dict(info))


@dataclass(frozen=True)
class ImitationSettings:
    frames: int  # expert-labelled env steps over all rounds
    rounds: int = 4
    epochs: int = 3  # passes over all rounds' frames after each round
    batch: int = 256
    lr: float = 5e-4
    value_weight: float = 0.5
    sequence: int = 32  # frames per fitted stretch, for a recurrent policy (a batch holds batch // sequence)
    # Each fitted image moved by up to this many pixels (edges repeated; RGB and depth together, one offset per
    # stretch): without it the policy learnt its train frames and lost the expert on val (docs/design.md).
    shift: int = 4


def _round_frames(settings: ImitationSettings) -> list[int]:
    base = settings.frames // settings.rounds
    return [base + (1 if i < settings.frames % settings.rounds else 0) for i in range(settings.rounds)]


def _beta(round_index: int) -> float:
    return 0.5**round_index


def collect_round(
    model, vec_env, frames: int, beta: float, gamma: float, rng: np.random.Generator, progress=None
) -> dict:
    """Drive ``vec_env`` (SB3 VecEnv of `ExpertLabels` envs) for ``frames`` env steps with the expert's move
    (probability ``beta``) or the policy's sampled move, and return the observations, the expert's labels and
    the discounted returns of what was received (a trajectory cut at the end is summed as far as it went)."""
    import torch

    from policies.learned.networks.actors import is_recurrent, zero_state

    n = vec_env.num_envs
    policy = model.policy
    recurrent = is_recurrent(policy)
    state = zero_state(policy, n) if recurrent else None
    inner = vec_env.unwrapped  # the reset infos live on the innermost VecEnv, not on VecMonitor
    obs = vec_env.reset()
    labels = np.array([info[EXPERT_KEY] for info in inner.reset_infos], dtype=np.int64)
    keys = list(obs)
    steps = math.ceil(frames / n)
    store = {k: np.empty((steps, n, *obs[k].shape[1:]), dtype=obs[k].dtype) for k in keys}
    expert = np.empty((steps, n), dtype=np.int64)
    rewards = np.empty((steps, n), dtype=np.float32)
    dones = np.empty((steps, n), dtype=bool)
    starts = np.empty((steps, n), dtype=bool)
    start = np.ones(n, dtype=bool)
    successes = []
    for t in range(steps):
        for k in keys:
            store[k][t] = obs[k]
        expert[t], starts[t] = labels, start
        with torch.no_grad():
            tensors, _ = policy.obs_to_tensor(obs)
            if recurrent:  # the state follows every frame, whoever drives
                flags = torch.as_tensor(start, dtype=torch.float32, device=policy.device)
                dist, state = policy.get_distribution(tensors, state, flags)
            else:
                dist = policy.get_distribution(tensors)
            probs = dist.distribution.probs.cpu().numpy()
        sampled = np.array([rng.choice(p.size, p=p / p.sum()) for p in probs])
        actions = np.where(rng.random(n) < beta, labels, sampled)
        obs, reward, done, infos = vec_env.step(actions)
        rewards[t], dones[t] = reward, done
        start = np.asarray(done, dtype=bool)
        labels = np.empty(n, dtype=np.int64)
        for i, info in enumerate(infos):
            # A finished episode's next observation is the new episode's first: its label is the reset's.
            labels[i] = inner.reset_infos[i][EXPERT_KEY] if done[i] else info[EXPERT_KEY]
            if done[i]:
                successes.append(bool(info.get("success")))
        if progress is not None:
            progress.update(n)
    returns = np.zeros_like(rewards)
    running = np.zeros(n, dtype=np.float32)
    for t in range(steps - 1, -1, -1):
        running = rewards[t] + gamma * running * (~dones[t])
        returns[t] = running
    flat = {k: v.reshape(steps * n, *v.shape[2:])[:frames] for k, v in store.items()}
    return {
        "obs": flat,
        "expert": expert.reshape(-1)[:frames],
        "returns": returns.reshape(-1)[:frames],
        "start": starts.reshape(-1)[:frames],  # frame t * envs + i is env i's t-th
        "envs": n,
        "episodes": len(successes),
        "success": float(np.mean(successes)) if successes else float("nan"),
    }


def sequences(data: dict, length: int) -> np.ndarray:
    """(stretches, ``length``) frame indices into ``data`` (all rounds, `_concat`): consecutive frames of one
    env of one round (frame t * envs + i of a round is env i's t-th), the last incomplete stretch of each
    dropped."""
    out, offset = [], 0
    for frames, envs in zip(data["frames"], data["envs"], strict=True):
        for i in range(envs):
            stream = offset + np.arange(i, frames, envs)
            whole = len(stream) // length * length
            if whole:
                out.append(stream[:whole].reshape(-1, length))
        offset += frames
    return np.concatenate(out) if out else np.empty((0, length), dtype=np.int64)


def _units(data: dict, settings: ImitationSettings, recurrent: bool) -> tuple[np.ndarray, int]:
    """What `fit` shuffles, (units, frames a unit): stretches of ``settings.sequence`` frames for a recurrent
    policy, single frames otherwise; and how many units a mini-batch holds."""
    if recurrent:
        return sequences(data, settings.sequence), max(settings.batch // settings.sequence, 1)
    return np.arange(len(data["expert"]))[:, None], settings.batch


def fit_batches(data: dict, settings: ImitationSettings, recurrent: bool) -> int:
    """The mini-batches `fit` runs on ``data``, for its progress bar."""
    units, per = _units(data, settings, recurrent)
    return settings.epochs * math.ceil(len(units) / per)


IMAGE_KEYS = ("robot/rgb", "robot/depth")


def random_shift(images: torch.Tensor, offsets: torch.Tensor, pad: int) -> torch.Tensor:
    """``images`` (N, C, H, W) each moved by ``offsets`` (N, 2: rows, columns, in 0..2 ``pad``) within a border
    of ``pad`` repeated edge pixels (DrQ's random shift, Kostrikov et al. 2020), in the images' dtype."""
    import torch
    import torch.nn.functional as F

    n, c, h, w = images.shape
    padded = F.pad(images.float(), (pad, pad, pad, pad), mode="replicate")
    rows = offsets[:, 0, None] + torch.arange(h, device=images.device)
    cols = offsets[:, 1, None] + torch.arange(w, device=images.device)
    batch = torch.arange(n, device=images.device)[:, None, None, None]
    channel = torch.arange(c, device=images.device)[None, :, None, None]
    return padded[batch, channel, rows[:, None, :, None], cols[:, None, None, :]].to(images.dtype)


def _heads(policy, obs, starts, n_seq: int):
    """Action logits and values of ``policy`` on a batch of observations: one frame each for a feed-forward
    policy; for a recurrent one ``n_seq`` stretches laid end to end, each from a zero state and reset at its
    episode starts (what sb3-contrib's ``evaluate_actions`` does, returning the logits it does not)."""
    from policies.learned.networks.actors import is_recurrent, zero_state

    features = policy.extract_features(obs)
    if not is_recurrent(policy):
        latent_pi, latent_vf = policy.mlp_extractor(features)
        return policy.action_net(latent_pi), policy.value_net(latent_vf).flatten()
    pi_features, vf_features = (features, features) if policy.share_features_extractor else features
    zeros = zero_state(policy, n_seq)
    # `_process_sequence` is sb3-contrib's (pinned in constraints.txt): stretch-major frames, episode resets.
    latent_pi, _ = policy._process_sequence(pi_features, zeros, starts, policy.lstm_actor)
    if policy.lstm_critic is not None:
        latent_vf, _ = policy._process_sequence(vf_features, zeros, starts, policy.lstm_critic)
    elif policy.shared_lstm:
        latent_vf = latent_pi.detach()
    else:
        latent_vf = policy.critic(vf_features)
    logits = policy.action_net(policy.mlp_extractor.forward_actor(latent_pi))
    return logits, policy.value_net(policy.mlp_extractor.forward_critic(latent_vf)).flatten()


def fit(model, data: dict, settings: ImitationSettings, rng: np.random.Generator, progress=None) -> dict:
    """``settings.epochs`` passes of cross-entropy (policy vs the expert's move) plus ``value_weight`` x the
    value's squared error against the returns, over ``data`` (all rounds so far) in shuffled mini-batches:
    of frames for a feed-forward policy, of ``settings.sequence``-frame stretches (`sequences`) for a
    recurrent one; each image moved by up to ``settings.shift`` pixels (`random_shift`)."""
    import torch
    import torch.nn.functional as F

    from policies.learned.networks.actors import is_recurrent

    policy = model.policy
    recurrent = is_recurrent(policy)
    policy.set_training_mode(True)
    optimiser = torch.optim.Adam(policy.parameters(), lr=settings.lr)
    units, per = _units(data, settings, recurrent)
    losses, agree = [], []
    for _ in range(settings.epochs):
        order = rng.permutation(len(units))
        for lo in range(0, len(units), per):
            chosen = units[order[lo : lo + per]]
            idx = chosen.reshape(-1) if recurrent else np.sort(chosen.reshape(-1))
            obs, _ = policy.obs_to_tensor({k: v[idx] for k, v in data["obs"].items()})
            if settings.shift:  # one offset per unit (a frame, or a whole stretch), the same for RGB and depth
                offsets = rng.integers(0, 2 * settings.shift + 1, size=(len(chosen), 2))
                offsets = torch.as_tensor(np.repeat(offsets, chosen.shape[1], axis=0), device=policy.device)
                for k in IMAGE_KEYS:
                    obs[k] = random_shift(obs[k], offsets, settings.shift)
            target = torch.as_tensor(data["expert"][idx], device=policy.device)
            returns = torch.as_tensor(data["returns"][idx], device=policy.device)
            starts = None
            if recurrent:
                flags = data["start"][chosen].astype(np.float32)
                flags[:, 0] = 1.0  # each stretch starts from a zero state
                starts = torch.as_tensor(flags.reshape(-1), device=policy.device)
            logits, value = _heads(policy, obs, starts, len(chosen))
            ce = F.cross_entropy(logits, target)
            loss = ce + settings.value_weight * F.mse_loss(value, returns)
            optimiser.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(policy.parameters(), 0.5)
            optimiser.step()
            losses.append(ce.item())
            agree.append(float((logits.argmax(1) == target).float().mean()))
            if progress is not None:
                progress.update(1)
    policy.set_training_mode(False)
    tail = max(len(losses) // settings.epochs, 1)  # the last epoch
    return {"cross_entropy": float(np.mean(losses[-tail:])), "agreement": float(np.mean(agree[-tail:]))}


def _save_round(folder: Path, i: int, data: dict) -> None:
    tmp = folder / f"round_{i}.tmp.npz"
    np.savez_compressed(
        tmp,
        expert=data["expert"],
        returns=data["returns"],
        start=data["start"],
        envs=np.int64(data["envs"]),
        **{f"obs:{k}": v for k, v in data["obs"].items()},
    )
    tmp.replace(folder / f"round_{i}.npz")


def _load_round(folder: Path, i: int) -> dict:
    z = read_npz(folder / f"round_{i}.npz", "start the run over with --fresh")  # no pickled objects
    return {
        "expert": z["expert"],
        "returns": z["returns"],
        # Rounds saved before the recurrent fit (no stream layout) serve a feed-forward fit alone.
        "start": z["start"] if "start" in z else np.zeros(len(z["expert"]), dtype=bool),
        "envs": int(z["envs"]) if "envs" in z else 1,
        "obs": {k[4:]: v for k, v in z.items() if k.startswith("obs:")},
    }


def load_round_policy(folder: Path, device: Any = "cpu") -> dict:
    """The policy's state dict after the last finished round (``policy.pt``), as plain data (weights only)."""
    state = read_torch(Path(folder) / "policy.pt", "start the run over with --fresh", device, "round's policy")
    if not isinstance(state, dict):
        raise ValueError(f"{Path(folder) / 'policy.pt'} is no state dict: start the run over with --fresh")
    return state


def _concat(parts: list[dict]) -> dict:
    """All rounds' frames end to end; ``frames`` and ``envs`` per round say where each env's stream is."""
    return {
        "expert": np.concatenate([p["expert"] for p in parts]),
        "returns": np.concatenate([p["returns"] for p in parts]),
        "start": np.concatenate([p["start"] for p in parts]),
        "frames": [len(p["expert"]) for p in parts],
        "envs": [p["envs"] for p in parts],
        "obs": {k: np.concatenate([p["obs"][k] for p in parts]) for k in parts[0]["obs"]},
    }


@contextmanager
def collecting_threads():
    """One torch thread in the learner while the env workers step, every core again afterwards (as
    `policies.learned.training.sb3.phase_threads` does for PPO): two threads on two busy cores spin in the
    policy's forward passes while the workers wait (docs/design.md, "Imitation before PPO")."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)


def rows(out: Path) -> list[dict]:
    path = Path(out) / ROWS
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()] if path.exists() else []


def imitate(
    model, vec_env, settings: ImitationSettings, out: Path, gamma: float, seed: int, validate, progress: bool = True
) -> list[dict]:
    """Run (or resume) the DAgger rounds on ``model``'s policy in place; ``validate(model)`` gives the val
    row of each round. Returns the rows of ``imitation.jsonl``."""
    import torch

    from policies.learned.networks.actors import is_recurrent

    folder = Path(out) / FOLDER
    folder.mkdir(parents=True, exist_ok=True)
    done = rows(out)
    if done:
        model.policy.load_state_dict(load_round_policy(folder, model.policy.device))
    sizes = _round_frames(settings)
    parts = [_load_round(folder, i) for i in range(len(done))]
    for i in range(len(done), settings.rounds):
        t0 = time.monotonic()
        rng = np.random.default_rng([seed, i])
        beta = _beta(i)
        with (
            tqdm(
                total=sizes[i],
                desc=f"collect round {i + 1}/{settings.rounds} (beta {beta:g})",
                unit="step",
                disable=not progress,
            ) as bar,
            collecting_threads(),
        ):
            data = collect_round(model, vec_env, sizes[i], beta, gamma, rng, bar)
        _save_round(folder, i, data)
        parts.append({k: data[k] for k in ("obs", "expert", "returns", "start", "envs")})
        every = _concat(parts)
        batches = fit_batches(every, settings, is_recurrent(model.policy))
        with tqdm(
            total=batches, desc=f"imitate round {i + 1}/{settings.rounds}", unit="batch", disable=not progress
        ) as bar:
            fitted = fit(model, every, settings, rng, bar)
        torch.save(model.policy.state_dict(), folder / "policy.tmp.pt")
        (folder / "policy.tmp.pt").replace(folder / "policy.pt")
        row = {
            "round": i,
            "beta": beta,
            "frames": int(len(data["expert"])),
            "frames_in_all": int(len(every["expert"])),
            "rollout_episodes": data["episodes"],
            "rollout_success": data["success"],
            **fitted,
            "val": validate(model),
            "minutes": round((time.monotonic() - t0) / 60, 2),
            "code": invocation_code(),  # the invocation's, taken when its run opened (Trainer.train)
        }
        with (Path(out) / ROWS).open("a") as f:
            f.write(json.dumps(row) + "\n")
        done.append(row)
    return done
