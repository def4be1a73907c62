"""Shared helpers for reading TOML parameter and scenario files.

They turn every kind of bad input into a :class:`~auvsim.core.errors.ConfigError`
that names the file and the field: TOML syntax errors keep the parser's line
and column, unknown keys get a close-match suggestion, numbers are checked to
be real and finite.
"""

from __future__ import annotations

import dataclasses
import math
import os
import stat
import tomllib
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from auvsim.core.errors import ConfigError, ConfigTypeError, suggest, unknown_name

__all__ = [
    "read_toml",
    "preset_names",
    "resolve_preset",
    "as_float",
    "as_vector",
    "as_array",
    "as_callable",
    "check_keys",
]


#: Largest TOML file read [bytes]; parameter and scenario files are a few kilobytes.
MAX_TOML_BYTES = 16 * 1024 * 1024


def _what_it_is(mode: int) -> str:
    """Why a path of this ``st_mode`` is not a file to read, for messages."""
    if stat.S_ISDIR(mode):
        return "is a directory, not a file"
    kinds = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
             (stat.S_ISFIFO, "a pipe"), (stat.S_ISSOCK, "a socket"))
    return f"is not a regular file ({next((name for test, name in kinds if test(mode)), 'a special file')})"


def read_toml(source: str | Path) -> dict[str, Any]:
    """Parse a TOML file, raising :class:`ConfigError` with its line number on bad syntax.

    Every error names the file and says what is wrong with it: missing, a
    directory or another non-regular file (``/dev/null``, a pipe), larger than
    :data:`MAX_TOML_BYTES`, not UTF-8 text, invalid TOML, or nested too deeply
    to parse.
    """
    path = Path(source)
    mode, data = None, b""
    try:
        # O_NONBLOCK: opening a named pipe must not wait for a writer (it is refused below).
        with os.fdopen(os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)), "rb") as fh:
            info = os.fstat(fh.fileno())
            mode, size = info.st_mode, info.st_size
            if stat.S_ISREG(mode) and size <= MAX_TOML_BYTES:
                data = fh.read(size + 1)  # read(n) allocates n bytes, so ask for what is there (+1: grown?)
                if len(data) > size:
                    data += fh.read(MAX_TOML_BYTES + 1 - len(data))
            elif stat.S_ISREG(mode):
                data = None  # too large: refused below, unread
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file", field=str(path)) from None
    except IsADirectoryError:
        mode = stat.S_IFDIR
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}", field=str(path)) from None
    except ValueError:  # an embedded NUL character
        raise ConfigError(f"{str(path)!r}: not a valid file name", field=str(path)) from None
    if not stat.S_ISREG(mode):
        raise ConfigError(f"{path}: {_what_it_is(mode)}", field=str(path))
    if data is None or len(data) > MAX_TOML_BYTES:
        raise ConfigError(f"{path}: too large for a TOML parameter file (more than {MAX_TOML_BYTES} bytes)",
                          field=str(path))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
                          "TOML files must be UTF-8", field=str(path)) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: invalid TOML: {exc}", field=str(path)) from None
    except RecursionError:  # the parser recurses once per level of nested arrays and inline tables
        raise ConfigError(f"{path}: invalid TOML: arrays or inline tables nested too deeply",
                          field=str(path)) from None


def _data_dir(kind: str):
    return resources.files("auvsim") / "data" / kind


def preset_names(kind: str) -> list[str]:
    """Names of the presets shipped in ``auvsim/data/<kind>/``."""
    return sorted(
        entry.name[: -len(".toml")]
        for entry in _data_dir(kind).iterdir()
        if entry.name.endswith(".toml")
    )


def resolve_preset(name_or_path: str | Path, kind: str, label: str | None = None) -> Path:
    """Map a preset name or a file path to a readable path.

    A string that names a shipped preset wins; anything else is taken as a
    path.  An unknown name that is not a file raises with a suggestion.
    ``label`` names one item of the kind in messages (default: ``kind`` without its last letter).
    """
    what = label or kind[:-1]
    field = what.split()[-1]  # "6-DOF vehicle" -> the field "vehicle"
    if not isinstance(name_or_path, (str, Path)):
        raise ConfigTypeError(
            f"{what} must be a preset name or a path, got {type(name_or_path).__name__}",
            field=field,
        )
    names = preset_names(kind)
    text = str(name_or_path)
    if text in names:
        return Path(str(_data_dir(kind) / f"{text}.toml"))
    path = Path(text)
    try:
        mode = path.stat().st_mode
    except (FileNotFoundError, NotADirectoryError):  # a misspelt preset or a missing file, below
        mode = None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}", field=field) from None
    except ValueError:  # an embedded NUL character
        raise ConfigError(f"{text!r}: not a valid file name", field=field) from None
    if mode is not None:
        if stat.S_ISREG(mode):
            return path
        raise ConfigError(f"{path}: {_what_it_is(mode)}", field=field)
    if path.suffix == ".toml" or "/" in text or "\\" in text:
        raise ConfigError(f"{path}: no such file", field=field)
    raise ConfigError(
        f"unknown {what} '{text}'{suggest(text, names)}; presets: {', '.join(names)}",
        field=field,
    )


def as_float(value: Any, field: str, *, positive: bool = False, nonneg: bool = False,
             max_abs: float | None = None) -> float:
    """Check that ``value`` is a real, finite number and return it as float.

    ``max_abs`` bounds its magnitude: a larger value is refused with a
    :class:`ConfigError` naming ``field`` (used where a number that large would
    overflow the arithmetic that follows).
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            import numpy as np

            if isinstance(value, np.generic) and np.isrealobj(value) and not isinstance(value, np.bool_):
                value = float(value)
            else:
                raise TypeError
        except (TypeError, ValueError):  # ValueError: a NumPy string that is not a number
            raise ConfigTypeError(
                f"{field} must be a number, got {value!r} ({type(value).__name__})", field=field
            ) from None
        except OverflowError:  # a NumPy integer beyond the float range
            raise ConfigError(f"{field} must be finite, got {value}", field=field) from None
    try:
        value = float(value)
    except OverflowError:  # a Python int beyond the float range (10**400)
        raise ConfigError(f"{field} must be finite, got an integer of {len(str(abs(value)))} digits",
                          field=field) from None
    if not math.isfinite(value):
        raise ConfigError(f"{field} must be finite, got {value}", field=field)
    if positive and value <= 0:
        raise ConfigError(f"{field} must be > 0, got {value}", field=field)
    if nonneg and value < 0:
        raise ConfigError(f"{field} must be >= 0, got {value}", field=field)
    if max_abs is not None and abs(value) > max_abs:
        raise ConfigError(f"{field} must be at most {max_abs:g} in magnitude, got {value:g}", field=field)
    return value


def as_vector(value: Any, field: str, length: int, *, allow_inf: bool = False) -> tuple[float, ...]:
    """Check a list of ``length`` real numbers (finite unless ``allow_inf``)."""
    import numpy as np

    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable) and not isinstance(value, np.ndarray):
        raise ConfigTypeError(f"{field} must be a list of {length} numbers, got {value!r}", field=field)
    items = list(np.asarray(value, dtype=object).ravel()) if isinstance(value, np.ndarray) else list(value)
    if len(items) != length:
        raise ConfigError(f"{field} must have {length} entries, got {len(items)}", field=field)
    out = []
    for i, item in enumerate(items):
        if allow_inf and isinstance(item, (int, float)) and not isinstance(item, bool) and math.isinf(item):
            out.append(float(item))
        else:
            out.append(as_float(item, f"{field}[{i}]"))
    return tuple(out)


def as_array(value: Any, field: str, *shapes: tuple[int, ...], finite: bool = True):
    """A new float64 array of one of ``shapes`` (real numbers, finite unless ``finite=False``).

    Raises
    ------
    ConfigTypeError
        For something that is not an array of real numbers (None, a string, complex numbers).
    ConfigError
        For the wrong shape, or a non-finite entry when ``finite``.
    """
    import numpy as np

    def refuse():
        return ConfigTypeError(f"{field} must be an array of real numbers, got {value!r}", field=field)

    if value is None or isinstance(value, (str, bytes, Mapping)):
        raise refuse()
    try:
        kind = np.asarray(value).dtype.kind
        if kind not in "iufO":  # booleans, strings, complex numbers...
            raise refuse()
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):  # ragged, or objects that are not numbers
        raise refuse() from None
    if arr.shape not in shapes:
        wanted = " or ".join(str(s) for s in shapes)
        raise ConfigError(f"{field} must have shape {wanted}, got {arr.shape}", field=field)
    if finite and not np.all(np.isfinite(arr)):
        raise ConfigError(f"{field} must be finite, got {arr.tolist()}", field=field)
    return arr


def as_callable(value: Any, field: str, *, optional: bool = True):
    """``value`` when it is callable (or None when ``optional``), else a ConfigTypeError naming ``field``."""
    if value is None and optional:
        return None
    if not callable(value):
        raise ConfigTypeError(f"{field} must be callable{' or None' if optional else ''}, got {value!r}",
                              field=field)
    return value


def check_keys(
    table: Mapping[str, Any],
    allowed: Iterable[str],
    where: str,
    *,
    required: Iterable[str] = (),
    elsewhere: Mapping[str, str] | None = None,
) -> None:
    """Raise for unknown or missing keys of one TOML table.

    ``elsewhere`` maps keys that belong to another table to that table's
    name, so that a key in the wrong section gets a precise hint.
    """
    allowed = list(allowed)
    if not isinstance(table, Mapping):
        raise ConfigTypeError(f"{where} must be a table, got {table!r}", field=where)
    prefix = f"{where}." if where else ""
    for key in table:
        if key not in allowed:
            if elsewhere and key in elsewhere:
                raise ConfigError(
                    f"unknown key '{prefix}{key}': it belongs in [{elsewhere[key]}]",
                    field=f"{prefix}{key}",
                )
            raise ConfigError(
                f"unknown key '{prefix}{key}'{suggest(key, allowed + list(elsewhere or {}))}",
                field=f"{prefix}{key}",
            )
    for key in required:
        if key not in table:
            raise ConfigError(f"missing key '{prefix}{key}'", field=f"{prefix}{key}")


def build_from_table(table: Mapping[str, Any], registry: Mapping[str, type], what: str):
    """Build a registered component from a TOML table ``{kind = "...", field = ...}``.

    Parameters
    ----------
    table : mapping
        Must contain ``kind``; the other keys are the dataclass fields of the
        registered class.
    registry : mapping
        ``kind -> class``.
    what : str
        Table name used in messages (``"current"``).
    """
    if not isinstance(table, Mapping):
        raise ConfigTypeError(f"{what} must be a table with a 'kind' key, got {table!r}", field=what)
    data = dict(table)
    kind = data.pop("kind", None)
    if kind is None:
        raise ConfigError(f"{what}.kind is missing; choose one of: {', '.join(registry)}", field=f"{what}.kind")
    if kind not in registry:
        raise unknown_name(what, str(kind), registry)
    cls = registry[kind]
    check_keys(data, [f.name for f in dataclasses.fields(cls)], what)
    return cls(**data)


class FrozenMap(Mapping):
    """An immutable, hashable and picklable mapping (frozen dataclasses hold these, not dicts)."""

    __slots__ = ("_data",)

    def __init__(self, data: Mapping[str, Any] | Iterable[tuple[str, Any]] = ()) -> None:
        self._data = dict(data)

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        return hash(frozenset(self._data.items()))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Mapping) and self._data == dict(other)

    def __repr__(self) -> str:
        return f"FrozenMap({self._data!r})"

    def __reduce__(self):
        return (FrozenMap, (self._data,))
