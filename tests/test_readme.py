"""The README's generated blocks (schemes, config keys, refine --help) are current."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "tools"))

import readme


def test_generated_blocks_are_current():
    text = readme.README.read_text()
    assert readme.render(text) == text, "README.md is out of date: run `make readme`"


def test_readme_shows_the_two_commands_first():
    text = readme.README.read_text()
    first_code = text.index("```")
    assert "make demo" in text[first_code : first_code + 200]
    assert "make test" in text[first_code : first_code + 200]
