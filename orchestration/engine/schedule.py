"""When and in which order the components step: the time grid, the stepping order
from the connection graph, and where each component's outputs sit in the vector of
latest outputs."""
from __future__ import annotations

from typing import Mapping, Sequence

from subjugator.ssp import Connection


def communication_points(start: float, step: float, steps: int) -> list[float]:
    """t_0 .. t_steps on an integer nanosecond grid, as libcosim counts time.

    k * h in floating point drifts by an ulp here and there, so that
    t_k + h != t_k+1; counting nanoseconds makes every step end exactly where
    the next begins, and makes this master and libcosim call the FMUs with
    the same times, bit for bit.
    """
    tick = round(step * 1e9)
    return [start + (k * tick) / 1e9 for k in range(steps + 1)]


def step_count(start: float, stop: float, step: float) -> int:
    """The number of communication steps from start to stop."""
    return int(round((stop - start) / step))


def stepping_order(names: Sequence[str], connections: Sequence[Connection]) -> list[str]:
    """Reverse post-order of a depth-first walk from the components that have no
    inputs; the back edges are where a loop is cut.

    In Figure 3 this is guidance, controller, plant, estimator: the loop is cut
    at the estimator's output, whose estimate for t, computed at the end of the
    previous step, feeds the controller at t.
    """
    successors: dict[str, list[str]] = {n: [] for n in names}
    has_input = set()
    for c in connections:
        if c.end_element not in successors[c.start_element]:
            successors[c.start_element].append(c.end_element)
        has_input.add(c.end_element)
    roots = [n for n in names if n not in has_input] or list(names[:1])
    visited: set[str] = set()
    post: list[str] = []

    def visit(node: str) -> None:
        visited.add(node)
        for successor in successors[node]:
            if successor not in visited:
                visit(successor)
        post.append(node)

    for root in [*roots, *names]:
        if root not in visited:
            visit(root)
    return post[::-1]


def output_layout(order: Sequence[str], output_names: Mapping[str, Sequence[str]]
                  ) -> tuple[list[str], dict[str, slice]]:
    """The recorded columns ("time", then each component's Real outputs, in stepping
    order) and each component's slice of the vector of latest outputs (the columns
    after "time")."""
    columns, slices, offset = ["time"], {}, 0
    for name in order:
        columns += [f"{name}.{output}" for output in output_names[name]]
        slices[name] = slice(offset, offset + len(output_names[name]))
        offset += len(output_names[name])
    return columns, slices
