"""Measure loops (issue 10): random walks refined at depth 4 by every scheme and end
condition; prints, per pair, how many walks have a refined point more than one longest
input edge ``L`` from the input polyline, and the largest distance in units of ``L``.

    .venv/bin/python tests/tools/loops.py [WALKS] [SEED]

Walks: 4 to 12 points, steps of 0.1 to 1, turns uniform in (-pi, pi) (hairpins
included), open or closed (closed walks only with each scheme's first end condition,
for which they do not matter); fixed-direction tangents and dummy-point steps random.
The property test is tests/schemes/test_loops.py; this is the measurement behind its numbers.
"""

from __future__ import annotations

import sys

import numpy as np

from circlesub.schemes import EndKind, get_scheme, refine_polyline, scheme_names


def distance_to_polyline(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    a, ab = poly[:-1], np.diff(poly, axis=0)
    length2 = np.einsum("nd,nd->n", ab, ab)
    rel = points[:, None, :] - a[None]
    t = np.clip(np.einsum("mnd,nd->mn", rel, ab) / np.where(length2 > 0, length2, 1.0), 0, 1)
    foot = a[None] + t[..., None] * ab[None]
    return np.sqrt(((points[:, None, :] - foot) ** 2).sum(axis=-1)).min(axis=1)


def walk(rng: np.random.Generator, n: int) -> np.ndarray:
    heading = np.cumsum(rng.uniform(-np.pi, np.pi, n - 1))
    moves = rng.uniform(0.1, 1.0, n - 1)[:, None] * np.column_stack(
        (np.cos(heading), np.sin(heading))
    )
    return np.vstack((np.zeros(2), np.cumsum(moves, axis=0)))


def unit(rng: np.random.Generator) -> np.ndarray:
    angle = rng.uniform(0, 2 * np.pi)
    return np.array([np.cos(angle), np.sin(angle)])


def measure(walks: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    print(f"{'scheme':18s} {'end':19s} {'walks':>5s} {'> 1 L':>6s} {'worst / L':>9s}")
    for name in scheme_names():
        kinds = get_scheme(name).end_conditions
        for end in kinds:
            count = loops = 0
            worst = 0.0
            for _ in range(walks):
                pts = walk(rng, int(rng.integers(4, 13)))
                closed = bool(rng.integers(2)) and end is kinds[0]
                reference = np.vstack((pts, pts[:1])) if closed else pts
                start = stop = end.value
                if end is EndKind.FIXED_DIRECTION:
                    start, stop = ({"type": end.value, "tangent": unit(rng)} for _ in "se")
                elif end is EndKind.DUMMY_POINT:
                    z0 = pts[0] + rng.uniform(0.1, 1.0) * unit(rng)
                    z1 = pts[-1] + rng.uniform(0.1, 1.0) * unit(rng)
                    start, stop = ({"type": end.value, "point": z} for z in (z0, z1))
                    reference = np.vstack((z0, pts, z1))
                out = refine_polyline(pts, name, 4, closed=closed, start=start, end=stop)
                longest = np.linalg.norm(np.diff(reference, axis=0), axis=1).max()
                ratio = distance_to_polyline(
                    out, np.vstack((pts, pts[:1])) if closed else pts
                ).max()
                ratio /= longest
                count += 1
                loops += ratio > 1
                worst = max(worst, ratio)
            print(f"{name:18s} {end.value:19s} {count:5d} {loops:6d} {worst:9.3f}")


if __name__ == "__main__":
    measure(
        int(sys.argv[1]) if len(sys.argv) > 1 else 500,
        int(sys.argv[2]) if len(sys.argv) > 2 else 0,
    )
