"""Parameters and clock of the simulator.

Every number defaults to the 2020 course simulator, tue-robotics/emc_simulator@d25f16a (branch
``finalchallenge2020``): the laser in ``src/main.cpp`` (1000 beams, ±2 rad, 0.01–10 m) and
``src/lrf.cpp`` (uniform ±0.01 m noise); the speed cap in ``src/main.cpp`` (per axis 0.5 m/s,
0.5 m/s, 1.2 rad/s, off with ``disable_speedcap``); the three-wheel mismatch in
``src/virtualbase.h`` (lw = 0.1 m, factors 1 ± 0.002 re-drawn during every second with
``sec % 6 == 0``); the 30 Hz cycle; the collision corners (±0.08, ±0.18) m; doors sliding at
0.3 m/s and opened from within 1 m; moving objects pausing within half their diagonal + 0.3 m and
arriving within 0.1 m (``src/moving_object.h``).

Clock: simulator cycle ``k`` happens at ``cycle_time_ns(k) = k * 10**9 // cycle_hz`` integer
nanoseconds (cycle 0 is the initial state at t = 0). The integration step is the exact rational
``1 / cycle_hz`` s every cycle, independent of the nanosecond rounding, so a run is the same
whatever its length.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["NS_PER_S", "SimConfig", "cycle_time_ns", "cycles_until"]

NS_PER_S = 1_000_000_000


@dataclass(frozen=True, slots=True)
class SimConfig:
    """Frozen simulator parameters (units in the names). The defaults reproduce 2020."""

    cycle_hz: int = 30
    # Laser range finder.
    num_beams: int = 1000
    angle_min_rad: float = -2.0
    angle_max_rad: float = 2.0
    range_min_m: float = 0.01
    range_max_m: float = 10.0
    range_noise_m: float = 0.01
    # Base.
    max_vx_mps: float = 0.5
    max_vy_mps: float = 0.5
    max_va_radps: float = 1.2
    disable_speedcap: bool = False
    wheel_lever_m: float = 0.1
    wheel_factor_spread: float = 0.002
    wheel_resample_period_s: int = 6
    # Footprint (robot frame): corners at (±half_length, ±half_width).
    footprint_half_length_m: float = 0.08
    footprint_half_width_m: float = 0.18
    contact_distance_m: float = 0.001
    # Doors.
    door_speed_mps: float = 0.3
    door_reach_m: float = 1.0
    # Moving objects.
    object_pause_margin_m: float = 0.3
    object_arrive_m: float = 0.1

    @property
    def dt_s(self) -> float:
        """The integration step of one cycle in seconds."""
        return 1.0 / self.cycle_hz

    @property
    def angle_increment_rad(self) -> float:
        """``(max - min) / (N - 1)``, as geolib2's ``LaserRangeFinder::getAngleIncrement``."""
        return (self.angle_max_rad - self.angle_min_rad) / max(self.num_beams - 1, 1)


def cycle_time_ns(cycle: int, cycle_hz: int = 30) -> int:
    """Simulated time of cycle ``cycle`` in integer nanoseconds: ``cycle * 10**9 // cycle_hz``."""
    return cycle * NS_PER_S // cycle_hz


def cycles_until(t_ns: int, cycle_hz: int = 30) -> int:
    """The last cycle whose time is at or before ``t_ns`` (``t_ns >= 0``)."""
    # cycle * 1e9 // hz <= t  <=>  cycle * 1e9 < (t + 1) * hz  <=>  cycle * 1e9 <= (t + 1) * hz - 1
    return ((t_ns + 1) * cycle_hz - 1) // NS_PER_S
