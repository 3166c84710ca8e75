"""Parameter studies (``flexwing study``) from Python: the same study file, the same points and
the same per-point analysis as the command line, to run in-process, on a process pool or on a
Dask cluster (a ``Study`` pickles: it travels as its text)."""

import os

from . import _native


class Study:
    """A checked study: the study file's text and name, and its deck's text and name (None for
    the built-in deck). Checked completely when made (``flexwing.StudyError``).

    ``len(study)`` points; ``study.points`` their values per ``study.paths``; a row is a dict
    with ``index``, ``params``, ``status`` ("ok", "unresolved" or "failed"), ``outputs`` (one per
    ``study.output_columns``, None where there is none) and ``message``.
    """

    __slots__ = ("_text", "_name", "_deck", "_native")

    def __init__(self, text, name="<study>", deck=None):
        self._text = str(text)
        self._name = str(name)
        self._deck = None if deck is None else (str(deck[0]), str(deck[1]))
        self._native = _native.NativeStudy(self._text, self._name, self._deck)

    @classmethod
    def load(cls, path):
        """Read a study file and the deck it names (relative to the study file), as
        ``flexwing study PATH`` does."""
        path = os.fspath(path)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            from .errors import StudyError

            raise StudyError(path, "", f"cannot read the study: {e}") from None
        deck = None
        relative = _native.NativeStudy.deck_path(text, path)
        if relative is not None:
            deck_path = os.path.join(os.path.dirname(path), relative)
            try:
                with open(deck_path, encoding="utf-8") as f:
                    deck = (f.read(), deck_path)
            except OSError as e:
                from .errors import StudyError

                raise StudyError(
                    path,
                    "deck",
                    f"cannot read the deck {deck_path} (the path is relative to the study "
                    f"file): {e}",
                ) from None
        return cls(text, path, deck)

    def __len__(self):
        return len(self._native)

    @property
    def paths(self):
        """The varied deck paths."""
        return self._native.paths()

    @property
    def points(self):
        """The points: per point, one value per path."""
        return self._native.points()

    @property
    def output_columns(self):
        """The names of each point's outputs."""
        return self._native.output_columns()

    @property
    def fingerprint(self):
        """The study's fingerprint (the CLI's study.json)."""
        return self._native.fingerprint()

    def shard(self, index, count):
        """The point indices of shard ``index`` of ``count`` (1-based, as ``--shard I/N``)."""
        return self._native.shard_points(int(index), int(count))

    def run_point(self, i):
        """Compute point ``i`` (the GIL released); a failure is a row, not an exception."""
        return self._native.run_point(int(i))

    def run(self, indices=None, threads=0):
        """Compute the points ``indices`` (default: all) on ``threads`` worker threads (0: one
        per core), rows in the order of ``indices``."""
        if indices is None:
            indices = range(len(self))
        return self._native.run([int(i) for i in indices], int(threads))

    def __reduce__(self):
        return (Study, (self._text, self._name, self._deck))

    def __repr__(self):
        return f"Study({self._name!r}, {len(self)} points)"
