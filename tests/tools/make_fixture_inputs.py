"""Write the input files of the golden cases (run once; the outputs are committed).

    .venv/bin/python tests/tools/make_fixture_inputs.py

Deterministic: a fixed seed, fixed precision.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2] / "fixtures"
rng = np.random.default_rng(20261212)


def fmt(x: float) -> str:
    s = f"{x:.4f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def write(case: str, name: str, text: str) -> None:
    folder = ROOT / case
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_text(text)


def csv_rows(
    polys: dict[str, np.ndarray],
    normals: dict[str, np.ndarray] | None = None,
    exact: bool = False,
) -> str:
    """CSV text; ``exact`` writes every digit (repr), so circle samples stay on it."""
    number = repr if exact else fmt
    dim = next(iter(polys.values())).shape[1]
    head = ["polyline", "x", "y", "z"][: dim + 1] + (["nx", "ny"] if normals else [])
    lines = [",".join(head)]
    for pid, pts in polys.items():
        for i, p in enumerate(pts):
            row = [pid, *map(number, map(float, p))]
            if normals:
                row += list(map(number, map(float, normals[pid][i])))
            lines.append(",".join(row))
    return "\n".join(lines) + "\n"


# Two shapes for every scheme: an open wavy stroke and a closed blob (closed by
# repeating its first point, so `closed: auto` closes it).
petal = np.array([[0, 0], [1.2, 0.8], [2.1, 0.9], [3.5, 0.1], [4.2, -0.9], [5.6, -1.0], [6.4, 0]])
angles = np.linspace(0, 2 * np.pi, 9)[:-1] + rng.uniform(-0.2, 0.2, 8)
blob = np.column_stack((np.cos(angles), np.sin(angles))) * rng.uniform(1.6, 2.4, (8, 1)) + [3, 4]
shapes = {"petal": petal, "blob": np.vstack((blob, blob[:1]))}
for scheme in ["four-point", "chaikin", "cubic-bspline", "circle-four-point", "circle-fit",
               "conic-fit"]:  # fmt: skip
    write(f"scheme-{scheme}", "input.csv", csv_rows(shapes))

# An open arc of a circle (radius 5, centre (1, 2)), unevenly sampled, for the end
# conditions; its true tangents and neighbouring circle points steer them.
arc_t = np.array([0.3, 0.7, 0.9, 1.6, 2.2, 2.5])
arc = np.column_stack((np.cos(arc_t), np.sin(arc_t))) * 5 + [1, 2]
for end in ["natural", "constant-curvature", "not-a-knot", "fixed-direction", "dummy-point"]:
    write(f"ends-{end}", "input.csv", csv_rows({"arc": arc}, exact=True))
tangents = [(float(-np.sin(a)), float(np.cos(a))) for a in (0.3, 2.5)]
dummies = [(float(1 + 5 * np.cos(a)), float(2 + 5 * np.sin(a))) for a in (0.0, 2.8)]
write(
    "ends-fixed-direction",
    "config.yaml",
    "# The arc's true tangents (direction of travel) at its two ends.\n"
    "scheme: circle-four-point\ndepth: 4\nend_conditions:\n"
    f"  start: {{type: fixed-direction, tangent: [{tangents[0][0]!r}, {tangents[0][1]!r}]}}\n"
    f"  end: {{type: fixed-direction, tangent: [{tangents[1][0]!r}, {tangents[1][1]!r}]}}\n",
)
write(
    "ends-dummy-point",
    "config.yaml",
    "# Points of the same circle just beyond each end.\n"
    "scheme: circle-four-point\ndepth: 4\nend_conditions:\n"
    f"  start: {{type: dummy-point, point: [{dummies[0][0]!r}, {dummies[0][1]!r}]}}\n"
    f"  end: {{type: dummy-point, point: [{dummies[1][0]!r}, {dummies[1][1]!r}]}}\n",
)

# CSV 2D with normals (circle-fit), CSV 3D (a tilted circle and a helix).
t = np.linspace(0, 2 * np.pi, 7)[:-1] + rng.uniform(-0.3, 0.3, 6)
ring = np.column_stack((np.cos(t), np.sin(t))) * 3
write("csv-normals", "input.csv", csv_rows({"ring": ring}, {"ring": ring / 3}, exact=True))
q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
tilted = np.column_stack((np.cos(t), np.sin(t), np.zeros(6))) @ q.T * 2
h = np.linspace(0, 3 * np.pi, 10)
helix = np.column_stack((np.cos(h), np.sin(h), 0.3 * h))
write("csv-3d", "input.csv", csv_rows({"tilted": np.vstack((tilted, tilted[:1])), "helix": helix}))

# The rectangular spiral of Sabin & Dodgson, with extra points close to both ends.
corners = [(0, 0), (2, 0), (2, 2), (-2, 2), (-2, -2), (4, -2), (4, 4), (-4, 4)]
spiral = [(0.0, 0.0), (0.15, 0.0)] + [tuple(map(float, c)) for c in corners[1:]]
spiral += [(-4.0, 3.85)]
write("spiral", "input.csv", csv_rows({"spiral": np.array(spiral)}))

# The parabola y = x^2 sampled evenly in x.
x = np.linspace(-2, 2, 9)
write("parabola", "input.csv", csv_rows({"parabola": np.column_stack((x, x**2))}))

# Our JSON schema (ids, closed, normals) and GeoJSON.
write(
    "json",
    "input.json",
    json.dumps(
        {
            "polylines": [
                {"id": "wave", "points": petal.tolist()},
                {"id": "ring", "closed": True, "points": ring.round(4).tolist()},
            ]
        },
        indent=1,
    )
    + "\n",
)
write(
    "geojson",
    "input.geojson",
    json.dumps(
        {
            "type": "FeatureCollection",
            "features": [
                {
                    "type": "Feature",
                    "id": "road",
                    "properties": {},
                    "geometry": {"type": "LineString", "coordinates": petal.tolist()},
                },
                {
                    "type": "Feature",
                    "properties": {"id": "field"},
                    "geometry": {
                        "type": "Polygon",
                        "coordinates": [np.vstack((blob, blob[:1])).round(4).tolist()],
                    },
                },
                {
                    "type": "Feature",
                    "properties": {"id": "rivers"},
                    "geometry": {
                        "type": "MultiLineString",
                        "coordinates": [
                            [[0, 5], [1, 6], [2, 5.5]],
                            [[3, 6], [4, 7], [5, 6], [6, 7]],
                        ],
                    },
                },
            ],
        },
        indent=1,
    )
    + "\n",
)

# SVG with group transforms, relative commands, several elements, one skipped.
write(
    "svg-transforms",
    "input.svg",
    """<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="200" height="150" viewBox="0 0 200 150">
  <g transform="translate(10,20) scale(1.5)">
    <path id="wave" d="m 0,40 c 10,-20 30,-20 40,0 s 30,20 40,0 l 10,5 h 10 v -10 q 10,-10 20,0 t 20,0"
          stroke="#c03" stroke-width="2" fill="none"/>
    <g transform="rotate(30 60 60)">
      <polygon id="tri" points="40,70 80,70 60,100" stroke="navy" fill="none"/>
    </g>
  </g>
  <rect id="box" x="130" y="10" width="50" height="30" style="stroke:green;fill:none"/>
  <polyline id="zig" points="120,80 140,120 160,80 180,120" stroke="black" fill="none"/>
  <line id="bar" x1="20" y1="140" x2="180" y2="130" stroke="gray"/>
  <path id="blob" d="M 150 60 A 20 15 0 0 1 170 45 A 20 15 0 0 1 190 60 A 20 15 0 1 1 150 60 Z" fill="none" stroke="purple"/>
  <circle cx="10" cy="10" r="5"/>
</svg>
""",
)


# A hand-drawn sketch: strokes with pen jitter and uneven speed (the demo).
def stroke(points: np.ndarray, jitter: float, n: int) -> np.ndarray:
    s = np.sort(rng.uniform(0, 1, n)) ** 1.1
    seg = np.interp(s, np.linspace(0, 1, len(points)), np.arange(len(points)))
    i = np.minimum(seg.astype(int), len(points) - 2)
    f = (seg - i)[:, None]
    base = points[i] * (1 - f) + points[i + 1] * f
    return base + rng.normal(0, jitter, base.shape)


theta = np.linspace(0, 2 * np.pi, 40)
face = np.column_stack((150 + 90 * np.cos(theta), 130 + 85 * np.sin(theta)))
smile_t = np.linspace(0.15 * np.pi, 0.85 * np.pi, 12)
smile = np.column_stack((150 + 55 * np.cos(smile_t), 135 + 45 * np.sin(smile_t)))
eye = lambda cx: np.column_stack(  # noqa: E731
    (cx + 9 * np.cos(theta[::4]), 100 + 12 * np.sin(theta[::4]))
)
paths = {
    "face": stroke(face, 1.2, 60),
    "smile": stroke(smile, 0.9, 24),
    "left-eye": stroke(eye(120), 0.6, 12),
    "right-eye": stroke(eye(180), 0.6, 12),
}
closed = {"face", "left-eye", "right-eye"}
body = []
for pid, pts in paths.items():
    d = "M " + " L ".join(f"{fmt(a)},{fmt(b)}" for a, b in pts) + (" Z" if pid in closed else "")
    body.append(
        f'  <path id="{pid}" d="{d}"\n        fill="none" stroke="#333" stroke-width="2"/>'
    )
sketch = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<svg xmlns="http://www.w3.org/2000/svg" width="300" height="260" viewBox="0 0 300 260">\n'
    + "\n".join(body)
    + "\n</svg>\n"
)
write("sketch-demo", "input.svg", sketch)
write("stdin-stdout", "input.csv", csv_rows(shapes))
write("output-csv", "input.csv", csv_rows(shapes))
write("output-json", "input.csv", csv_rows(shapes))
write("overrides", "input.csv", csv_rows({"first": arc, "second": arc[::-1] + [0, 3]}))  # noqa: RUF005

# Arcs (--path-style arcs): five unevenly spaced points of a circle (radius 40, centre
# (50, 50)), refined and written as that circle's two arcs; a rounded rectangle (60 x 40,
# corner radius 8) drawn as points along its edges and corners, written as 4 lines and
# 4 arcs; and the sketch-demo drawing smoothed into arcs and lines.
arcs_t = np.array([0.1, 1.2, 2.0, 3.9, 5.1])
write("arcs-circle", "input.csv",
      csv_rows({"circle": np.column_stack((np.cos(arcs_t), np.sin(arcs_t))) * 40 + 50},
               exact=True))  # fmt: skip
corner_t = np.linspace(0, 0.5 * np.pi, 7)
quarter = np.column_stack((np.cos(corner_t), np.sin(corner_t))) * 8
corners = []
for k, (cx, cy) in enumerate([(52, 32), (8, 32), (8, 8), (52, 8)]):  # counter-clockwise
    c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][k]  # the quarter turned by k right angles
    turned = np.column_stack(
        (c * quarter[:, 0] - s * quarter[:, 1], s * quarter[:, 0] + c * quarter[:, 1])
    )
    corners.append(turned + np.array([cx, cy]))
rounded_pts = []
for k in range(4):  # each corner, then its straight edge to the next, a point every 4
    end, start_next = corners[k][-1], corners[(k + 1) % 4][0]
    edge = np.linspace(0, 1, round(float(np.hypot(*(start_next - end))) / 4) + 1)[1:-1]
    rounded_pts += [corners[k], end + edge[:, None] * (start_next - end)]
write("arcs-rounded-rect", "input.csv", csv_rows({"rounded": np.vstack(rounded_pts)}, exact=True))
write("arcs-smooth", "input.svg", sketch)
