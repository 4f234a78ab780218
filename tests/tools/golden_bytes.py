"""Write every golden output of this checkout into a folder, as the tests make them.

``python tests/tools/golden_bytes.py OUT`` runs every golden case (refine and smooth,
the figures, the smooth drawings) in this one process and writes each output to
``OUT/<path of its golden file, relative to the repository>``. The cross-CPU test
(tests/golden/test_cross_cpu.py) runs it under several CPU settings and compares the files
with the committed goldens.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout: tests.helpers

from tests.helpers.golden import FIXTURES, every_output


def main(out: Path) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for golden, data in every_output(Path(tmp)).items():
            target = out / golden.relative_to(FIXTURES.parent)
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)


if __name__ == "__main__":
    main(Path(sys.argv[1]))
