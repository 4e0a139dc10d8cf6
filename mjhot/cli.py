"""The `mjhot` command line: render, view, house, generate, evaluate, bench, and the commands below."""

# Logic lives in the packages; this module only parses.

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path

from mjhot.house.appearance import VISUALS
from mjhot.house.spec import SIZE_CLASSES
from mjhot.robot.noise import SENSOR_PRESETS
from mjhot.tasks.rules import LINE_OF_SIGHT, REACH_RULES


def _integer(text: str, low: int, wants: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{wants}, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"{wants}, got {value}")
    return value


def _positive_int(text: str) -> int:
    return _integer(text, 1, "expected a positive integer")


def _count(text: str) -> int:
    return _integer(text, 0, "expected a number, 0 or more")


def _seed(text: str) -> int:
    return _integer(text, 0, "seed must be a non-negative integer")


def _add_house_args(p: argparse.ArgumentParser, default_size: str = "medium") -> None:
    p.add_argument("--seed", type=_seed, default=0, help="house seed (non-negative integer)")
    p.add_argument("--size", choices=sorted(SIZE_CLASSES), default=default_size, help="house size class")


def _add_camera_args(p: argparse.ArgumentParser) -> None:
    # Defaults stay None: CameraConfig is the camera's one home.
    p.add_argument("--width", type=_positive_int, default=None, help="camera width (px; default: CameraConfig's)")
    p.add_argument("--height", type=_positive_int, default=None, help="camera height (px; default: CameraConfig's)")
    p.add_argument("--fovy", type=float, default=None, help="vertical field of view (degrees; default: CameraConfig's)")


def _camera_fields(args: argparse.Namespace) -> dict:
    """The camera arguments given on the command line (CameraConfig fields)."""
    return {k: getattr(args, k) for k in ("width", "height", "fovy") if getattr(args, k) is not None}


def _camera(args: argparse.Namespace):
    from mjhot.robot import CameraConfig

    return CameraConfig(**_camera_fields(args))


def _cmd_render(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from mjhot.render.walk_video import render_walk

    summary = render_walk(
        args.out, seed=args.seed, size=args.size, steps=args.steps, camera=_camera(args), fps=args.fps
    )
    print(json.dumps(summary, indent=2))
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "glfw")
    from dm_control import viewer

    from mjhot.env import make_roam_env
    from mjhot.walk import RandomWalk

    env = make_roam_env(args.seed, args.size, camera=_camera(args), max_steps=args.steps)
    viewer.launch(env, policy=RandomWalk(args.seed) if not args.no_policy else None)
    return 0


def _cmd_house(args: argparse.Namespace) -> int:
    from mjhot.house import generate_house

    house = generate_house(args.seed, args.size)
    out = Path(args.out) if args.out else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / f"house_{args.size}_{args.seed}.xml").write_text(house.to_xml())
        import imageio.v2 as imageio

        from mjhot.render.topdown import TopDownMap

        imageio.imwrite(out / f"house_{args.size}_{args.seed}_map.png", TopDownMap(house).draw())
    print(json.dumps(house.summary(), indent=2))
    return 0


def _houses(text: str) -> int | dict[str, int]:
    """``--houses``: a positive number, or ``size=count`` pairs separated by commas."""
    if "=" not in text:
        return _positive_int(text)
    out: dict[str, int] = {}
    for part in text.split(","):
        size, _, count = part.partition("=")
        if size not in SIZE_CLASSES:
            raise argparse.ArgumentTypeError(f"unknown size class {size!r} in --houses: use {', '.join(SIZE_CLASSES)}")
        out[size] = _positive_int(count)
    return out


def _cmd_generate(args: argparse.Namespace) -> int:
    from mjhot.episodes.dataset import DATA_DIR, SHIPPED, generate_dataset, generate_shipped

    command = shlex.join(["mjhot", *args.argv])
    if args.shipped:
        for name in SHIPPED:
            ds = generate_shipped(name, k=args.k, workers=args.workers, command=command)
            path = ds.save(DATA_DIR / f"{name}.json.gz")
            print(f"{name}: {len(ds)} episodes -> {path}")
        return 0
    if not args.out:
        raise ValueError("--out is required (or pass --shipped to rebuild the datasets shipped in mjhot/data)")
    name = args.name or Path(args.out).name.split(".")[0]
    houses = args.houses
    sizes = list(houses) if isinstance(houses, dict) else args.sizes
    ds = generate_dataset(
        name,
        args.split,
        args.level,
        sizes,
        houses,
        args.episodes_per_house,
        k=args.k,
        workers=args.workers,
        first_house=args.first_house,
        command=command,
        distractors=args.distractors,
        hue_distance=args.hue_distance,
    )
    path = ds.save(args.out)
    print(
        json.dumps(
            {
                "name": name,
                "episodes": len(ds),
                "out": str(path),
                "split": args.split,
                "level": args.level,
                "sizes": list(args.sizes),
                "k": args.k,
            },
            indent=2,
        )
    )
    return 0


# `mjhot evaluate`'s options of one task only: dest -> the task that takes it (checked against the defaults
# the parser records, so a given option the task would ignore is refused instead).
LONGHOT_ONLY = ("dataset", "episodes", "stride", "video", "config", "wrong_pickup_terminates", "reach", "visuals")
LONGHOT_ONLY += ("no_distractors", "sensors", "no_fingerprint", "width", "height", "fovy")
POINTNAV_ONLY = ("modes", "medium_seeds", "large_seeds", "episodes_per_house", "episode_seed", "planner")
TASK_ONLY = {**dict.fromkeys(LONGHOT_ONLY, "longhot"), **dict.fromkeys(POINTNAV_ONLY, "pointnav")}


def _refuse_other_tasks_options(args: argparse.Namespace) -> None:
    given = [k for k, task in TASK_ONLY.items() if task != args.task and getattr(args, k) != args.defaults[k]]
    if given:
        flags = ", ".join("--" + k.replace("_", "-") for k in given)
        other = "PointNav (--task pointnav)" if args.task == "longhot" else "Long-HOT (--task longhot, the default)"
        raise ValueError(f"{flags}: options of {other}, not of --task {args.task}; see mjhot evaluate --help")


def _config_file(name: str) -> dict:
    """``--config FILE.json``: the JSON object the file holds."""
    path = Path(name)
    if not path.is_file():
        raise FileNotFoundError(f"--config {name}: no such file (a JSON agent configuration)")
    try:
        content = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"--config {name}: not JSON ({e}); fix the file or pass a preset name") from None
    if not isinstance(content, dict):
        raise ValueError(
            f"--config {name}: expected a JSON object of the agent's settings, got {type(content).__name__}"
        )
    return content


def _cmd_evaluate(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    _refuse_other_tasks_options(args)
    if args.task == "pointnav":
        return _cmd_evaluate_pointnav(args)
    args.agent = args.agent or "oracle"
    args.out = args.out or "runs/eval"
    from mjhot.evaluate import evaluate, markdown_table
    from mjhot.tasks.longhot import LongHOTConfig

    # LongHOTConfig holds the defaults of T and the reach rule: pass only what was given.
    given = {k: v for k, v in (("max_steps", args.max_steps), ("reach", args.reach), ("visuals", args.visuals)) if v}
    if args.no_distractors:
        given["distractors"] = False
    config = LongHOTConfig(wrong_pickup_terminates=args.wrong_pickup_terminates, reward_shaping=False, **given)
    try:
        agent_kwargs = json.loads(args.agent_kwargs) if args.agent_kwargs else {}
    except json.JSONDecodeError as e:
        raise ValueError(f"--agent-kwargs is not JSON ({e}): pass an object such as '{{\"seed\": 1}}'") from None
    if not isinstance(agent_kwargs, dict):
        raise ValueError(f"--agent-kwargs must be a JSON object, got {args.agent_kwargs!r}")
    if args.config:
        # A file's content, not its path: the run's manifest keeps what the agent ran with, and a resume after
        # the file was edited is refused (mjhot.evaluate). A preset name stays a name, which the agent checks.
        agent_kwargs["config"] = _config_file(args.config) if Path(args.config).suffix == ".json" else args.config
    summary = evaluate(
        args.agent,
        args.dataset,
        args.out,
        episodes=args.episodes,
        stride=args.stride,
        workers=args.workers,
        video=args.video,
        agent_kwargs=agent_kwargs,
        config=config,
        camera=_camera_fields(args),
        sensors=args.sensors,
        command=shlex.join(["mjhot", *args.argv]),
        fingerprint=not args.no_fingerprint,
    )
    print(markdown_table(summary["title"], summary))
    if summary["resumed"]:
        print(f"resumed: some episodes come from an earlier run into {args.out} (same settings and code)")
    print(f"results: {Path(args.out) / 'results.jsonl'}; tables: summary.md / summary.csv / summary.json")
    return 0


def _cmd_evaluate_pointnav(args: argparse.Namespace) -> int:
    from mjhot.pointnav_eval import AGENT, DEFAULT_HOUSES, EPISODES_PER_HOUSE, MODES, evaluate_pointnav

    agent_kwargs = json.loads(args.agent_kwargs) if args.agent_kwargs else {}
    if not isinstance(agent_kwargs, dict):
        raise ValueError(f"--agent-kwargs must be a JSON object, got {args.agent_kwargs!r}")
    seeds = {
        size: given if given is not None else [s for c, s in DEFAULT_HOUSES if c == size]
        for size, given in (("medium", args.medium_seeds), ("large", args.large_seeds))
    }
    result = evaluate_pointnav(
        args.agent or AGENT,
        modes=args.modes or list(MODES),
        houses=[(size, s) for size in ("medium", "large") for s in seeds[size]],
        episodes_per_house=args.episodes_per_house or EPISODES_PER_HOUSE,  # a positive integer when given
        episode_seed=args.episode_seed or 0,
        planner=args.planner or "astar",
        max_steps=args.max_steps,
        workers=args.workers,
        agent_kwargs=agent_kwargs,
        command=shlex.join(["mjhot", *args.argv]),
    )
    print(result["table_markdown"])
    print(f"\n{len(result['episodes'])} episodes in {result['wall_s']:.0f} s on {args.workers} worker(s)")
    out = Path(args.out or "runs/pointnav.json")
    out = out if out.suffix == ".json" else out / "pointnav.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


BENCH_GROUP = "mjhot.benchmarks"


def _plugin_benchmarks() -> dict[str, str]:
    from importlib.metadata import entry_points

    return {ep.name: ep.value for ep in entry_points(group=BENCH_GROUP)}


def _plugin_benchmark(name: str, options: dict | None = None) -> dict:
    """Benchmarks other packages register (e.g. `planners`), found by name, not imported by mjhot; ``options``
    (the command line's, e.g. ``agents``) go to the ones whose function takes them."""
    import inspect
    from importlib.metadata import entry_points

    found = [ep for ep in entry_points(group=BENCH_GROUP) if ep.name == name]
    if not found:
        raise ValueError(f"unknown benchmark {name!r}: accepted are world, task, {', '.join(_plugin_benchmarks())}")
    run = found[0].load()
    options = dict(options or {})
    taken = inspect.signature(run).parameters
    refused = [k for k in options if k not in taken]
    if refused:
        flags = ", ".join("--" + k.rstrip("s") for k in refused)
        raise ValueError(f"benchmark {name!r} takes no {flags}")
    from mjhot.bench.common import machine_info

    return {"benchmark": name, **machine_info(), **run(**options)}


def _cmd_bench(args: argparse.Namespace) -> int:
    from mjhot.bench.common import print_json

    os.environ.setdefault("MUJOCO_GL", "egl")
    if args.agent and args.what in ("world", "task"):
        raise ValueError(f"benchmark {args.what!r} takes no --agent")
    if args.what == "world":
        from mjhot.bench.world import run_world_benchmark, validate_houses

        if args.validate:
            result = validate_houses(args.validate, sizes=args.sizes, workers=args.workers)
        else:
            result = run_world_benchmark(repeats=args.repeats, seed=args.seed)
    elif args.what == "task":
        from mjhot.bench.task import run_task_benchmark

        result = run_task_benchmark(repeats=args.repeats, workers=min(args.workers, 2))
    else:
        result = _plugin_benchmark(args.what, {"agents": args.agent} if args.agent else None)
    result["command"] = shlex.join(["mjhot", *args.argv])
    print_json(result, args.out)
    return 0


COMMAND_GROUP = "mjhot.commands"


def _plugin_commands() -> dict:
    """Commands other packages register (``policies``: collect, train), as entry points ``main(argv) -> int``;
    mjhot finds them by name and never imports them itself."""
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=COMMAND_GROUP)}


_PLUGIN_HELP = {
    "calibrate": "fit HTP's colour thresholds on train frames, check them on val frames (--behaviour: T_p too)",
    "diagnose": "where an HTP run's failed episodes spend their steps, and the first cause of each failure",
    "collect": "frames with perception labels from exploring agents in train/val houses (for learned modules)",
    "train": "train one of HTP's learned modules from collected frames (resumes from its checkpoint)",
    "report": "write the README's and docs/results.md's tables from their JSONs, or --check that they are current",
}


# mjhot's own commands that parse their own arguments: name -> (module, help).
OWN_PARSERS = {
    "compare": ("mjhot.compare", "runs over the same episodes side by side: intervals, sign test, SPL difference"),
    "failures": (
        "mjhot.failures",
        "videos of a run's typical failures, rerun with the recorder, and strips for the docs",
    ),
    "media": ("mjhot.media", "the docs' pictures of the world (frames, maps, HTP's view) and of G_ref per episode set"),
    "recompute": ("mjhot.recompute", "a run's metrics recomputed from its results.jsonl alone; --check its summary"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mjhot", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    for name in sorted(_plugin_commands()):
        sub.add_parser(name, help=_PLUGIN_HELP.get(name, f"registered by {COMMAND_GROUP}"), add_help=False)

    # Commands with their own parsers, handed their arguments whole (main).
    for name, (_, text) in OWN_PARSERS.items():
        sub.add_parser(name, help=text, add_help=False)

    p = sub.add_parser("render", help="headless video of a random walk: rgb, depth and the top-down map")
    _add_house_args(p)
    _add_camera_args(p)
    p.add_argument("--steps", type=_positive_int, default=200, help="number of moves")
    p.add_argument("--fps", type=float, default=10.0)
    p.add_argument("--out", default="walk.mp4", help="output MP4 path")
    p.set_defaults(func=_cmd_render)

    p = sub.add_parser("view", help="open the dm_control viewer on a house with a wandering robot")
    _add_house_args(p)
    _add_camera_args(p)
    p.add_argument("--steps", type=_positive_int, default=100000)
    p.add_argument("--no-policy", action="store_true", help="start without the random walk")
    p.set_defaults(func=_cmd_view)

    p = sub.add_parser("house", help="generate one house: print its summary, optionally save MJCF and map")
    _add_house_args(p)
    p.add_argument("--out", default=None, help="folder for the MJCF and the top-down map PNG")
    p.set_defaults(func=_cmd_house)

    p = sub.add_parser("generate", help="sample episode datasets (levels of Table 1, disjoint splits)")
    p.add_argument("--out", default=None, help="output .json.gz")
    p.add_argument("--name", default=None)
    p.add_argument("--split", choices=["train", "val", "test"], default="train")
    p.add_argument("--level", choices=["default", "hard", "harder"], default="default")
    p.add_argument("--sizes", nargs="+", choices=sorted(SIZE_CLASSES), default=["small", "medium", "large"])
    p.add_argument(
        "--houses",
        type=_houses,
        default=10,
        help="houses per size class: a number for each of --sizes, or counts per class such as "
        "small=7,medium=7,large=6 (then --sizes is not needed)",
    )
    p.add_argument("--episodes-per-house", type=_positive_int, default=10)
    p.add_argument("--first-house", type=_seed, default=0, help="index of the first house within the split")
    p.add_argument("--k", type=int, default=4, help="target objects per episode (1..8)")
    p.add_argument("--workers", type=_positive_int, default=max(1, (os.cpu_count() or 1)))
    p.add_argument("--distractors", type=int, default=0, help="distractor props per episode (0..32)")
    p.add_argument(
        "--hue-distance", type=float, default=20.0, help="degrees between a distractor's hue and the target palette"
    )
    p.add_argument("--shipped", action="store_true", help="rebuild the small datasets shipped in mjhot/data")
    p.set_defaults(func=_cmd_generate)

    p = sub.add_parser(
        "evaluate",
        help="run an agent over a dataset: paper-style table, resumable JSONL (or --task pointnav)",
        description="Run an agent over a Long-HOT dataset's episodes (the default task): the paper-style table, a "
        "resumable per-episode JSONL, optional videos. --task pointnav instead runs a PointNav agent in both its "
        "modes (ground-truth map, mapping) on sampled episodes of medium and large houses and writes one JSON.",
    )
    p.add_argument(
        "--task",
        choices=("longhot", "pointnav"),
        default="longhot",
        help="longhot (the default): the benchmark; pointnav: point-goal navigation (mjhot.pointnav_eval)",
    )
    p.add_argument(
        "--agent",
        default=None,
        help="a registered agent name or package.module:Class (default: oracle; pointnav with --task pointnav)",
    )
    p.add_argument("--agent-kwargs", default=None, help="JSON object of constructor arguments")
    p.add_argument(
        "--config", default=None, help="the agent's configuration: a .json file or a preset name (e.g. htp presets)"
    )
    p.add_argument("--dataset", default="standard", help="a shipped dataset name or a .json.gz path")
    p.add_argument("--episodes", type=_positive_int, default=None, help="the first N episodes (default: all)")
    p.add_argument(
        "--stride",
        type=_positive_int,
        default=1,
        help="every S-th of those episodes (datasets are grouped by house: an even sample over the houses)",
    )
    p.add_argument("--workers", type=_positive_int, default=max(1, (os.cpu_count() or 1)))
    p.add_argument(
        "--out",
        default=None,
        help="output folder (default runs/eval; a rerun with the same folder resumes); with --task pointnav the JSON "
        "to write (a .json path, or a folder for OUT/pointnav.json; default runs/pointnav.json)",
    )
    p.add_argument("--video", type=_count, default=0, metavar="N", help="save videos of the first N episodes")
    p.add_argument("--wrong-pickup-terminates", action="store_true", help="appendix A.2's early termination")
    p.add_argument(
        "--reach",
        choices=REACH_RULES,
        default=None,
        help=f"PICKUP/DROP reach: {LINE_OF_SIGHT} (the default: within R and in sight from the camera height) "
        "or distance (the paper's plain rule)",
    )
    p.add_argument(
        "--visuals",
        choices=VISUALS,
        default=None,
        help="the houses' look: realistic (the default: textures, per-room light; mjhot.house.appearance) or flat "
        "(one material set, glowing props: faster)",
    )
    p.add_argument(
        "--no-distractors",
        action="store_true",
        help="the same episodes without their distractors (the near-palette props a dataset places)",
    )
    p.add_argument(
        "--max-steps",
        type=_positive_int,
        default=None,
        help="episode step limit T (default: the task's, LongHOTConfig.max_steps)",
    )
    p.add_argument(
        "--sensors",
        choices=sorted(SENSOR_PRESETS),
        default="paper",
        help="noise preset of the robot's depth, odometry and moves: paper (noiseless, as in the paper) or noisy "
        "(literature values, docs/design.md); recorded in the results",
    )
    p.add_argument(
        "--no-fingerprint",
        action="store_true",
        help="skip the behaviour fingerprint the summary records (a few seconds: the agent on a fixed probe, which "
        "mjhot report --check compares with what the agent does now)",
    )
    _add_camera_args(p)
    g = p.add_argument_group("PointNav (--task pointnav)")
    g.add_argument("--modes", nargs="+", choices=("ground_truth", "mapping"), default=None, help="default: both")
    g.add_argument("--medium-seeds", type=_seed, nargs="*", default=None, help="medium houses (default: 0 1 2 3 4)")
    g.add_argument("--large-seeds", type=_seed, nargs="*", default=None, help="large houses (default: 0 1 2 3 4)")
    g.add_argument("--episodes-per-house", type=_positive_int, default=None, help="episodes sampled per house (10)")
    g.add_argument("--episode-seed", type=_seed, default=None, help="the episodes' sampling seed (0)")
    g.add_argument("--planner", choices=("astar", "ompl"), default=None, help="the agent's planner (astar)")
    p.set_defaults(func=_cmd_evaluate, defaults={k: p.get_default(k) for k in TASK_ONLY})

    p = sub.add_parser("bench", help="benchmarks printed as JSON, beside the raw MuJoCo cost of the same work")
    p.add_argument("what", help=f"one of: {', '.join(['world', 'task', *sorted(_plugin_benchmarks())])}")
    p.add_argument("--repeats", type=_positive_int, default=5)
    p.add_argument("--seed", type=_seed, default=0)
    p.add_argument(
        "--validate",
        type=_positive_int,
        default=None,
        metavar="N",
        help="instead: generate and check N houses per size class",
    )
    p.add_argument("--sizes", nargs="+", choices=sorted(SIZE_CLASSES), default=sorted(SIZE_CLASSES))
    p.add_argument("--workers", type=_positive_int, default=max(1, (os.cpu_count() or 1)))
    p.add_argument(
        "--agent",
        action="append",
        default=None,
        help="htp: time this registered HTP variant (repeatable; default: htp-nearest and the paper's three)",
    )
    p.add_argument("--out", default=None, help="also write the JSON here")
    p.set_defaults(func=_cmd_bench)
    return parser


# What a command's user errors raise: a bad value or type, a missing or unreadable file or folder (OSError), a
# missing key, a refused state (RuntimeError: a run folder in use, a renderer that cannot start). Each becomes
# one line and exit status 2; MJHOT_DEBUG=1 shows the traceback instead (for an error that is mjhot's own bug).
USER_ERRORS = (ValueError, TypeError, OSError, KeyError, RuntimeError)


def one_line(e: BaseException) -> str:
    """An exception's message on one line, with what a bare message leaves out (a KeyError's is the key)."""
    if isinstance(e, KeyError):
        text = f"missing key {e.args[0]!r}" if len(e.args) == 1 else str(e)
    elif isinstance(e, OSError) and e.strerror and e.filename is not None:
        text = f"{e.filename}: {e.strerror}"
    else:
        text = str(e) or type(e).__name__
    return " ".join(part.strip() for part in text.splitlines() if part.strip())


def _run(command: str, call) -> int:
    try:
        return int(call() or 0)
    except USER_ERRORS as e:
        if os.environ.get("MJHOT_DEBUG"):
            raise
        print(f"mjhot {command}: error: {one_line(e)} (set MJHOT_DEBUG=1 for the traceback)", file=sys.stderr)
        return 2


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    plugins = _plugin_commands()
    if argv and argv[0] in OWN_PARSERS:
        import importlib

        return _run(argv[0], lambda: importlib.import_module(OWN_PARSERS[argv[0]][0]).main(argv[1:]))
    if argv and argv[0] in plugins:
        return _run(argv[0], lambda: plugins[argv[0]].load()(argv[1:]))
    args = build_parser().parse_args(argv)
    args.argv = argv
    return _run(args.command, lambda: args.func(args))


if __name__ == "__main__":
    sys.exit(main())
