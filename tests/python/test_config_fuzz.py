"""The config parser under hypothesis: whatever a TOML file holds, the answer is
a CaseConfig or a ConfigError naming what was wrong, never another exception.

Fixed seed (derandomize) and a bounded number of examples (250 each), so CI runs the same
cases every time in a few seconds.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import tomllib
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from blockbridge import config

BUDGET = settings(
    max_examples=250,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

# Keys the schema knows (so most documents get past the unknown-key check and
# into the value checks), and some it does not.
SECTION_KEYS = {
    "run": ["duration", "dt", "settle_band", "realtime", "log", "log_every"],
    "plant": [*config.PLANT_NUMBERS, "substeps", "seed", "sensors"],
    "controller": ["type", "kp", "ki", "kd", "n", "tune", "q", "r", "k", "sample_time", "args"],
    "actuator": ["lpf_hz"],
}
LIST_KEYS = {
    "disturbances": ["kind", "at", "time", "value", "duration"],
    "blocks": ["type", "name", "lower", "upper", "k"],
    "connections": ["from", "to"],
}
WORDS = ["pid", "lqr", "none", "impulse", "force", "tip", "cart", "saturation", "plant.phi", "phi", "a:B"]

scalars = st.one_of(
    st.booleans(),
    st.integers(),  # unbounded: past int64 and past float's range too
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(WORDS),
    st.text(max_size=12),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=5),
        st.dictionaries(st.sampled_from(WORDS) | st.text(max_size=6), inner, max_size=4),
    ),
    max_leaves=8,
)


def table(keys: list[str]) -> st.SearchStrategy[dict[str, Any]]:
    return st.dictionaries(st.sampled_from(keys) | st.text(max_size=6), values, max_size=len(keys))


documents = st.fixed_dictionaries(
    {},
    optional={
        **{section: table(keys) | values for section, keys in SECTION_KEYS.items()},
        **{section: st.lists(table(keys), max_size=3) | values for section, keys in LIST_KEYS.items()},
        "extra": values,
    },
)


def parse_or_reject(document: dict[str, Any]) -> None:
    try:
        parsed = config.parse(config.overlay(tomllib.loads(config.default_text()), document), "<fuzz>")
    except config.ConfigError as err:
        assert str(err).startswith("config ") and "\n" not in str(err), str(err)
        return
    assert isinstance(parsed, config.CaseConfig)


@BUDGET
@given(documents)
# What the fuzzer found (tracebacks before): an unhashable block type, an integer
# past float's range, a seed past uint64; and the gaps issue 10 names.
@example({"blocks": [{"type": []}]})
@example({"plant": {"M": 10**400}})
@example({"plant": {"seed": 2**64}})
@example({"run": {"duration": 1.0, "dt": 0.0015}})
@example({"controller": {"type": "lqr", "k": [1, 2, 3, 4], "q": [1, 1, 1, 1]}})
def test_any_document_is_a_config_or_a_config_error(document: dict[str, Any]) -> None:
    parse_or_reject(document)


@BUDGET
@given(st.binary(max_size=200) | st.text(max_size=200).map(str.encode))
@example(b"[run]\nduration = 1.0\n\x80")  # not UTF-8: a UnicodeDecodeError traceback before
def test_any_file_is_a_config_or_a_config_error(tmp_path_factory: Any, content: bytes) -> None:
    path = Path(tmp_path_factory.mktemp("fuzz")) / "case.toml"
    path.write_bytes(content)
    try:
        config.load(path)
    except config.ConfigError as err:
        assert str(err).startswith(f"config {str(path)!r}") or str(err).startswith("config ["), str(err)


def test_a_deeply_nested_array_is_a_config_error_naming_where(tmp_path: Path) -> None:
    path = tmp_path / "deep.toml"
    depth = 100_000
    path.write_text(f"[run]\nduration = 1.0\n[controller]\nargs = {{ x = {'[' * depth}{']' * depth} }}\n")
    with pytest.raises(config.ConfigError) as info:  # a RecursionError with no location before
        config.load(path)
    message = str(info.value)
    assert message.startswith(f"config {str(path)!r}: nested too deeply to read"), message
    assert f"{depth + 1} levels of brackets at line 4, column {len('args = { x = ') + depth}" in message
