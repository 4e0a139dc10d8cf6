"""The object memory: a failed pick/drop clears its view, and with ``retry_after`` the object's views from
that node are ignored for a while (the learned closeness's phantoms), while the current view still counts."""

import numpy as np
import pytest

from policies.htp.graph import TopoGraph
from policies.htp.memory import GraphMemory

from .contexts import K, make_ctx


def _graph() -> TopoGraph:
    return TopoGraph(num_objects=K + 2, feature_dim=4)


def _seen(memory: GraphMemory, graph: TopoGraph, t: int, score: float = 0.5):
    closeness = np.zeros(K + 2)
    closeness[1] = score
    ctx = make_ctx(graph, (0.0, 0.0, 0.0), t, closeness=closeness)
    memory.store(ctx, ctx.closeness, None)
    return ctx


@pytest.mark.parametrize("retry_after", [0, 50])
def test_a_failed_view_is_cleared_and_ignored_from_that_node_for_retry_after_steps(retry_after) -> None:
    graph, memory = _graph(), GraphMemory(retry_after=retry_after)
    ctx = _seen(memory, graph, t=0)
    i, j, score = graph.best_closeness(1)
    assert score == pytest.approx(0.5)
    memory.forget_view(ctx, 1, (i, j))
    assert graph.closeness[i, :, 1].max() == 0.0
    again = _seen(memory, graph, t=1)
    assert again.closeness[1] == pytest.approx(0.5)  # the view itself is untouched (PICKUP reads it)
    assert graph.closeness[i, :, 1].max() == pytest.approx(0.0 if retry_after else 0.5)
    _seen(memory, graph, t=1 + retry_after)
    assert graph.closeness[i, :, 1].max() == pytest.approx(0.5)
    memory.reset()
    assert not memory._ignored_until


def test_retry_after_must_not_be_negative() -> None:
    with pytest.raises(ValueError, match="retry_after must be >= 0"):
        GraphMemory(retry_after=-1)
