"""The models shipped with flexwing (the decks under ``models/``)."""

from . import _native
from .deck import Deck, _overrides

_BUILTIN = {key: (text, name) for key, text, name in _native.builtin_decks()}


def patil_wing(set=None):
    """The Patil HALE wing (16 m, 8 elements, 6 inflow states; ``models/patil-wing.toml``)."""
    text, name = _BUILTIN["patil_wing"]
    return Deck(text, name, _overrides(set))


def patil_aircraft(set=None):
    """The complete Patil HALE aircraft, free flying (``models/patil-aircraft.toml``)."""
    text, name = _BUILTIN["patil_aircraft"]
    return Deck(text, name, _overrides(set))


def pazy_wing(set=None):
    """The Technion Pazy wing with its skin, as in the wind tunnel (AePW3; 0.55 m, 15
    elements, clamped; ``models/pazy-wing.toml``, docs/pazy.md)."""
    text, name = _BUILTIN["pazy_wing"]
    return Deck(text, name, _overrides(set))


def pazy_wing_noskin(set=None):
    """The Pazy wing without its skin (``models/pazy-wing-noskin.toml``)."""
    text, name = _BUILTIN["pazy_wing_noskin"]
    return Deck(text, name, _overrides(set))
