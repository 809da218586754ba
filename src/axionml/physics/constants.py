"""Physical constants (SI), as :mod:`astropy.constants` gives them, without importing astropy.

Importing astropy's units and constants costs about half a second, the whole start-up budget of a
cheap command (``axionml build-data`` at the analytic level).  The values below are astropy's —
CODATA 2022 (astropy ≥ 7's default ``codata2022``) and the IAU 2015 parsec — copied to full
double precision, with their astropy name; ``tests/physics/test_constants.py`` asserts that every
one equals ``astropy.constants.<name>.si.value`` exactly, so a change of astropy's reference values
fails the suite instead of drifting silently.  Exact SI-defining constants are marked (exact).
"""

from __future__ import annotations

import math

#: Planck constant h in J s (exact).  astropy: ``h``.
H_J_S = 6.62607015e-34
#: Reduced Planck constant ħ = h/2π in J s.  astropy: ``hbar``.
HBAR_J_S = H_J_S / (2.0 * math.pi)
#: Elementary charge e in C (exact).  astropy: ``e``.
E_CHARGE_C = 1.602176634e-19
#: Speed of light c in m s⁻¹ (exact).  astropy: ``c``.
C_M_S = 299_792_458.0
#: Boltzmann constant k_B in J K⁻¹ (exact).  astropy: ``k_B``.
K_B_J_K = 1.380649e-23
#: Vacuum electric permittivity ε0 in F m⁻¹ (CODATA 2022).  astropy: ``eps0``.
EPS0_F_M = 8.8541878188e-12
#: Electron mass m_e in kg (CODATA 2022).  astropy: ``m_e``.
M_E_KG = 9.1093837139e-31
#: Fine-structure constant α (CODATA 2022).  astropy: ``alpha``.
ALPHA = 0.0072973525643
#: Parsec in m (IAU 2015).  astropy: ``pc``.
PC_M = 3.085677581491367e16
#: Kiloparsec in m.
KPC_M = 1e3 * PC_M
#: Jansky in W m⁻² Hz⁻¹ (definition).  astropy: ``u.Jy``.
JY_W_M2_HZ = 1e-26
#: Seconds per day and per Julian year (astropy's ``u.day``, ``u.yr``; PINT's year).
DAY_S = 86_400.0
JULIAN_YEAR_S = 365.25 * DAY_S

#: Electronvolt in J (e × 1 V).
EV_J = E_CHARGE_C
