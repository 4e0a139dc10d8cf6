"""The props' colours: the target palette, the container's yellow and the goal's green.

Data only, so what paints or detects by colour (distractors, videos, perception) has them without the
simulator; the props themselves are `mjhot.props`.
"""

# Saturated hues at least 30 degrees apart, none near the container's yellow or the goal's green, and none
# among the furniture materials, so colour alone tells a target apart (HTP segments by colour).
TARGET_PALETTE: tuple[tuple[str, tuple[float, float, float]], ...] = (
    ("red", (0.9, 0.05, 0.05)),
    ("blue", (0.1, 0.2, 0.95)),
    ("orange", (1.0, 0.5, 0.0)),
    ("violet", (0.55, 0.1, 0.9)),
    ("cyan", (0.0, 0.85, 0.9)),
    ("magenta", (0.95, 0.05, 0.75)),
    ("azure", (0.1, 0.55, 1.0)),
    ("rose", (1.0, 0.35, 0.5)),
)
CONTAINER_RGB = (1.0, 0.85, 0.0)
GOAL_RGB = (0.1, 0.8, 0.15)
