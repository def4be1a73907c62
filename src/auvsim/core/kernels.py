"""Scalar kernels: one definition of a component's arithmetic for both engines.

A *kernel* is a plain Python function written in the subset of Python that
Numba compiles (scalars, ``math``, indexing and loops over arrays passed in; no
allocation, no objects).  It is marked with :func:`kernel` and lives in its
component's module, beside the component's configuration.

* The reference engine calls it as it is, on Python lists: it is ordinary
  Python, so it runs without a compiler and can be stepped through in a
  debugger.
* The compiled engine calls :func:`compiled`, which compiles it with Numba
  (inlined into the closed loop) after compiling, the same way, every kernel
  it calls.

So the arithmetic exists once; the two engines differ only in who runs it.
This module does not import Numba until :func:`compiled` is called, so the
components that define kernels can be imported without it.
"""

from __future__ import annotations

import hashlib
import inspect
import types
from collections.abc import Callable, Iterable

__all__ = ["kernel", "is_kernel", "compiled", "kernel_closure", "source_stamp", "block_layout", "dispatcher"]

_MARK = "__auvsim_kernel__"
_OUTLINED = "__auvsim_outlined__"
# the compiled twins, by kernel (a kernel is compiled once per process)
_TWINS: dict[Callable, object] = {}


def kernel(func: Callable) -> Callable:
    """Mark ``func`` as a scalar kernel (see the module docstring) and return it unchanged."""
    if not isinstance(func, types.FunctionType):
        raise TypeError(f"kernel: {func!r} is not a Python function")
    setattr(func, _MARK, True)
    return func


def outlined(func: Callable) -> Callable:
    """Mark kernel ``func`` to be compiled as a function of its own, called rather than inlined.

    For a large kernel called from several places of a compiled loop: inlined, each call site
    would be compiled again.
    """
    if not is_kernel(func):
        raise TypeError(f"outlined: {getattr(func, '__qualname__', func)!r} is not marked as a kernel")
    setattr(func, _OUTLINED, True)
    return func


def is_kernel(obj: object) -> bool:
    """True when ``obj`` was marked with :func:`kernel`."""
    return isinstance(obj, types.FunctionType) and getattr(obj, _MARK, False)


def _called_kernels(func: Callable) -> list[Callable]:
    """The kernels that ``func`` names among its globals, in the order of its code's names."""
    names = func.__code__.co_names
    found = []
    for name in names:
        value = func.__globals__.get(name)
        if is_kernel(value) and value not in found:
            found.append(value)
    return found


def kernel_closure(funcs: Iterable[Callable]) -> list[Callable]:
    """``funcs`` and every kernel they call, directly or not, each once, callees first."""
    order: list[Callable] = []
    seen: set[int] = set()

    def visit(f: Callable, depth: int) -> None:
        if depth > 64:  # kernels do not recurse; a cycle this deep is a mistake in the code
            raise RecursionError(f"kernel {f.__qualname__} calls kernels more than 64 deep")
        if id(f) in seen:
            return
        seen.add(id(f))
        for callee in _called_kernels(f):
            visit(callee, depth + 1)
        order.append(f)

    for f in funcs:
        visit(f, 0)
    return order


def compiled(func: Callable):
    """The Numba-compiled twin of kernel ``func``, to be inlined into its caller.

    The twin is ``func``'s own code with the kernels it calls replaced by
    their compiled twins, compiled with ``njit(inline="always")`` (``njit(_nrt=False)``,
    without Numba's reference-counted runtime, for a kernel marked :func:`outlined`: it must not
    allocate).  It is built once per process.
    """
    if func in _TWINS:
        return _TWINS[func]
    if not is_kernel(func):
        raise TypeError(f"compiled: {getattr(func, '__qualname__', func)!r} is not marked as a kernel")
    from numba import njit  # the compiled engine's dependency, imported only when it is used

    namespace = dict(func.__globals__)
    for callee in _called_kernels(func):
        for name in func.__code__.co_names:
            if namespace.get(name) is callee:
                namespace[name] = compiled(callee)
    twin = types.FunctionType(func.__code__, namespace, func.__name__, func.__defaults__, func.__closure__)
    twin.__qualname__ = func.__qualname__
    twin.__module__ = func.__module__
    # an outlined kernel is compiled without Numba's runtime (``_nrt=False``): no kernel allocates, and the
    # runtime's atomic reference counting of every array passed in took most of the 6-DOF engine's time
    _TWINS[func] = njit(_nrt=False)(twin) if getattr(func, _OUTLINED, False) else njit(inline="always")(twin)
    return _TWINS[func]


def source_stamp(items: Iterable[object]) -> int:
    """A 60-bit hash of the source of ``items`` (functions, modules or strings); 0 when a source is unavailable."""
    parts = []
    try:
        for item in items:
            parts.append(item if isinstance(item, str) else inspect.getsource(item))
    except (OSError, TypeError):
        return 0
    return int(hashlib.sha256("".join(parts).encode()).hexdigest()[:15], 16)


def block_layout(**sizes: int) -> dict[str, int]:
    """Offsets of consecutive fields of a flat parameter block, from their sizes.

    ``block_layout(gains=7, tau_max=4)`` is ``{"gains": 0, "tau_max": 7, "size": 11}``:
    a kernel's layout is declared by its sizes, never numbered by hand.
    """
    offsets, at = {}, 0
    for name, size in sizes.items():
        if not isinstance(size, int) or size < 0:
            raise ValueError(f"block_layout: size of {name} must be a non-negative int, got {size!r}")
        offsets[name] = at
        at += size
    if "size" in offsets:
        raise ValueError("block_layout: 'size' is the total, not a field name")
    offsets["size"] = at
    return offsets


def dispatcher(kernels: tuple, arguments: str, name: str = "dispatch", default: float | None = None
               ) -> tuple[Callable, str]:
    """A function ``dispatch(kind, <arguments>)`` returning ``kernels[kind](<arguments>)``, and its source.

    An unknown ``kind`` returns ``default``.

    The compiled engine composes the components of a registry with it: Numba
    has no call through a table of functions that it can inline, so the
    branch on ``kind`` is written out, one per registered kernel, generated
    from the registry rather than kept by hand.  ``kernels`` are what the
    branches call (compiled twins, or the kernels themselves).
    """
    if not arguments.replace(",", " ").replace("_", "").replace(" ", "").isalnum():
        raise ValueError(f"dispatcher: arguments must be a list of names, got {arguments!r}")
    if default is not None and not isinstance(default, float):
        raise TypeError(f"dispatcher: default must be a float or None, got {default!r}")
    lines = [f"def {name}(kind, {arguments}):"]
    for i in range(len(kernels)):
        lines.append(f"    {'if' if i == 0 else 'elif'} kind == {i}:")
        lines.append(f"        return _k{i}({arguments})")
    lines.append(f"    return {default!r}")
    source = "\n".join(lines) + "\n"
    namespace = {f"_k{i}": k for i, k in enumerate(kernels)}
    exec(compile(source, f"<auvsim {name}>", "exec"), namespace)  # noqa: S102 - generated from a registry
    return namespace[name], source
