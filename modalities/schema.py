"""Reading validated values out of parsed YAML/JSON, with errors that say where.

Every file the project reads (cell configuration, intrinsics, workplane, scenarios) goes
through :class:`Section`, so a bad value always fails the same way: a :class:`ConfigError`
naming the file, the dotted key and what was expected. Unknown keys are errors too, so a
typo never silently falls back to a default.
"""

from __future__ import annotations

import difflib
import functools
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

_MISSING: Any = object()


_Base: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's parser when there is one


class _Loader(_Base):
    """YAML 1.2 booleans: only true/false. YAML 1.1 would read ``yes``, ``no``, ``on`` and
    ``off`` as booleans, which breaks vocabularies (``no: [no, nope]``). YAML 1.2 floats:
    ``5e-2`` is a number (YAML 1.1 wants a dot). A key given twice in one mapping is an error
    (YAML would keep the last silently)."""

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, str | int | float | bool):
                continue  # an unhashable key: YAML's own constructor reports it
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    "while reading a mapping", node.start_mark, f"found the key {key!r} twice", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)

    def construct_marked_map(self, node: Any) -> Any:
        """A mapping that remembers where it and each of its values start in the file."""
        data = MarkedDict()
        data.mark = (node.start_mark.line + 1, node.start_mark.column + 1)
        yield data
        data.update(self.construct_mapping(node))
        for key_node, value_node in node.value:
            key = self.construct_object(key_node)
            if isinstance(key, str | int | float | bool):
                data.marks[key] = (value_node.start_mark.line + 1, value_node.start_mark.column + 1)


class MarkedDict(dict[Any, Any]):
    """A parsed YAML mapping with ``mark`` (its own line, column; 1-based) and ``marks`` (each
    key's value's): what an error about it points at."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.mark: tuple[int, int] | None = None
        self.marks: dict[Any, tuple[int, int]] = {}


_Loader.add_constructor("tag:yaml.org,2002:map", _Loader.construct_marked_map)
for _dumper in (yaml.SafeDumper, yaml.Dumper):  # what was read can be written back as a plain mapping
    _dumper.add_representer(MarkedDict, yaml.representer.SafeRepresenter.represent_dict)
_Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789")
)


def parse_yaml(text: str) -> Any:
    """Parse YAML text with YAML 1.2 booleans (see :class:`_Loader`). The same text is parsed
    once (a process that runs many sessions reads the same cell file for each: 3 ms), each
    caller given its own copy of what it holds."""
    return _copy(_parsed(text))


@functools.lru_cache(maxsize=32)
def _parsed(text: str) -> Any:
    return yaml.load(text, Loader=_Loader)


def _copy(value: Any) -> Any:
    """A parsed document's mappings and lists copied, with their marks (scalars are immutable)."""
    if isinstance(value, MarkedDict):
        copied = MarkedDict((k, _copy(v)) for k, v in value.items())
        copied.mark, copied.marks = value.mark, dict(value.marks)
        return copied
    if isinstance(value, dict):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy(v) for v in value]
    if isinstance(value, set):
        return set(value)
    return value


class ConfigError(ValueError):
    """A value in a file is missing or not what was expected.

    Attributes:
        source: the file (or other origin) the value came from.
        key: dotted path of the key, e.g. ``areas[1].size``.
        expected: what would have been accepted.
        at: where in a YAML file (line, column; 1-based), when known.
    """

    def __init__(self, source: str, key: str, expected: str, got: Any = _MISSING,
                 at: tuple[int, int] | None = None) -> None:  # fmt: skip
        self.source = source
        self.key = key
        self.expected = expected
        self.at = at  # (line, column), 1-based, in a YAML file
        place = _printable(source) + (f":{at[0]}:{at[1]}" if at else "")
        where = f"{place}: key '{_printable(key)}'" if key else place
        detail = f"expected {expected}"
        if got is not _MISSING:
            detail += f", got {got!r}"
        super().__init__(f"{where}: {detail}")


def _printable(text: str) -> str:
    """``text`` on one line: control characters (a newline in a key) escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def load_yaml(path: str | Path, text: str | None = None) -> Section:
    """Parse a YAML file into a :class:`Section` (``text``: the file's text, already read, as
    a recording keeps it; ``path`` still names it).

    Raises:
        ConfigError: the file is missing, unreadable, not YAML, or not a mapping.
    """
    path = Path(path)
    try:
        if text is None:
            text = path.read_text(encoding="utf-8-sig")  # a byte-order mark is fine
    except OSError as exc:
        raise ConfigError(str(path), "", "a readable file", exc.strerror) from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(str(path), "", f"UTF-8 text (byte {exc.start} is not UTF-8)") from exc
    try:
        data = parse_yaml(text)
    except yaml.YAMLError as exc:
        raise ConfigError(_where(str(path), exc), "", f"valid YAML ({_problem(exc)})") from exc
    if not isinstance(data, Mapping):
        raise ConfigError(str(path), "", "a mapping at the top level", data)
    return Section(data, str(path))


def _where(path: str, exc: yaml.YAMLError) -> str:
    """``path:line:column`` of a YAML error (1-based), or the path."""
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    return f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else path


def _problem(exc: yaml.YAMLError) -> str:
    """The YAML error in words, without PyYAML's quoting of the source."""
    parts = [getattr(exc, "context", None), getattr(exc, "problem", None)]
    text = "; ".join(p for p in parts if p)
    return text or str(exc).splitlines()[0]


class Section:
    """A mapping read from a file, remembering its origin and the keys it was asked for."""

    def __init__(self, data: Mapping[str, Any], source: str, path: str = "") -> None:
        self.data = data
        self.source = source
        self.path = path
        self._used: set[str] = set()

    # -- plumbing ---------------------------------------------------------------------------
    def key(self, name: str) -> str:
        """Dotted path of ``name`` inside this section."""
        return f"{self.path}.{name}" if self.path else name

    def error(self, name: str, expected: str, got: Any = _MISSING) -> ConfigError:
        """The error for ``name``, at the line and column of its value (of this section when
        it is missing), when the data came from YAML."""
        return ConfigError(self.source, self.key(name), expected, got, at=self.where(name))

    def where(self, name: str | None = None) -> tuple[int, int] | None:
        marks = getattr(self.data, "marks", {})
        return marks.get(name) or getattr(self.data, "mark", None)

    def __contains__(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        """The value under ``name`` as parsed; a missing key without default is an error,
        reported as the typo it most likely is when a key of the section nobody asked for
        is close to it ("untill" for "until")."""
        self._used.add(name)
        if name not in self.data:
            if default is _MISSING:
                typo = self._typo_of(name)
                if typo is not None:
                    raise self.error(typo, f"a known key (did you mean '{name}'?)", typo)
                raise self.error(name, "this key to be present")
            return default
        return self.data[name]

    def known(self, *names: str) -> None:
        """Raise on the first key (in the file's order) that is none of ``names``, naming the
        closest of them: called before anything is read, a typo ("wrold") is named itself,
        not a later consequence of its key being missing."""
        for key in map(str, self.data):
            if key not in names:
                raise self._unknown(key, names)

    def done(self) -> None:
        """Raise on keys nobody asked for (typos, unsupported options)."""
        unknown = [k for k in map(str, self.data) if k not in self._used]
        if unknown:
            raise self._unknown(unknown[0], sorted(self._used))

    def _unknown(self, key: str, names: Sequence[str]) -> ConfigError:
        close = difflib.get_close_matches(key, names, n=1, cutoff=0.6)
        if close:
            return self.error(key, f"a known key (did you mean '{close[0]}'?)", key)
        return self.error(key, f"a known key (one of: {', '.join(sorted(names)) or 'none'})", key)

    def _typo_of(self, name: str) -> str | None:
        """A key of this section nobody asked for that is close to ``name``, or None."""
        unread = [k for k in map(str, self.data) if k not in self._used and abs(len(k) - len(name)) <= 2]
        close = difflib.get_close_matches(name, unread, n=1, cutoff=0.75)  # "untill", not "no_object_seen_because"
        return close[0] if close else None

    # -- typed readers ----------------------------------------------------------------------
    def section(self, name: str, default: Any = _MISSING) -> Section:
        value = self.raw(name, {} if default is not _MISSING else _MISSING)
        if not isinstance(value, Mapping):
            raise self.error(name, "a mapping", value)
        return Section(value, self.source, self.key(name))

    def sections(self, name: str, default: Any = _MISSING) -> list[Section]:
        value = self.raw(name, default)
        if not isinstance(value, list):
            raise self.error(name, "a list of mappings", value)
        out = []
        for i, item in enumerate(value):
            if not isinstance(item, Mapping):
                raise ConfigError(self.source, f"{self.key(name)}[{i}]", "a mapping", item, at=self.where(name))
            out.append(Section(item, self.source, f"{self.key(name)}[{i}]"))
        return out

    def number(
        self,
        name: str,
        default: Any = _MISSING,
        *,
        min: float | None = None,
        max: float | None = None,
        exclusive_min: bool = False,
    ) -> float:
        value = self.raw(name, default)
        return check_float(value, self.error, name, min=min, max=max, exclusive_min=exclusive_min)

    def integer(self, name: str, default: Any = _MISSING, *, min: int | None = None, max: int | None = None) -> int:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, "an integer", value)
        if (min is not None and value < min) or (max is not None and value > max):
            raise self.error(name, f"an integer in [{min}, {max}]", value)
        return value

    def boolean(self, name: str, default: Any = _MISSING) -> bool:
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise self.error(name, "true or false", value)
        return value

    def text(self, name: str, default: Any = _MISSING, *, choices: Sequence[str] = ()) -> str:
        value = self.raw(name, default)
        if not isinstance(value, str) or not value.strip():
            raise self.error(name, "a non-empty string", value)
        if choices and value not in choices:
            raise self.error(name, f"one of {', '.join(choices)}", value)
        return value

    def texts(self, name: str, default: Any = _MISSING) -> list[str]:
        value = self.raw(name, default)
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or not all(isinstance(v, str) and v.strip() for v in value):
            raise self.error(name, "a list of non-empty strings", value)
        return list(value)

    def numbers(
        self,
        name: str,
        n: int | None = None,
        default: Any = _MISSING,
        *,
        min: float | None = None,
        max: float | None = None,
    ) -> tuple[float, ...]:
        value = self.raw(name, default)
        if not isinstance(value, list | tuple) or (n is not None and len(value) != n):
            raise self.error(name, f"a list of {n if n is not None else 'some'} numbers", value)
        return tuple(check_float(v, self.error, name, min=min, max=max) for v in value)

    def items(self) -> Iterator[tuple[str, Any]]:
        for k, v in self.data.items():
            self._used.add(str(k))
            yield str(k), v


def check_float(
    value: Any,
    error: Any,
    name: str,
    *,
    min: float | None = None,
    max: float | None = None,
    exclusive_min: bool = False,
) -> float:
    """Validate a finite number within bounds; ``error(name, expected, got)`` builds the error."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise error(name, "a finite number", value)
    low_bad = min is not None and (value <= min if exclusive_min else value < min)
    if low_bad or (max is not None and value > max):
        lo = "-inf" if min is None else min
        hi = "inf" if max is None else max
        bracket = "(" if exclusive_min else "["
        raise error(name, f"a number in {bracket}{lo}, {hi}]", value)
    return float(value)
