"""Typed, validating access to one TOML table, with errors that name file and field."""
from __future__ import annotations

import difflib
import re
from typing import Any, Callable, Iterable, Sequence, TypeVar

from cpva_mbs.core.errors import ModelError
from cpva_mbs.model import checks

_T = TypeVar("_T")
_MISSING = object()
_QUOTED = re.compile(r"'([A-Za-z_][A-Za-z0-9_]*)'")
TYPO_CUTOFF = 0.8
"""Similarity (difflib ratio) above which an unknown key is taken for a misspelt field name:
'lenght' / 'length' 0.83, 'speed_rmp' / 'speed_rpm' 0.89; the closest pair of distinct field
names of one table in docs/model-files.md ('stiffness' / 'stop_stiffness') is 0.78."""


class Section:
    """One TOML table being read: every getter validates, :meth:`done` rejects unknown keys.

    Parameters
    ----------
    data : dict
        The table's content.
    path : str
        Dotted TOML path of the table (``"rotor"``, ``"absorbers[1]"``); ``""`` for the root.
    source : str or None
        File the table came from, for messages.
    """

    def __init__(self, data: dict, path: str, source: str | None):
        self.data = data
        self.path = path
        self.source = source
        self._used: set[str] = set()

    # -- helpers -------------------------------------------------------------------------
    def field(self, key: str) -> str:
        """Dotted path of ``key`` in this table."""
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str | None, message: str) -> ModelError:
        """A :class:`ModelError` for ``key`` (or for the table itself when ``key`` is None).

        When the error is about a field that is absent (``key``, or a field the message quotes)
        and the table holds an unknown key that reads like a misspelling of it ("lenght" for
        "length"), the error names that key as unknown first, with "did you mean": the
        misspelling is the cause, the missing field only its consequence.
        """
        typo = self._typo_for(key, message)
        if typo is not None:
            wrong, right = typo
            return ModelError(f"unknown field; did you mean {right!r}? ({self.field(key) if key else self.path}: "
                              f"{message})", source=self.source, field=self.field(wrong))
        return ModelError(message, source=self.source, field=self.field(key) if key else (self.path or None))

    def _typo_for(self, key: str | None, message: str) -> tuple[str, str] | None:
        """``(present key, absent field)`` when a key of this table not asked for yet reads like
        a misspelling of an absent field the error is about; else None."""
        if key is not None and key in self.data:  # about a value that is there, not a missing field
            return None
        wanted = ([key] if key else []) + _QUOTED.findall(message)
        absent = [k for k in dict.fromkeys(wanted) if k not in self.data]
        if not absent:
            return None
        for present in self.data:
            if present in self._used or not isinstance(present, str):
                continue
            near = difflib.get_close_matches(present, absent, n=1, cutoff=TYPO_CUTOFF)
            if near:
                return present, near[0]
        return None

    def construct(self, factory: Callable[..., _T], *args: Any, **kwargs: Any) -> _T:
        """``factory(*args, **kwargs)`` (a model class built from this table's values); a
        :class:`ModelError` of its constructor is placed in this table (its ``field``, the
        name of a field of the table, becomes the field's dotted path), any other
        ``ValueError`` is reported for the table itself."""
        try:
            return factory(*args, **kwargs)
        except ModelError as exc:
            raise self.error(exc.field, exc.reason) from None
        except ValueError as exc:
            raise self.error(None, str(exc)) from None

    def has(self, key: str) -> bool:
        return key in self.data

    def _get(self, key: str, default: Any) -> Any:
        self._used.add(key)
        if key in self.data:
            return self.data[key]
        if default is _MISSING:
            # error() names a close misspelling as the unknown field; a looser match is a hint
            near = difflib.get_close_matches(key, [k for k in self.data if k not in self._used], n=1)
            tip = f" (found {near[0]!r}: misspelt?)" if near else ""
            raise self.error(key, f"missing required field{tip}")
        return default

    # -- getters -------------------------------------------------------------------------
    def raw(self, key: str, default: Any = _MISSING) -> Any:
        """The field's TOML value unchecked (for fields of mixed type that the caller
        validates itself), marked as used; ``default`` when absent."""
        return self._get(key, default)

    def number(
        self,
        key: str,
        default: Any = _MISSING,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        minimum: float | None = None,
        maximum: float | None = None,
        unit: str = "",
    ) -> float | None:
        """A finite real number (TOML int or float); ``default`` when absent (may be None)."""
        value = self._get(key, default)
        if value is None and default is None and key not in self.data:
            return None
        return self._check_number(key, value, positive, nonnegative, minimum, maximum, unit)

    def _check_number(self, key, value, positive, nonnegative, minimum, maximum, unit, what="") -> float:
        try:
            return checks.number(value, key, positive=positive, nonnegative=nonnegative, minimum=minimum,
                                 maximum=maximum, unit=unit, what=what)
        except ModelError as exc:
            raise self.error(key, exc.reason) from None

    def integer(self, key: str, default: Any = _MISSING, *, minimum: int | None = None) -> int:
        """An integer (TOML int; a float like 2.0 is rejected, it is almost always a typo)."""
        value = self._get(key, default)
        try:
            return checks.integer(value, key, minimum=minimum)
        except ModelError as exc:
            raise self.error(key, exc.reason) from None

    def string(self, key: str, default: Any = _MISSING, *, choices: Sequence[str] | None = None) -> str | None:
        """A string, optionally one of ``choices``."""
        value = self._get(key, default)
        if value is None and default is None:
            return None
        try:
            return checks.string(value, key, choices=choices)
        except ModelError as exc:
            raise self.error(key, exc.reason) from None

    def boolean(self, key: str, default: Any = _MISSING) -> bool:
        value = self._get(key, default)
        try:
            return checks.boolean(value, key)
        except ModelError as exc:
            raise self.error(key, exc.reason) from None

    def numbers(
        self,
        key: str,
        default: Any = _MISSING,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        length: int | None = None,
        nonempty: bool = True,
        unit: str = "",
    ) -> tuple[float, ...] | None:
        """A list of finite numbers, optionally of a given length."""
        value = self._get(key, default)
        if key not in self.data:
            return default
        if not isinstance(value, list):  # TOML gives lists; a tuple is no TOML value
            raise self.error(key, f"expected a list of numbers, got {value!r} ({type(value).__name__})")
        try:
            return checks.numbers(value, key, positive=positive, nonnegative=nonnegative, length=length,
                                  nonempty=nonempty, unit=unit)
        except ModelError as exc:
            raise self.error(key, exc.reason) from None

    def section(self, key: str, *, required: bool = True) -> "Section | None":
        """A sub-table."""
        value = self._get(key, _MISSING if required else None)
        if value is None:
            return None
        if not isinstance(value, dict):
            raise self.error(key, f"expected a table [{self.field(key)}], got {type(value).__name__}")
        return Section(value, self.field(key), self.source)

    def sections(self, key: str) -> list["Section"]:
        """An array of tables (``[[key]]``), possibly empty."""
        value = self._get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(key, f"expected an array of tables [[{self.field(key)}]]")
        return [Section(v, f"{self.field(key)}[{i}]", self.source) for i, v in enumerate(value)]

    def done(self, extra_allowed: Iterable[str] = ()) -> None:
        """Reject keys that no getter asked for (misspelt or unsupported fields)."""
        allowed = self._used | set(extra_allowed)
        for key in self.data:
            if key not in allowed:
                hint = difflib.get_close_matches(key, sorted(allowed), n=1)
                tip = f"; did you mean {hint[0]!r}?" if hint else ""
                known = ", ".join(sorted(allowed)) or "none"
                raise self.error(key, f"unknown field{tip} (known fields here: {known})")


TOO_DEEP = ("arrays or inline tables nested too deeply to read (beyond the parser's recursion limit; "
            "a model or study file needs at most a few levels)")
"""Why a TOML text whose nesting exhausts the parser's recursion is refused."""


def read_toml(path, what: str = "model file") -> dict:
    """The parsed content of the TOML file ``path`` (a model or study file).

    Raises
    ------
    ModelError
        Naming the file, for a missing file, a folder, an unreadable file, text that is not
        UTF-8 or a TOML syntax error (with its line); ``what`` names the kind of file.
    """
    import tomllib
    from pathlib import Path

    path = Path(path)
    source = str(path)
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise ModelError(f"{what} not found", source=source) from None
    except IsADirectoryError:
        raise ModelError(f"is a folder, not a {what} (give the path of a .toml file)", source=source) from None
    except OSError as exc:
        raise ModelError(f"cannot read {what} ({exc.strerror})", source=source) from None
    try:
        return tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ModelError(f"not UTF-8 text ({exc})", source=source) from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"TOML syntax error: {exc}", source=source) from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise ModelError(TOO_DEEP, source=source) from None
