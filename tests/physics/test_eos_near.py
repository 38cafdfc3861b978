"""The MUSCL states' density and sound speed without the power
(physics/eos.eos_density_sound_near, docs/METHOD.md §2.4): against the
closed form rho0 a^(1/gamma), c0 (rho/rho0)^((gamma-1)/2) (eos_density_sound,
itself tested against eos_density and eos_sound_speed in test_riemann.py), on
random particle states of a Tait liquid and a perfect gas, with midpoint
pressures inside the series' range (|delta| < SERIES_DELTA), beyond it (the
power), and from a particle on the cavitation floor (the power: there rho_i
is not rho(p_i)).

Tolerances: density 6e-16 relative (under 3 ulp: the series is truncated
below 2.2e-19, eos.py, and rho_i = rho(p_i) carries one rounding of the power
it was computed with); sound speed 1.5e-15 (7 ulp): the two closed forms of c
themselves, eos_sound_speed's power and eos_density_sound's root, differ by up
to 1.0e-15 on these states, and the near form starts from the first."""
import numpy as np
import pytest

from sphimpact.physics.eos import (C0, PMIN, PREF, RHO0, SERIES_DELTA, density_sound_constants,
                                   eos_density, eos_density_sound, eos_density_sound_near,
                                   eos_sound_speed, phase_table)

P0 = 1.0e5
TABLE = phase_table([dict(rho0=1000.0, c0=1500.0, gamma=7.0, p_ref=P0, p_cavitation=2339.0),
                     dict(rho0=1.2, c0=343.0, gamma=1.4, p_ref=1.2 * 343.0 ** 2 / 1.4),
                     dict(rho0=1000.0, c0=35.0, gamma=7.0, p_ref=0.0)])


def _near(ph, p, p_i):
    kk, ig, bs = density_sound_constants(TABLE)
    e = TABLE[ph]
    rho_i = eos_density(p_i, e[RHO0], e[C0], 1.0 / ig[ph], e[PREF])
    c_i = eos_sound_speed(rho_i, e[RHO0], e[C0], 1.0 / ig[ph])
    return eos_density_sound_near(p, p_i, rho_i, c_i, 1.0 / (p_i - e[PREF] + kk[ph]), e[PMIN],
                                  e[RHO0], e[C0], kk[ph], ig[ph], e[PREF], bs, ph)


@pytest.mark.parametrize("ph", [0, 1, 2])
def test_series_equals_the_power_to_round_off(ph):
    kk, ig, _ = density_sound_constants(TABLE)
    e = TABLE[ph]
    rng = np.random.default_rng(ph)
    k = kk[ph]
    worst_rho = worst_c = 0.0
    for _ in range(3000):
        p_i = e[PREF] + k * rng.uniform(-0.3, 2.0)      # a = 0.7 .. 3
        if p_i <= e[PMIN]:
            continue
        frac = rng.choice([1e-9, 1e-5, 1e-3, 0.99 * SERIES_DELTA, 3 * SERIES_DELTA, 0.2])
        p = p_i + (p_i - e[PREF] + k) * frac * rng.uniform(-1, 1)
        rho, c = _near(ph, p, p_i)
        rho_x, c_x = eos_density_sound(p, e[RHO0], e[C0], k, ig[ph], e[PREF])
        worst_rho = max(worst_rho, abs(rho / rho_x - 1))
        worst_c = max(worst_c, abs(c / c_x - 1))
    assert worst_rho < 6e-16 and worst_c < 1.5e-15


def test_a_particle_on_the_cavitation_floor_takes_the_power():
    """p_i at the floor p_cav: rho(p) from p itself (rho_i < rho(p_cav) there)."""
    kk, ig, bs = density_sound_constants(TABLE)
    e = TABLE[0]
    pc = e[PMIN]
    rho_i = 0.999 * eos_density(pc, e[RHO0], e[C0], 7.0, e[PREF])     # stretched below it
    c_i = eos_sound_speed(rho_i, e[RHO0], e[C0], 7.0)
    p = pc + 10.0
    rho, c = eos_density_sound_near(p, pc, rho_i, c_i, 1.0 / (pc - e[PREF] + kk[0]), pc,
                                    e[RHO0], e[C0], kk[0], ig[0], e[PREF], bs, 0)
    assert (rho, c) == eos_density_sound(p, e[RHO0], e[C0], kk[0], ig[0], e[PREF])
