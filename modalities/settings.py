"""Settings declared once: each key of a file's section with its type, bounds, default and
meaning, in the module that owns the section.

A section's reader reads its keys through the declaration (:meth:`Keys.read`), so the
default and the bounds a value is checked against are the ones written here, and the errors
are :class:`~modalities.schema.Section`'s (file, line and column, key, what was expected).
The key reference in ``config/README.md`` is generated from the same declarations
(``python -m app keys``), and a test keeps it so: the documentation cannot drift from what
the loader accepts.

Example::

    SNAP = Keys("snap", "Snap-to-target: how a gesture or a word selects.",
                Integer("samples", 15, "gesture points averaged for a selection", min=1, max=1000),
                Number("radius", 0.05, "every sample this close to their mean", "m", min=0.0))
    samples = SNAP.read(section, "samples")
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from modalities.schema import _MISSING, Section

REQUIRED: Any = object()  # a key without a default: the file must give it
_AS_DECLARED: Any = object()


@dataclass(frozen=True)
class Key:
    """One key of a section.

    Attributes:
        name: the key in the file (``radius``).
        default: its value when the file leaves it out; :data:`REQUIRED`: the file must
            give it.
        doc: what it means, one line (the reference's "what" column).
        unit: ``m``, ``s``, ``N``... (empty: none).
        shown: the default in words when the reader derives it (``buffer``); empty: the
            default itself.
    """

    name: str
    default: Any
    doc: str
    unit: str = ""
    shown: str = ""

    def read(self, s: Section, default: Any = _AS_DECLARED) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def accepts(self) -> str:
        """What the loader accepts, in words."""
        raise NotImplementedError  # pragma: no cover - abstract

    def _default(self, default: Any) -> Any:
        value = self.default if default is _AS_DECLARED else default
        return _MISSING if value is REQUIRED else value

    def default_text(self) -> str:
        if self.shown:
            return self.shown
        if self.default is REQUIRED:
            return "required"
        return _shown(self.default)


def _shown(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_shown(v) for v in value) + "]"
    if value is None:
        return "none"
    if isinstance(value, str):
        return f"`{value}`"
    return f"{value:g}" if isinstance(value, float) else str(value)


def _interval(lo: float | None, hi: float | None, exclusive_min: bool = False) -> str:
    if lo is None and hi is None:
        return ""
    left = "(" if exclusive_min else "["
    return f" in {left}{'-inf' if lo is None else _shown(lo)}, {'inf' if hi is None else _shown(hi)}]"


@dataclass(frozen=True)
class Number(Key):
    min: float | None = None
    max: float | None = None
    exclusive_min: bool = False

    def read(self, s: Section, default: Any = _AS_DECLARED, *, max: float | None = None) -> float:
        """``max``: a tighter bound the reader knows (a marker at most half the board)."""
        return s.number(self.name, self._default(default), min=self.min, max=self.max if max is None else max,
                        exclusive_min=self.exclusive_min)  # fmt: skip

    def accepts(self) -> str:
        return "number" + _interval(self.min, self.max, self.exclusive_min)


@dataclass(frozen=True)
class Integer(Key):
    min: int | None = None
    max: int | None = None

    def read(self, s: Section, default: Any = _AS_DECLARED, *, max: int | None = None) -> int:
        """``max``: a tighter bound the reader knows (``min_samples`` at most ``samples``)."""
        return s.integer(self.name, self._default(default), min=self.min, max=self.max if max is None else max)

    def accepts(self) -> str:
        return "integer" + _interval(self.min, self.max)


@dataclass(frozen=True)
class Flag(Key):
    def read(self, s: Section, default: Any = _AS_DECLARED) -> bool:
        return s.boolean(self.name, self._default(default))

    def accepts(self) -> str:
        return "true or false"


@dataclass(frozen=True)
class Choice(Key):
    choices: tuple[str, ...] = ()

    def read(self, s: Section, default: Any = _AS_DECLARED) -> str:
        return s.text(self.name, self._default(default), choices=self.choices)

    def accepts(self) -> str:
        return "one of " + ", ".join(f"`{c}`" for c in self.choices)


@dataclass(frozen=True)
class Text(Key):
    def read(self, s: Section, default: Any = _AS_DECLARED) -> str:
        return s.text(self.name, self._default(default))

    def accepts(self) -> str:
        return "text"


@dataclass(frozen=True)
class Numbers(Key):
    n: int | None = None
    min: float | None = None
    max: float | None = None

    def read(self, s: Section, default: Any = _AS_DECLARED) -> tuple[float, ...]:
        value = self._default(default)
        return s.numbers(self.name, self.n, list(value) if isinstance(value, tuple) else value, min=self.min,
                         max=self.max)  # fmt: skip

    def accepts(self) -> str:
        count = f"{self.n} numbers" if self.n is not None else "numbers"
        if self.min is not None and self.max is not None:
            return f"[{count}], each in [{_shown(self.min)}, {_shown(self.max)}]"
        if self.max is not None:
            return f"[{count}], each at most {_shown(self.max)}"
        return f"[{count}]" + ("" if self.min is None else f", each at least {_shown(self.min)}")


@dataclass(frozen=True)
class Ints(Key):
    """A list of ``n`` integers, each at least 0 (marker ids); the reader checks the rest."""

    n: int = 1

    def read(self, s: Section, default: Any = _AS_DECLARED) -> list[int]:
        value = self._default(default)
        value = s.raw(self.name, list(value) if isinstance(value, tuple) else value)
        if not (isinstance(value, list) and len(value) == self.n and
                all(isinstance(i, int) and not isinstance(i, bool) and i >= 0 for i in value)):  # fmt: skip
            raise s.error(self.name, f"{self.n} integers, each at least 0", value)
        return list(value)

    def accepts(self) -> str:
        return f"[{self.n} integers], each at least 0"


@dataclass(frozen=True)
class Texts(Key):
    def read(self, s: Section, default: Any = _AS_DECLARED) -> list[str]:
        value = self._default(default)
        return s.texts(self.name, list(value) if isinstance(value, tuple) else value)

    def accepts(self) -> str:
        return "a list of texts (or one)"


@dataclass(frozen=True)
class Nested(Key):
    """A key holding a mapping whose keys another declaration (or the text) describes."""

    def read(self, s: Section, default: Any = _AS_DECLARED) -> Section:
        value = self._default(default)
        return s.section(self.name) if value is _MISSING else s.section(self.name, value)

    def accepts(self) -> str:
        return "a mapping"

    def default_text(self) -> str:
        return "its keys' defaults" if self.default == {} else super().default_text()


@dataclass(frozen=True)
class Items(Key):
    """A key holding a list of mappings, each described under ``name[]``."""

    def read(self, s: Section, default: Any = _AS_DECLARED) -> list[Section]:
        value = self._default(default)
        return s.sections(self.name) if value is _MISSING else s.sections(self.name, list(value))

    def accepts(self) -> str:
        return f"a list of mappings (`{self.name}[]`)"


REGISTRY: dict[str, Keys] = {}  # every declared section, by its dotted path


class Keys:
    """The declared keys of one section (``snap``, ``board.markers``), registered by path.

    Args:
        path: where the section sits in the file, dotted (a list's items: ``classes[]``; a
            variant in brackets: ``perception.pose (estimator: blazepose)``).
        doc: what the section is for, one line.
        keys: its keys, in the order the reference lists them.
        register: listed in :data:`REGISTRY` (what the reference must show).
    """

    def __init__(self, path: str, doc: str, *keys: Key, register: bool = True) -> None:
        names = [k.name for k in keys]
        if len(set(names)) != len(names):
            raise ValueError(f"{path}: a key declared twice in {names}")
        if register and path in REGISTRY:
            raise ValueError(f"{path}: declared twice")
        self.path, self.doc = path, doc
        self.keys = {k.name: k for k in keys}
        if register:
            REGISTRY[path] = self

    @classmethod
    def unregistered(cls, *keys: Key) -> Keys:
        """Keys read together that the reference lists elsewhere (the operator policy's, under
        ``operator``) or not at all (``detector: none``)."""
        return cls("", "", *keys, register=False)

    def __getitem__(self, name: str) -> Key:
        return self.keys[name]

    def __iter__(self) -> Iterator[Key]:
        return iter(self.keys.values())

    def names(self) -> tuple[str, ...]:
        return tuple(self.keys)

    def default(self, name: str) -> Any:
        """The declared default of ``name`` (what a dataclass field defaults to)."""
        value = self.keys[name].default
        if value is REQUIRED:
            raise KeyError(f"{self.path}.{name} has no default")
        return value

    def read(self, s: Section, name: str, default: Any = _AS_DECLARED, **bounds: Any) -> Any:
        """``name`` from ``s``, checked as declared (``default``: one the reader derives)."""
        return self.keys[name].read(s, default, **bounds)

    def markdown(self) -> str:
        """This section's table for the key reference."""
        title = f"`{self.path}`" if self.path else "The top level"
        rows = [f"#### {title}", "", self.doc, "", "| key | accepts | default | what |", "|---|---|---|---|"]
        for k in self:
            unit = f" {k.unit}" if k.unit and k.default not in (REQUIRED, None) and not k.shown else ""
            rows.append(f"| `{k.name}` | {k.accepts()} | {k.default_text()}{unit} | {k.doc} |")
        return "\n".join(rows)


def reference(sections: Sequence[Keys]) -> str:
    """The key reference of ``sections``, in their order."""
    return "\n\n".join(k.markdown() for k in sections) + "\n"
