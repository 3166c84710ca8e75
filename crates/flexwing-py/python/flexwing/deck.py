"""Decks: the model and its operating point, as the command line reads them."""

import json
import math
import os

from . import _native


def _literal(value, where):
    """A Python value as the text of a ``--set PATH=VALUE`` override (a TOML value)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise TypeError(f"set[{where!r}]: {value} is not a finite number")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_literal(v, where) for v in value) + "]"
    if isinstance(value, dict):
        items = ", ".join(f"{json.dumps(str(k))} = {_literal(v, where)}" for k, v in value.items())
        return "{" + items + "}"
    if hasattr(value, "item"):  # numpy scalars
        return _literal(value.item(), where)
    raise TypeError(f"set[{where!r}]: cannot write a {type(value).__name__} into a deck")


def _overrides(set):
    """``set`` (a dict path -> value, or a list of ``"path=value"`` strings) as override strings."""
    if set is None:
        return []
    if isinstance(set, dict):
        return [f"{path}={_literal(value, path)}" for path, value in set.items()]
    if isinstance(set, str):
        return [set]
    return [str(s) for s in set]


class Deck:
    """A checked deck: its TOML text, the name its errors carry and its overrides.

    A deck is checked completely (its mesh too) when it is made, so that a wrong field is a
    :class:`flexwing.DeckError` here, not later. Decks are immutable and picklable (they travel
    to worker processes as their text): :meth:`with_set` gives a changed copy.
    """

    __slots__ = ("_text", "_name", "_overrides")

    def __init__(self, text, name="<deck>", overrides=()):
        self._text = str(text)
        self._name = str(name)
        self._overrides = tuple(overrides)
        _native.check_deck(self._text, self._name, list(self._overrides))

    # -- construction ---------------------------------------------------------------------
    @classmethod
    def load(cls, path, set=None):
        """Read a deck file; ``set`` holds overrides as ``{"wing.elements": 32}`` or
        ``["wing.elements=32"]`` (the command line's ``--set``)."""
        path = os.fspath(path)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            from .errors import DeckError

            raise DeckError(path, "", f"cannot read the deck: {e}") from None
        return cls(text, path, _overrides(set))

    @classmethod
    def from_toml(cls, text, name="<toml>", set=None):
        """A deck from TOML text."""
        return cls(text, name, _overrides(set))

    @classmethod
    def from_dict(cls, data, name="<dict>", set=None):
        """A deck from a dict of its fields (nested as in the TOML file)."""
        try:
            encoded = json.dumps(data, allow_nan=False)
        except (TypeError, ValueError) as e:
            from .errors import DeckError

            raise DeckError(name, "", f"not a deck: {e}") from None
        return cls(_native.toml_from_json(encoded, name), name, _overrides(set))

    # -- use ------------------------------------------------------------------------------
    def with_set(self, set):
        """A copy with more overrides, applied after this deck's own."""
        return Deck(self._text, self._name, self._overrides + tuple(_overrides(set)))

    def number(self, path):
        """The number at an override path (``"wing.section.GJ"``) after the overrides."""
        return _native.number_at(self._text, self._name, list(self._overrides), path)

    @property
    def text(self):
        """The TOML text, before the overrides."""
        return self._text

    @property
    def name(self):
        """The file name the deck's errors carry."""
        return self._name

    @property
    def overrides(self):
        """The overrides, as ``path=value`` strings."""
        return list(self._overrides)

    def _source(self):
        return (self._text, self._name, list(self._overrides))

    def __reduce__(self):
        return (Deck, (self._text, self._name, self._overrides))

    def __eq__(self, other):
        return isinstance(other, Deck) and self._source() == other._source()

    def __hash__(self):
        return hash((self._text, self._name, self._overrides))

    def __repr__(self):
        extra = f", set={list(self._overrides)!r}" if self._overrides else ""
        return f"Deck({self._name!r}{extra})"
