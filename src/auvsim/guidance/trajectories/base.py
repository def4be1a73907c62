"""The trajectory base class: ``eta_d(t) = [x_d, y_d, z_d, psi_d]`` from a path and its heading.

Every trajectory returns the desired pose in the layout of Eq. (10) (earth-fixed
north ``x`` and east ``y`` in m, depth ``z`` in m, positive down, heading
``psi`` in rad) together with its first and second time derivatives, all from
closed-form expressions.  A kind (a subclass of :class:`Trajectory`, in its own
module of this package) gives the position ``(x, y, z)`` with three of its
derivatives and a heading reference; :class:`Trajectory` turns them into the
pose and its derivatives.

Heading
-------
``psi_d`` is the tangent heading ``atan2(y_d', x_d')`` of the horizontal path,
made continuous (unwrapped: it does not jump by 2 pi), so that

* ``psi_d' = (x' y'' - y' x'') / (x'^2 + y'^2)`` and
* ``psi_d'' = (x' y''' - y' x''') / s - psi_d' s' / s`` with
  ``s = x'^2 + y'^2`` and ``s' = 2 (x' x'' + y' y'')``,

which needs the third derivatives of ``x_d`` and ``y_d``.  Where the horizontal
speed is below :data:`SPEED_EPS` (1e-9 m/s) the tangent is undefined: there
``psi_d`` holds a heading defined by each kind (the ``heading`` of a line, the
heading of the nearest moving point of a waypoint path) and both its
derivatives are 0.  Where the horizontal path has a cusp (the horizontal
velocity passes through zero and reverses), the tangent heading jumps by pi;
no continuous choice exists there.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any, ClassVar

import numpy as np

from auvsim.core.config import as_float, as_vector
from auvsim.core.errors import ConfigError
from auvsim.core.kernels import block_layout, kernel

__all__ = ["SPEED_EPS", "Trajectory", "REFERENCE", "tangent_heading"]

#: Horizontal speed [m/s] below which the tangent heading is taken as undefined.
SPEED_EPS = 1e-9
_TWO_PI = 2.0 * math.pi
_STILL = SPEED_EPS * SPEED_EPS

#: The reference row that a path kernel writes and a control law reads: eta_d, its first and second
#: derivatives (each x, y, z, psi) and the horizontal jerk (the third derivatives of x_d and y_d).
REFERENCE = block_layout(eta=4, eta_dot=4, eta_ddot=4, jerk=2)


@kernel
def tangent_heading(ref, reference, still):
    """The tangent heading of the path in the reference row ``ref``, and its derivatives, into ``ref``.

    ``psi_d = atan2(y_d', x_d')`` on the 2 pi branch nearest ``reference``
    (a continuous heading within pi of it), ``psi_d'`` and ``psi_d''`` from
    the path's derivatives; ``reference`` and zero rates where the squared
    horizontal speed is below ``still`` [m^2/s^2].

    Written without a branch, so that it runs on scalars (both engines' loops)
    and on arrays (a whole time grid at once in :meth:`Trajectory.evaluate`):
    the still case is selected by multiplying with 0 or 1, which is exact for
    finite values, and the denominator is kept at least ``still``.
    """
    vx = ref[4]
    vy = ref[5]
    ax = ref[8]
    ay = ref[9]
    sq = vx * vx + vy * vy
    moving = 1.0 * (sq >= still)
    den = np.maximum(sq, still)
    raw = np.arctan2(vy, vx)
    d1 = (vx * ay - vy * ax) / den
    d2 = ((vx * ref[13] - vy * ref[12]) - d1 * 2.0 * (vx * ax + vy * ay)) / den
    ref[3] = moving * (raw + _TWO_PI * np.rint((reference - raw) / _TWO_PI)) + (1.0 - moving) * reference
    ref[7] = moving * d1
    ref[11] = moving * d2


def _tangent_heading(
    d1: np.ndarray, d2: np.ndarray, d3: np.ndarray, reference: np.ndarray
) -> np.ndarray:
    """Tangent heading and its two derivatives from the path derivatives.

    Parameters
    ----------
    d1, d2, d3 : ndarray, shape (N, 3)
        First, second and third time derivatives of ``(x, y, z)``
        [m/s, m/s^2, m/s^3].
    reference : ndarray, shape (N,)
        A continuous heading [rad] within pi of the tangent heading; it picks
        the 2 pi branch, and it is the heading where the horizontal speed is
        below :data:`SPEED_EPS`.

    Returns
    -------
    ndarray, shape (3, N)
        ``psi_d`` [rad], ``psi_d'`` [rad/s] and ``psi_d''`` [rad/s^2].
    """
    vx, vy = d1[:, 0], d1[:, 1]
    ax, ay = d2[:, 0], d2[:, 1]
    s = vx * vx + vy * vy
    raw = np.arctan2(vy, vx)
    out = np.empty((3, s.size))
    out[0] = raw + _TWO_PI * np.round((reference - raw) / _TWO_PI)
    with np.errstate(divide="ignore", invalid="ignore"):
        out[1] = (vx * ay - vy * ax) / s
        out[2] = ((vx * d3[:, 1] - vy * d3[:, 0]) - out[1] * 2.0 * (vx * ax + vy * ay)) / s
    still = s < SPEED_EPS * SPEED_EPS
    if still.any():
        out[0, still] = reference[still]
        out[1:, still] = 0.0
    return out


def _plain(value: Any) -> Any:
    """A field value as TOML-ready Python data: tuples become lists."""
    if isinstance(value, tuple):
        return [_plain(item) for item in value]
    return value


class Trajectory:
    """Base class of the reference trajectories.

    A subclass is a frozen dataclass with a registry name :attr:`kind`; it
    provides the path derivatives and a heading reference, and this class turns
    them into ``(eta_d, eta_d_dot, eta_d_ddot)``.
    """

    #: Registry name, the ``kind`` key of a scenario's trajectory table.
    kind: ClassVar[str] = ""
    #: The path's scalar kernel ``path(p, q, t, ref) -> heading`` (see :meth:`kernel_inputs`), or None
    #: for a kind that provides :meth:`_derivatives` and :meth:`_heading_reference` instead.  Set it
    #: with ``kernel = staticmethod(path)`` and no annotation.
    kernel = None

    def kernel_inputs(self) -> tuple[tuple[float, ...], tuple[int, ...]]:
        """The float and integer blocks that :attr:`kernel` reads, in the kind's own layout.

        The kernel writes the path's position, velocity, acceleration
        ([0:3], [4:7], [8:11] of the :data:`REFERENCE` row) and horizontal
        jerk [12:14] at time ``t`` and returns a continuous heading within pi
        of the tangent heading (the heading where the path stands still);
        :func:`tangent_heading` does the rest, in both engines.
        """
        raise NotImplementedError  # pragma: no cover - a kind with a kernel defines it

    # -- what a subclass provides ---------------------------------------------------------
    def _derivatives(self, t: np.ndarray) -> np.ndarray:
        """Position ``(x, y, z)`` and its first three time derivatives.

        Parameters
        ----------
        t : ndarray, shape (N,)
            Time [s].

        Returns
        -------
        ndarray, shape (4, N, 3)
            ``[p, p', p'', p''']`` in m, m/s, m/s^2, m/s^3.
        """
        raise NotImplementedError

    def _heading_reference(self, t: np.ndarray) -> np.ndarray:
        """A continuous heading [rad] within pi of the tangent heading at ``t``, shape (N,)."""
        raise NotImplementedError

    @property
    def moves_depth(self) -> bool:
        """True when ``z_d`` is not constant (the reference needs heave control)."""
        raise NotImplementedError

    # -- shared behaviour -----------------------------------------------------------------
    def evaluate(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired pose and its first two time derivatives.

        Parameters
        ----------
        t : float or ndarray, shape (N,)
            Time [s].

        Returns
        -------
        eta_d, eta_d_dot, eta_d_ddot : ndarray, shape (4,) or (N, 4)
            ``[x, y, z, psi]`` in the layout of Eq. (10) [m, m, m, rad], its
            first derivative [m/s, rad/s] and second derivative [m/s^2, rad/s^2].
        """
        t_arr = np.asarray(t, dtype=float)
        flat = t_arr.reshape(-1)
        shape = t_arr.shape + (4,)
        if type(self).kernel is not None and type(self)._derivatives is Trajectory._derivatives:
            # (a subclass that provides its own derivatives keeps them, kernel or not)
            rows = self._kernel_rows(flat)
            return (rows[:, 0:4].reshape(shape), rows[:, 4:8].reshape(shape), rows[:, 8:12].reshape(shape))
        p = self._derivatives(flat)
        psi = _tangent_heading(p[1], p[2], p[3], self._heading_reference(flat))
        out = np.concatenate((p[:3], psi[:, :, None]), axis=2)
        return out[0].reshape(shape), out[1].reshape(shape), out[2].reshape(shape)

    def _kernel_rows(self, t: np.ndarray) -> np.ndarray:
        """Reference rows (:data:`REFERENCE`) at the times ``t`` from the kind's kernel, run in Python.

        The kernel is called once, on the whole array ``t``: a path kernel is
        arithmetic without branches, so each entry of the row becomes an array
        over ``t`` (or a constant).
        """
        path = type(self).kernel
        p, q = self.kernel_inputs()
        row: list = [0.0] * REFERENCE["size"]
        with np.errstate(all="ignore"):  # the still case divides by `still`, then multiplies by 0
            heading = path(p, q, t, row)
            tangent_heading(row, np.broadcast_to(heading, t.shape), _STILL)
        out = np.empty((t.size, REFERENCE["size"]))
        for j, column in enumerate(row):
            out[:, j] = column
        return out

    @property
    def period(self) -> float | None:
        """Period [s] of the reference, or None when it is not periodic.

        ``eta_d(t + period)`` equals ``eta_d(t)``, the heading modulo 2 pi: the
        unwrapped heading of a circle gains ``2 pi sign(omega)`` per lap.
        """
        return None

    @property
    def horizontal_period(self) -> float | None:
        """Period [s] of the horizontal part ``(x_d, y_d)``, or None when it is not periodic."""
        return self.period

    def params(self) -> dict[str, Any]:
        """The fields as plain data (floats and lists), for writing a scenario back to TOML.

        ``trajectory_from_dict({"kind": tr.kind, **tr.params()})`` rebuilds ``tr``.
        """
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self) if f.init}

    # -- validation helpers for __post_init__ ---------------------------------------------
    def _set_float(self, name: str, **checks: bool) -> float:
        value = as_float(getattr(self, name), f"trajectory.{name}", **checks)
        object.__setattr__(self, name, value)
        return value

    def _set_vector(self, name: str, length: int) -> tuple[float, ...]:
        value = as_vector(getattr(self, name), f"trajectory.{name}", length)
        object.__setattr__(self, name, value)
        return value

    def _set_rate(self, name: str) -> float:
        value = self._set_float(name)
        if value == 0.0:
            raise ConfigError(f"trajectory.{name} must be nonzero, got 0", field=f"trajectory.{name}")
        return value
