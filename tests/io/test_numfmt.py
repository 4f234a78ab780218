"""circlesub.io.numfmt: bulk formatting is byte-identical to Python's fixed-point formatting."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from circlesub.io import numfmt
from circlesub.io.numfmt import (
    Fixed,
    Ints,
    Labels,
    RowChunks,
    csv_field,
    format_fixed,
    format_fixed_list,
    format_number,
    join_rows,
    join_rows_with_offsets,
)
from tests.helpers.profiles import examples

PRECISIONS = range(13)


def reference(x: float, precision: int) -> str:
    """Python's text, minus the sign of a zero (independent of the ``z`` option)."""
    if math.isnan(x):
        return ""
    text = f"{x:.{precision}f}"
    if text.startswith("-") and set(text[1:]) <= {"0", "."}:
        text = text[1:]
    return text


def check(values: list[float], precision: int) -> None:
    """The arrays' text and format_fixed_list's (for few values, Python's) are Python's."""
    want = [reference(x, precision) for x in values]
    assert [text.decode() for text in format_fixed(values, precision).tolist()] == want
    assert format_fixed_list(values, precision) == want


SPECIAL = [
    0.0,
    -0.0,
    0.5,
    1.5,
    2.5,
    -0.5,
    -2.5,
    0.125,
    0.375,
    2.675,
    1.005,
    0.0000005,
    2.5e-7,
    5e-7,
    -5e-7,
    -1e-9,
    1e-12,
    5e-13,
    5e-324,
    -5e-324,
    2.2250738585072014e-308,
    1e16,
    -1e16,
    1e22,
    1e300,
    -1.7976931348623157e308,
    4503599627370495.5,
    4503599627370496.0,
    2.0**52 - 0.5,
    2.0**51 + 0.5,
    9007199254740993.0,
    4503.599627370496,
    4503.599627370497,
    999999.9999995,
    0.9999995,
    9.9999995,
    123456.789,
    -98765.4321,
    1234.5678e3,
]


@pytest.mark.parametrize("precision", PRECISIONS)
def test_special_values(precision: int) -> None:
    near = [math.nextafter(x, s) for x in SPECIAL for s in (-math.inf, math.inf)]
    check(SPECIAL + near, precision)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_halfway_cases(precision: int) -> None:
    # (k + 1/2) / 10**p and its neighbours: the decimal halfway points of this precision,
    # which binary floats straddle, plus dyadic values that are exact ties.
    k = np.arange(-3000, 3000, dtype=np.float64)
    halves = (k + 0.5) / 10.0**precision
    values = np.concatenate(
        [
            halves,
            np.nextafter(halves, np.inf),
            np.nextafter(halves, -np.inf),
            k / 8.0,
            k / 1024.0,
            (k * 7919 + 0.5) / 10.0**precision,
        ]
    )
    check(values.tolist(), precision)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_all_magnitudes(precision: int) -> None:
    rng = np.random.default_rng(precision)
    values = rng.normal(size=4000) * 10.0 ** rng.integers(-20, 25, size=4000)
    bits = rng.integers(0, 2**63 - 1, size=2000, dtype=np.int64).view(np.float64)
    check([*values.tolist(), *bits[np.isfinite(bits)].tolist()], precision)


@settings(max_examples=examples(5))
@given(
    st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1, max_size=40),
    st.integers(0, 12),
)
def test_hypothesis_any_float(values: list[float], precision: int) -> None:
    check(values, precision)


@settings(max_examples=examples(5))
@given(st.integers(-(10**15), 10**15), st.integers(0, 12), st.integers(-2, 2))
def test_hypothesis_near_halves(k: int, precision: int, steps: int) -> None:
    x = (k + 0.5) / 10**precision
    for _ in range(abs(steps)):
        x = math.nextafter(x, math.copysign(math.inf, steps))
    check([x, -x], precision)


@settings(max_examples=examples(3))
@given(st.integers(-(2**53), 2**53), st.integers(0, 60), st.integers(0, 12))
def test_hypothesis_dyadic(k: int, shift: int, precision: int) -> None:
    check([math.ldexp(k, -shift)], precision)


def test_nan_inf_and_negative_zero() -> None:
    got = format_fixed([np.nan, np.inf, -np.inf, -0.0, -1e-9], 6).tolist()
    assert got == [b"", b"inf", b"-inf", b"0.000000", b"0.000000"]


def test_shape_and_dtype_kept() -> None:
    out = format_fixed(np.array([[1.25, -2.0], [3.0, 1e20]]), 1)
    assert out.shape == (2, 2)
    assert out.dtype.kind == "S"
    assert out.tolist() == [[b"1.2", b"-2.0"], [b"3.0", b"100000000000000000000.0"]]
    assert format_fixed(np.zeros((0, 3)), 2).shape == (0, 3)


@pytest.mark.parametrize("count", [numfmt.SMALL_LIST, numfmt.SMALL_LIST + 1])
def test_a_list_of_any_length_is_the_arrays_text(count: int) -> None:
    """format_fixed_list leaves few values to Python and more to the arrays: the same
    text on either side of the threshold, for awkward values (ties, huge, tiny, NaN)."""
    near = [math.nextafter(x, s) for x in SPECIAL for s in (-math.inf, math.inf)]
    pool = np.array([*SPECIAL, *near, math.nan, math.inf, -math.inf])
    with np.errstate(over="ignore"):  # the largest values times 10: infinities
        values = np.resize(pool, count) * np.resize([1.0, -1.0, 10.0, 0.1], count)
    for precision in (0, 3, 6, 12):
        arrays = [text.decode() for text in format_fixed(values, precision).tolist()]
        assert format_fixed_list(values, precision) == arrays


def test_format_number() -> None:
    assert format_number(2.675, 2) == "2.67"
    assert format_number(-0.0004, 3) == "0.000"


@pytest.mark.parametrize("bad", [-1, 13, 1.5, True, "3", None])
def test_precision_validated(bad: object) -> None:
    with pytest.raises(ValueError, match="precision must be an integer from 0 to 12"):
        format_fixed([1.0], bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="precision must be an integer from 0 to 12"):
        format_fixed_list([1.0], bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        Fixed(np.zeros(1), bad)  # type: ignore[arg-type]


def test_numpy_integer_precision_accepted() -> None:
    assert format_fixed([1.0], np.int64(2)).tolist() == [b"1.00"]


# --------------------------------------------------------------------------- rows


def test_join_rows_example() -> None:
    x = np.array([0.25, -1.25, np.nan])
    data = join_rows([Ints(np.arange(3)), ",", Fixed(x, 1), ",", "end\n"])
    assert data == b"0,0.2,end\n1,-1.2,end\n2,,end\n"


def test_join_rows_offsets() -> None:
    data, offsets = join_rows_with_offsets([Fixed(np.array([1.0, -22.5, np.nan]), 2)])
    assert data == b"1.00-22.50"
    assert offsets.tolist() == [0, 4, 10, 10]


def test_join_rows_empty() -> None:
    data, offsets = join_rows_with_offsets([Fixed(np.zeros(0), 2), "\n"])
    assert data == b""
    assert offsets.tolist() == [0]


def test_ints() -> None:
    values = np.array([0, -7, 12345, 2**62, -(2**53), 10**15], dtype=np.int64)
    expected = "".join(f"{v}\n" for v in values.tolist()).encode()
    assert join_rows([Ints(values), "\n"]) == expected
    assert join_rows([Ints(np.array([True, False])), "|"]) == b"1|0|"
    with pytest.raises(TypeError):
        join_rows([Ints(np.array([1.5]))])


def test_labels_unicode_and_long() -> None:
    strings = ["ä", "x" * 37, "", "a,b"]
    index = np.array([0, 1, 2, 3, 1, 0])
    data = join_rows([Labels(strings, index), ";"])
    assert data.decode("utf-8") == "".join(strings[i] + ";" for i in index)


def test_nul_refused() -> None:
    with pytest.raises(ValueError, match="NUL"):
        Labels(["a\0b"], np.zeros(1, dtype=np.intp))
    with pytest.raises(ValueError, match="NUL"):
        join_rows([Fixed(np.zeros(1), 1), "\0"])


def test_lengths_must_agree() -> None:
    with pytest.raises(ValueError, match="one length"):
        join_rows([Fixed(np.zeros(2), 1), Fixed(np.zeros(3), 1)])


def test_many_chunks_match_python(monkeypatch: pytest.MonkeyPatch) -> None:
    # Small chunks, so that rows cross many chunk boundaries, with widths varying.
    monkeypatch.setattr(numfmt, "_CHUNK_ROWS", 97)
    rng = np.random.default_rng(5)
    n = 5000
    x = rng.normal(size=n) * 10.0 ** rng.integers(-3, 18, size=n)
    x[::17] = np.nan
    ids = ["a", "long-" + "y" * 300, '"q"']
    which = rng.integers(0, 3, size=n)
    data, offsets = join_rows_with_offsets(
        [Labels(ids, which), ",", Ints(np.arange(n)), ",", Fixed(x, 4), "\n"]
    )
    pairs = enumerate(zip(which.tolist(), x.tolist(), strict=True))
    rows = [f"{ids[w]},{i},{reference(v, 4)}\n" for i, (w, v) in pairs]
    assert data.decode() == "".join(rows)
    assert np.diff(offsets).tolist() == [len(r.encode()) for r in rows]


def test_csv_field() -> None:
    assert csv_field("plain id") == "plain id"
    assert csv_field("a,b") == '"a,b"'
    assert csv_field('say "hi"') == '"say ""hi"""'
    assert csv_field("two\nlines") == '"two\nlines"'


def test_row_chunks_are_join_rows_in_chunks_checked_at_once(monkeypatch) -> None:
    monkeypatch.setattr(numfmt, "_CHUNK_ROWS", 1000)
    rng = np.random.default_rng(1)
    x = rng.normal(0, 100, 4321)
    parts = [Labels(["a,", "bb,"], np.arange(4321) % 2), Ints(np.arange(4321)), ",",
             Fixed(x, 3), "\n"]  # fmt: skip
    chunks = RowChunks(parts, head=b"h\n")
    first = list(chunks)
    assert len(first) == 1 + 5  # the head, then 5 chunks of at most 1000 rows
    assert b"".join(first) == join_rows(parts, head=b"h\n")
    assert list(chunks) == first  # iterating again formats the same bytes again
    with pytest.raises(ValueError, match="NUL"):
        RowChunks([Ints(np.arange(3)), "\0"])  # refused before anything is formatted
    with pytest.raises(ValueError, match="one length"):
        RowChunks([Ints(np.arange(3)), Ints(np.arange(4))])


# Values of every kind for the row tests: small (the minus sign shares the integer's
# leading word), 1000 and up (it cannot), huge (Python's own text), NaN, zeros.
row_value = st.one_of(
    st.floats(-999.5, 999.5),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, -1000.0, -999.9999999, -9999.5, 1e15, -1e300, float("nan")]),
)


@settings(max_examples=examples(4))
@given(
    st.lists(st.tuples(row_value, row_value, st.integers(-(2**60), 2**60)), min_size=1),
    st.integers(0, 12),
    st.integers(0, 12),
    st.sampled_from([",", ";;", "\n", " L ", "\u00e4\t"]),
)
def test_rows_with_separators_written_by_the_numbers(rows, p, q, separator) -> None:
    """A literal after a fixed-point column is written in that column's last word
    (its tail); every row is still the Python text, sign, NaN and huge values too."""
    a, b, k = (np.array(c) for c in zip(*rows, strict=True))
    parts = [Fixed(a, p), separator, Fixed(b, q), separator, Ints(k), separator, "|\n"]
    data, offsets = join_rows_with_offsets(parts)
    expected = [
        f"{reference(x, p)}{separator}{reference(y, q)}{separator}{i}{separator}|\n"
        for x, y, i in rows
    ]
    assert data.decode() == "".join(expected)
    assert np.diff(offsets).tolist() == [len(r.encode()) for r in expected]


def test_sign_in_the_leading_word_or_its_own(monkeypatch: pytest.MonkeyPatch) -> None:
    """Chunks whose negatives are all under 1000 carry the minus in the integer's
    leading word; a chunk with -1000 or less gives it a word of its own; both as Python."""
    monkeypatch.setattr(numfmt, "_CHUNK_ROWS", 64)
    x = np.concatenate([np.linspace(-999.99, 999.99, 640), [-1000.0, 5.0, -12345.678]])
    x = np.concatenate([x, -x[::-1], np.linspace(-0.004, 0.004, 100)])
    for p in (0, 2, 6):
        data = join_rows([Fixed(x, p), ","])
        assert data.decode() == "".join(f"{reference(v, p)}," for v in x)
    small = numfmt._fixed_number(np.array([-999.25, 5.0, 1e4]), 2)
    large = numfmt._fixed_number(np.array([-1000.25, 5.0]), 2)
    assert (small.folded, small.sign_word) == (True, False)
    assert (large.folded, large.sign_word) == (False, True)
