"""Action layer: a ring dynamic neural field of 36 direction neurons and the heading command (Eqs. 21-26)."""

from __future__ import annotations

import math

import numpy as np

from nao_bt.conventions import wrap_angle
from nao_bt.model.config import DNFConfig


def lateral_kernel(n: int, beta: float, sigma: float, c: float) -> np.ndarray:
    """Lateral weights of Eq. 22 on a ring: n_kj = beta exp(-d(k, j)^2 / (2 sigma^2)) - c.

    d(k, j) = min(|k - j|, n - |k - j|) is the index distance around the ring.

    Args:
        n: neurons, [1].
        beta: excitation amplitude, [1].
        sigma: excitation width, [neurons].
        c: global inhibition, [1].

    Returns:
        The symmetric matrix, shape (n, n).
    """
    k = np.arange(n)
    d = np.abs(k[:, None] - k[None, :])
    d = np.minimum(d, n - d)
    return beta * np.exp(-(d * d) / (2.0 * sigma * sigma)) - c


def sigmoid(u: np.ndarray, g: float) -> np.ndarray:
    """Transfer function of Eq. 23: f(u) = 1 / (1 + exp(-(u - g))), in (0, 1)."""
    return 0.5 * (1.0 + np.tanh(0.5 * (np.asarray(u, dtype=float) - g)))


def vector_average(u: np.ndarray, theta: np.ndarray) -> tuple[float, float]:
    """Eqs. 24-25: O^d = atan2(v_x, v_y), v_x = sum u_k sin theta_k, v_y = sum u_k cos theta_k.

    Args:
        u: field potentials, shape (n,).
        theta: preferred directions, shape (n,), [rad].

    Returns:
        (O^d in (-pi, pi] [rad], the vector's length |v|).
    """
    vx = float(u @ np.sin(theta))
    vy = float(u @ np.cos(theta))
    return math.atan2(vx, vy), math.hypot(vx, vy)


def heading_command(o_d: float, o_p: float, d: float, c_o: float, proportional: bool = False) -> float:
    """Differential heading command of Eq. 26, turning towards O^d.

    theta = +c_o when wrap(O^d - O^p) > d, -c_o when it is < -d, else 0; a positive command
    turns counter-clockwise, which increases the image angle (docs/interfaces.md). The paper's
    Eq. 26 has the opposite signs for its own angle convention. With ``proportional`` the dead
    band turns at c_o wrap(O^d - O^p) / d (equal to Eq. 26 at its edges).

    Args:
        o_d: desired orientation, image angle, [rad]; nan gives 0.
        o_p: the robot's orientation, image angle, [rad].
        d: dead band, [rad].
        c_o: turn rate, normalized moveToward theta, [1].
        proportional: turn proportionally inside the dead band instead of not at all.

    Returns:
        The turn-rate command, [1].
    """
    if not (math.isfinite(o_d) and math.isfinite(o_p)):
        return 0.0
    diff = float(wrap_angle(o_d - o_p))
    if diff > d:
        return c_o
    if diff < -d:
        return -c_o
    if proportional and d > 0.0:
        return c_o * diff / d
    return 0.0


class DNF:
    """Ring dynamic neural field (Amari) coding the desired heading, 360 / n degrees per neuron.

    One step() is one Euler update of Eq. 21 with unit time step:
    u <- u + (-u + N f(u) + I' + h) / tau, where I' is the input scaled to a peak of input_peak.

    Attributes:
        config: field parameters.
        theta: preferred directions theta_k = 2 pi k / n, [rad].
        kernel: lateral weights N of Eq. 22, shape (n, n).
        u: membrane potentials, shape (n,).
    """

    def __init__(self, config: DNFConfig | None = None) -> None:
        """Create a field at rest (u = 0).

        Args:
            config: parameters (defaults: docs/model.md).
        """
        self.config = config if config is not None else DNFConfig()
        c = self.config
        self.theta = 2.0 * np.pi * np.arange(c.n) / c.n
        self._sin = np.sin(self.theta)
        self._cos = np.cos(self.theta)
        self.kernel = lateral_kernel(c.n, c.beta, c.sigma, c.c)
        self.u = np.zeros(c.n)
        self.n_steps = 0

    def __repr__(self) -> str:
        o = self.desired_orientation()
        od = "none" if math.isnan(o) else f"{math.degrees(o):.0f} deg"
        return f"DNF(n={self.config.n}, steps={self.n_steps}, max u={self.u.max():.2f}, O^d={od})"

    def reset(self) -> None:
        """Back to rest: u = 0."""
        self.u[:] = 0.0
        self.n_steps = 0

    def scaled_input(self, inp: np.ndarray) -> np.ndarray:
        """The input as it enters Eq. 21: scaled so that its maximum is input_peak (zero stays zero)."""
        inp = np.asarray(inp, dtype=float)
        if inp.shape != (self.config.n,):
            raise ValueError(f"DNF: expected an input of shape ({self.config.n},), got {inp.shape}")
        if not np.isfinite(inp).all():
            raise ValueError("DNF: the input contains NaN or infinite values")
        peak = self.config.input_peak
        top = float(inp.max())
        if peak > 0.0 and top > 0.0:
            scale = peak / top
            # a subnormal maximum (a robot far from every neuron) overflows peak / top: divide first
            return inp * scale if math.isfinite(scale) else (inp / top) * peak
        return inp if peak == 0.0 else np.zeros_like(inp)

    def step(self, inp: np.ndarray) -> np.ndarray:
        """One Euler step of Eq. 21.

        Args:
            inp: the input I of Eq. 14, shape (n,), [1].

        Returns:
            The new potentials u, shape (n,) (a copy).
        """
        c = self.config
        f = sigmoid(self.u, c.g)
        self.u += (-self.u + self.kernel @ f + self.scaled_input(inp) + c.h) / c.tau
        self.n_steps += 1
        return self.u.copy()

    def settle(self, inp: np.ndarray, steps: int = 100) -> np.ndarray:
        """Apply step() with the same input ``steps`` times; returns u (a copy)."""
        for _ in range(steps):
            self.step(inp)
        return self.u.copy()

    def output(self) -> np.ndarray:
        """Firing rates f(u) of Eq. 23, shape (n,), in (0, 1)."""
        return sigmoid(self.u, self.config.g)

    def has_bump(self) -> bool:
        """True when some neuron is above the sigmoid's offset g (the field has decided)."""
        return bool(self.u.max() > self.config.g)

    def desired_orientation(self) -> float:
        """O^d of Eqs. 24-25 (image angle, [rad]), or nan when the field has no bump."""
        if not self.has_bump():
            return math.nan
        vx = float(self.u @ self._sin)
        vy = float(self.u @ self._cos)
        return math.atan2(vx, vy)

    def heading_command(self, o_p: float) -> float:
        """Eq. 26 for the robot's orientation o_p (image angle, [rad]); 0 without a bump."""
        c = self.config
        return heading_command(self.desired_orientation(), o_p, c.d, c.c_o, c.proportional)
