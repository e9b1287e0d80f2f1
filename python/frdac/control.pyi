"""AC enforcement: the dissipative controller and the virtual surgeon (docs/control.md)."""
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["ControllerOutput", "DissipativeController", "EnergyLedger", "VirtualSurgeon"]

class EnergyLedger:
    """Energy bookkeeping of the controller's port [J]."""

    @property
    def delivered(self) -> float:
        """Sum of the energy given to the tool [J]."""

    @property
    def max_prefix(self) -> float:
        """Max over prefixes of the delivered energy [J] (<= 0: passive so far)."""

    @property
    def dissipated(self) -> float:
        """Sum of the dissipation D_k [J]."""

    @property
    def stored(self) -> float:
        """Energy stored now, V_N [J]."""

    @property
    def max_identity_residual(self) -> float:
        """Max residual of the per-tick energy identity [J]."""

class ControllerOutput:
    """One tick of the dissipative controller."""

    @property
    def force(self) -> NDArray[np.float64]:
        """F_AC [N], (3,) float64."""

    @property
    def damping_force(self) -> NDArray[np.float64]:
        """F_d [N], the damping part of force, (3,) float64."""

    @property
    def z(self) -> NDArray[np.float64]:
        """Elastic displacement [m] after the tick, (3,) float64."""

    @property
    def axis(self) -> NDArray[np.float64]:
        """Unit axis n used this tick, tool -> anatomy, (3,) float64 (zero when off)."""

    @property
    def regime(self) -> str:
        """off | elastic | slip | released | error."""

    @property
    def flags(self) -> int:
        """dissipative_flags bits (docs/control.md)."""

    @property
    def penetration(self) -> float:
        """p = d_safe - d_min [m]."""

    @property
    def ramp(self) -> float:
        """Depth ramp lambda in [0, 1]."""

    @property
    def gate(self) -> float:
        """Motion gate w in [0, 1]."""

    @property
    def phi(self) -> float:
        """Gate angle between v_mov and the axis [rad]."""

    @property
    def ceiling(self) -> float:
        """Ceiling zeta [m] of the elastic displacement."""

    @property
    def stored_energy(self) -> float:
        """V_k = 0.5 sigma0 |z|^2 after the tick [J]."""

    @property
    def dissipation(self) -> float:
        """D_k >= 0 dissipated this tick [J]."""

    @property
    def delivered_energy(self) -> float:
        """Energy delivered to the tool in the tick [J]."""

class DissipativeController:
    """The paper's dissipative FRDAC controller (Eq. (3)); passive, see `ledger`."""

    def __init__(
        self,
        sigma0: float = 700.0,
        sigma1: float = 10.0,
        coulomb_force: float = 10.5,
        transition: float = 0.002,
        d_safe: float = 0.01,
        phi_min: float = 1.3962634015954636,
        phi_max: float = 1.9198621771937625,
        motion_gate: bool = True,
        theta_f: float = 0.0,
        breakaway_ratio: float = 1.0,
        v_pen_points_to: str = "tool",
    ) -> None:
        """SI units; the defaults are the paper's (Sec. III-F); v_pen_points_to tool | tissue."""

    def step(
        self,
        v_pen: ArrayLike,
        v_mov: ArrayLike,
        p_tip: ArrayLike,
        d_min: float,
        target_distance: float = ...,
        period: float = 0.001,
    ) -> ControllerOutput:
        """One tick: v_pen, v_mov, p_tip (3,) each, d_min [m] (inf = nothing), period [s]."""

    def reset(self) -> None:
        """Releases the element and clears the ledger."""

    @property
    def ledger(self) -> EnergyLedger:
        """A copy of the energy ledger."""

    @property
    def z(self) -> NDArray[np.float64]:
        """Elastic displacement [m], (3,) float64."""

class VirtualSurgeon:
    """The virtual surgeon of Algorithm 1: target bookkeeping and the hybrid step."""

    def __init__(
        self,
        epsilon: float = 0.008,
        stride_max: float = 0.002,
        compliance: float = 1000.0,
        constrained_step: str = "stride",
        latch_violation: bool = False,
        reach_when_blocked: bool = False,
    ) -> None:
        """epsilon [m] target-advance radius, stride_max [m]; constrained_step stride|unit_mm|..."""

    def update_target(self, targets: ArrayLike, tip: ArrayLike, blocked: ArrayLike | None = None) -> dict[str, Any]:
        """targets (T,3), tip (3,) [m], blocked: outward unit normal (3,) or None; {valid, index, ...}."""

    def step(self, tip: ArrayLike, target: ArrayLike, violation: bool, f_ac: ArrayLike) -> dict[str, Any]:
        """tip, target, f_ac (3,) each; {dx (3,) [m], kind, violation}."""

    def reset(self) -> None:
        """Starts a new run at target 0."""

    @property
    def index(self) -> int:
        """Current target index."""

    @property
    def finished(self) -> bool:
        """True once the last target is reached."""
