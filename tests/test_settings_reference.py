"""Each setting is declared once (modalities/settings.py), and what is declared is what the
loader does: every declared default is the one a cell file that leaves the key out gets,
every section refuses the keys it does not declare, and config/README.md's key reference is
the one the declarations generate."""

from __future__ import annotations

import copy
import re
from typing import Any

import pytest
import yaml

from app.cell import REFERENCE, CellConfig
from app.cli.keys import BLOCK, README
from app.runtime.generated import read_block
from modalities.schema import ConfigError, parse_yaml
from modalities.settings import REGISTRY, REQUIRED, Items, Key, Keys, Nested, reference
from tests.conftest import ROOT

CELL_FILE = ROOT / "config" / "cell.yaml"
DEFAULT_CELL: dict[str, Any] = parse_yaml(CELL_FILE.read_text())  # YAML 1.2: `yes:` is a word
# a variant's section as the default cell would hold it (None: it needs a model file of its own)
VARIANTS = {"perception.pose (estimator: blazepose)": ("perception.pose", {"estimator": "blazepose"}),
            "perception.pose (estimator: onnx)": None,
            "perception.objects (detector: aruco)": ("perception.objects", {"detector": "aruco", "markers": {}}),
            "perception.objects (detector: yolo)": None}  # fmt: skip


def section_of(data: dict[str, Any], path: str) -> dict[str, Any]:
    """The mapping at ``path`` in ``data`` (``classes[]``: the first class), made when missing."""
    if path in VARIANTS:
        where, start = VARIANTS[path]
        found = section_of(data, where)
        found.clear()
        found.update(copy.deepcopy(start))
        return found
    here: Any = data
    for part in filter(None, path.split(".")):
        here = here[part[:-2]][0] if part.endswith("[]") else here.setdefault(part, {})
    return here


def load(data: dict[str, Any]) -> CellConfig:
    return CellConfig.load(CELL_FILE, yaml.safe_dump(data, sort_keys=False))


def has_section(keys: Keys) -> bool:
    return VARIANTS.get(keys.path, ()) is not None


def test_the_key_reference_in_config_readme_is_current():
    assert read_block(README, BLOCK) == reference(REFERENCE), "run: python -m app keys --write"


def test_every_declared_section_is_in_the_reference():
    assert {k.path for k in REFERENCE} == set(REGISTRY)
    assert len(REFERENCE) == len(set(REGISTRY))


def as_yaml(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def defaulted(keys: Keys) -> list[Key]:
    """The keys of ``keys`` whose declared default the loader can be asked about: a value
    (not required, not "none"), not a list of items, not a mapping with defaults of its own
    (its keys are checked in its own section), not what chooses a variant."""
    chooser = (VARIANTS.get(keys.path) or ("", {}))[1]
    return [k for k in keys if k.default is not REQUIRED and k.default is not None and not isinstance(k, Items)
            and not (isinstance(k, Nested) and k.default != {}) and k.name not in chooser]  # fmt: skip


@pytest.mark.parametrize(("keys", "key"), [(k, key) for k in REFERENCE if has_section(k) for key in defaulted(k)],
                         ids=lambda x: x.path or "top" if isinstance(x, Keys) else x.name)  # fmt: skip
def test_a_declared_default_is_what_leaving_the_key_out_gives(keys, key):
    left_out, given = copy.deepcopy(DEFAULT_CELL), copy.deepcopy(DEFAULT_CELL)
    section_of(left_out, keys.path).pop(key.name, None)
    section_of(given, keys.path)[key.name] = as_yaml(key.default)
    assert repr(load(left_out)) == repr(load(given)), f"{keys.path}.{key.name}: declared default {key.default!r}"


@pytest.mark.parametrize("keys", [k for k in REFERENCE if has_section(k)], ids=lambda k: k.path or "top")
def test_a_section_refuses_a_key_it_does_not_declare_and_names_the_declared_ones(keys):
    data = copy.deepcopy(DEFAULT_CELL)
    section_of(data, keys.path)["qqq_unheard_of"] = 1
    with pytest.raises(ConfigError) as caught:
        load(data)
    message = str(caught.value)
    assert "qqq_unheard_of" in message
    named = re.search(r"one of: ([^)]*)\)", message)
    assert named is not None, message
    assert set(named.group(1).split(", ")) == set(keys.names())


def test_the_keys_command_checks_and_prints_the_reference(capsys):
    from app.cli import main

    assert main(["keys", "--check"]) == 0
    assert "is current" in capsys.readouterr().out
    assert main(["keys"]) == 0
    assert capsys.readouterr().out == reference(REFERENCE)


def test_the_refinerys_ray_enum_default_is_the_declared_one():
    from modalities.refinery import GESTURE, RefineryParams

    assert RefineryParams().ray.value == GESTURE.default("ray")
