"""Depth <-> absolute pressure for sensor_msgs/FluidPressure (a Bar30 on a BlueROV2 publishes this way).

Hydrostatic, constant density::

    p = p_atm + rho g depth          depth = (p - p_atm) / (rho g)

with rho = 1025 kg/m^3 (sea water, the density ArduSub offers for salt water), g = 9.80665 m/s^2
(standard gravity) and p_atm = 101325 Pa (standard atmosphere). ``sensor_msgs/FluidPressure``
carries ``fluid_pressure`` in Pa (absolute) and its ``variance`` in Pa^2 (0 = unknown), so a
depth variance v [m^2] becomes (rho g)^2 v. A reader of a real log should use the density and
surface pressure of the site (fresh water: 997-1000 kg/m^3; 1 % of density is 1 % of depth).
"""
from __future__ import annotations

import numpy as np

WATER_DENSITY_KG_M3 = 1025.0
GRAVITY_M_S2 = 9.80665
ATMOSPHERIC_PA = 101325.0
#: m: a depth deeper than this (the deepest ocean is 10.9 km) or more than
#: DEPTH_MAX_ABOVE_SURFACE_M above the surface (a depth sensor reads about 0 in air; the surface
#: pressure of a mountain lake is some 2 m of water below sea level's) cannot be real: every reader
#: and the node refuse it at conversion, counted (a 1e12 Pa sample would put z at -4.2e6 m).
DEPTH_MAX_M = 11000.0
DEPTH_MAX_ABOVE_SURFACE_M = 50.0


def depth_to_pressure(depth_m, density: float = WATER_DENSITY_KG_M3,
                      atmospheric_pa: float = ATMOSPHERIC_PA) -> np.ndarray:
    """Absolute pressure [Pa] at depth [m, positive down]."""
    return atmospheric_pa + density * GRAVITY_M_S2 * np.asarray(depth_m, dtype=float)


def pressure_to_depth(pressure_pa, density: float = WATER_DENSITY_KG_M3,
                      atmospheric_pa: float = ATMOSPHERIC_PA) -> np.ndarray:
    """Depth [m, positive down] of an absolute pressure [Pa]."""
    return (np.asarray(pressure_pa, dtype=float) - atmospheric_pa) / (density * GRAVITY_M_S2)


def depth_variance_to_pressure(var_m2, density: float = WATER_DENSITY_KG_M3) -> np.ndarray:
    """Pressure variance [Pa^2] of a depth variance [m^2]."""
    return (density * GRAVITY_M_S2) ** 2 * np.asarray(var_m2, dtype=float)


def pressure_variance_to_depth(var_pa2, density: float = WATER_DENSITY_KG_M3) -> np.ndarray:
    """Depth variance [m^2] of a pressure variance [Pa^2]."""
    return np.asarray(var_pa2, dtype=float) / (density * GRAVITY_M_S2) ** 2
