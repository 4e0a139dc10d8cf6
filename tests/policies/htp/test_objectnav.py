"""The servo object navigation: turn toward the target's segment, step forward when it is centred -- and
when a turn would only undo the last one (a target a little over half a TURN off either heading), rather than
turn back and forth for ever, as it did in front of a container at +15.6 / -15.3 degrees."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mjhot.robot import CameraConfig
from policies.htp.graph import TopoGraph
from policies.htp.modules import FORWARD, TURN_LEFT, TURN_RIGHT
from policies.htp.objectnav import ServoObjectNav
from policies.htp.perception import ColourSegmenter, Detection
from tests.policies.htp.contexts import K, make_ctx


def _ctx(t: int, bearing_deg: float):
    graph = TopoGraph(num_objects=K + 2, feature_dim=1)
    ctx = make_ctx(graph, (0.0, 0.0, 0.0), t)
    cam = CameraConfig()
    a = math.radians(bearing_deg)
    det = Detection(pixels=900, distance=0.35, xy=(0.35 * math.cos(a), 0.35 * math.sin(a)), bearing=a, column=128.0)
    return dataclasses.replace(
        ctx,
        depth=np.full((cam.height, cam.width), np.inf, np.float32),  # nothing in the way
        labels=np.full((cam.height, cam.width), -1),
        segmenter=ColourSegmenter(K, cam),
        detections={K: det},
    )


def test_a_turn_that_would_undo_the_last_one_becomes_a_step_forward() -> None:
    nav = ServoObjectNav()
    assert nav.act(_ctx(0, 15.6), K) == TURN_LEFT
    assert nav.act(_ctx(1, -15.3), K) == FORWARD  # turning right would bring it back to +15.6
    assert nav.act(_ctx(2, -15.3), K) == TURN_RIGHT  # a fresh start: centre it again


def test_turns_in_one_direction_go_on_until_the_target_is_centred() -> None:
    nav = ServoObjectNav()
    assert [nav.act(_ctx(t, b), K) for t, b in enumerate((-80.0, -50.0, -20.0, 5.0))] == [
        TURN_RIGHT,
        TURN_RIGHT,
        TURN_RIGHT,
        FORWARD,
    ]
    # A target that jumped far to the other side is turned to, not stepped toward.
    nav = ServoObjectNav()
    assert nav.act(_ctx(0, 20.0), K) == TURN_LEFT
    assert nav.act(_ctx(1, -60.0), K) == TURN_RIGHT
