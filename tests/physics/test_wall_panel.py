"""The elastic wall panel (physics/wall_panel.py, docs/METHOD.md §3.11): its
clamped-clamped modes alone against Euler-Bernoulli, its static deflection
against q L^4 / (384 EI), its energy under the stepper's RK4; then coupled: a
tank at rest on a floor panel settles around the hydrostatic deflection and
the fluid + panel energy never rises."""
import numpy as np
import pytest

from sphimpact.config.scene import load_scene
from sphimpact.engine.driver import simulate
from sphimpact.engine.integrator import INTEGRATORS, table_arrays
from sphimpact.engine.rk import rk_update, stage_state
from sphimpact.errors import InputError
from sphimpact.physics import wall_panel as P

L, T, E, RHO = 0.5, 0.01, 9.6e9, 700.0      # the floor panel of the coupled test
EI = E * T ** 3 / 12.0


def test_clamped_modes_are_euler_bernoulli():
    """Roots of cos b cosh b = 1 (4.7300407, 7.8532046, 10.9956078,
    14.1371655: Blevins, Formulas for natural frequency, table 8-1) to 1e-7;
    the normalised modes orthonormal to 1e-13 (96-point Gauss); omega_k =
    beta_k^2 sqrt(EI / (rho t L^4)); clamped ends: phi, phi' = 0."""
    pn = P.panel_block(0, 0.0, L, 1, T, E, RHO, 12, 4)
    assert pn.beta[:4] == pytest.approx([4.7300407, 7.8532046, 10.9956078, 14.1371655],
                                        abs=1e-7)
    xg, wg = np.polynomial.legendre.leggauss(96)
    xi = 0.5 * (xg + 1.0)
    phi = P.mode_shapes(pn.beta, xi)[0] * pn.norm[:, None]
    gram = 0.5 * (phi[:, None, :] * phi[None, :, :] * wg).sum(axis=-1)
    assert np.abs(gram - np.eye(12)).max() < 1e-13
    assert pn.omega == pytest.approx(pn.beta ** 2 * np.sqrt(EI / (RHO * T * L ** 4)), rel=1e-14)
    ends = P.mode_shapes(pn.beta, [0.0, 1.0])[0]
    assert np.abs(ends).max() < 1e-9
    # zero slope: phi(eps) = phi''(0) eps^2 / 2 = beta^2 eps^2 (+ O(eps^3)), no linear term
    eps = 1e-4
    near = P.mode_shapes(pn.beta, [eps])[0][:, 0]
    assert np.abs(near / (pn.beta ** 2 * eps ** 2) - 1.0).max() < 0.01


@pytest.mark.parametrize("modes, tol", [(2, 0.013), (4, 0.0013), (8, 1e-4)])
def test_static_deflection_converges_to_the_beam_formula(modes, tol):
    """Under a uniform load q the mid-span deflection of the modal panel
    tends to q L^4 / (384 EI) (clamped-clamped Euler-Bernoulli): +1.23 %,
    -0.12 %, -0.007 % with 2, 4, 8 modes (the symmetric modes 1, 3, 5, 7
    carry it). The panel alone is stepped by the stepper's RK4 with damping
    until it settles (generalised forces of q by Gauss quadrature)."""
    pn = P.panel_block(0, 0.0, L, 1, T, E, RHO, modes, 4, zeta=0.7)
    a, b = table_arrays(INTEGRATORS["rk4"])
    q = -2500.0                                      # N/m^2 along the inward normal
    xg, wg = np.polynomial.legendre.leggauss(64)
    phi = P.mode_shapes(pn.beta, 0.5 * (xg + 1.0))[0] * pn.norm[:, None]
    pn.q[:] = q * L * 0.5 * (phi * wg).sum(axis=1)
    dt = pn.coef[P.DT_LIMIT]
    for _ in range(int(20 * 2 * np.pi / pn.omega[0] / dt)):
        for s in range(b.shape[0]):
            ys = pn.y
            if s > 0:
                stage_state(pn.y, pn.ks, a, s, dt, pn.ystage)
                ys = pn.ystage
            P.panel_derivative(pn, ys, pn.ks[s])
        rk_update(pn.y, pn.ks, b, dt)
    col = np.zeros(5)
    P.record_panel(pn, col, 0)
    exact = q * L ** 4 / (384 * EI)
    assert col[0] / exact - 1 == pytest.approx(0.0, abs=tol)
    assert col[1] == pytest.approx(col[0], rel=1e-12)      # the largest at mid-span


def test_free_panel_energy_under_rk4_is_the_rk4_amplification():
    """Released from a deflected state without load or damping, each mode's
    energy decays exactly by RK4's amplification |R(i omega_k dt)|^2 per step
    (R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24; 1e-10: round-off over the steps)
    at the time-step limit 1 / omega_K, and the total never rises."""
    pn = P.panel_block(0, 0.0, L, 1, T, E, RHO, 4, 4)
    a, b = table_arrays(INTEGRATORS["rk4"])
    pn.y[P.A] = [1e-3, 0.0, 2e-4, 1e-4]
    e0 = 0.5 * pn.coef[P.MASS] * (pn.omega * pn.y[P.A]) ** 2
    dt = pn.coef[P.DT_LIMIT]
    n = int(10 * 2 * np.pi / pn.omega[0] / dt)
    col = np.zeros(5)
    e = []
    for _ in range(n):
        for s in range(b.shape[0]):
            ys = pn.y
            if s > 0:
                stage_state(pn.y, pn.ks, a, s, dt, pn.ystage)
                ys = pn.ystage
            P.panel_derivative(pn, ys, pn.ks[s])
        rk_update(pn.y, pn.ks, b, dt)
        P.record_panel(pn, col, 0)
        e.append(col[4])
    e = np.array(e)
    z = 1j * pn.omega * dt
    R = np.abs(1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24)
    assert R[-1] == pytest.approx(0.993905, abs=1e-6)          # the highest mode, omega dt = 1
    assert e[-1] == pytest.approx(np.sum(e0 * R ** (2 * n)), rel=1e-10)
    assert np.all(np.diff(e) <= 1e-14 * e[0])


FLOOR = ["numerics.dx=0.025", "numerics.t_end=1.0", "output.snapshot_every=0.5",
         "panel.wall=floor", f"panel.bottom={0.5 - L / 2}", f"panel.top={0.5 + L / 2}",
         f"panel.thickness={T}", f"panel.youngs_modulus={E}", f"panel.density={RHO}",
         "panel.modes=1"]


@pytest.fixture(scope="module", params=["first_order", "wall_muscl"])
def floor_panel(request):
    """The tank on a floor panel, with first-order wall pairs (the scene's
    default) and with the wall treatment of the dam break (MUSCL states on
    the wall pairs, the approach rule: docs/METHOD.md §3.2), whose panel
    ghosts carry the panel's velocity in the reconstructed states too."""
    extra = [] if request.param == "first_order" else [
        "numerics.wall_muscl=true", "numerics.wall_approach_upwind=true"]
    scene = load_scene("tank_at_rest_2d", FLOOR + extra)
    res = simulate(scene)
    assert ("wall_muscl" in res.effects) == bool(extra)
    return res, {k: np.asarray(v[1]) for k, v in res.columns.items()}


def test_tank_on_a_floor_panel_settles_at_the_hydrostatic_deflection(floor_panel):
    """0.5 m of water at rest on a 0.5 m floor panel (EI = 800 N m, 1 mode):
    the panel, released undeflected, rings with the water above it (the
    added mass) around the static deflection of the hydrostatic load rho g d:
    its mean mid-span deflection over 0.3-1 s is within 5 % of q L^4 / (384
    EI) x 1.0123 (the 1-mode static, test above; the floor probe's reading of
    rho g d is 2 % low at this resolution, tests/cases/test_free_surface.py,
    and the ringing's mean over a non-integer number of periods another few
    per cent); the fluid's mean normal force on it is -q L to 5 %."""
    res, col = floor_panel
    assert "wall_panel" in res.effects and "interface" not in res.effects
    t = res.time
    q = 1000.0 * 9.81 * 0.5
    late = t > 0.3
    w = np.mean(col["panel_deflection"][late])
    assert w / (-q * L ** 4 / (384 * EI) * 1.0123) == pytest.approx(1.0, abs=0.05)
    assert np.mean(col["panel_force"][late]) / (-q * L) == pytest.approx(1.0, abs=0.05)


def test_fluid_and_panel_energy_balance(floor_panel):
    """Undamped. The panel side: its energy is the work the fluid did on it,
    to RK4's truncation (within 0.3 % of the largest work; measured 0.09 %,
    set in the first steps, where the panel released under the hydrostatic
    load meets the fluid's acoustic impedance at the time-step limit
    rho_s t / (rho c), and constant after). The fluid side of the transpiration coupling is first-order
    consistent, not exactly conservative (the fluid's internal energy follows
    its own pressure, the panel the contact pressure p*): fluid + panel energy
    falls overall (Riemann dissipation), and the steps where it rises add up
    to less than 1e-3 of the energy exchanged, sum |dW| (measured 1.4e-4 at
    dx = 0.025 m, in 9 % of the steps). With MUSCL wall pairs the ringing is
    damped ten times less (fluid + panel lose 0.049 J over the second against
    0.51 J) and the same inconsistency shows: p* and the first row's own
    pressure differ by the hydrostatic step over half a spacing, rho g dx/2
    against the load rho g d, dx/(2d) = 2.5 %, and the exchanged power changes
    sign with the ringing, so fluid + panel energy oscillates by up to that
    fraction of each step's |dW|, half of it rising: at most 1.25 % of
    sum |dW|; asserted 1e-2 (measured 6.2e-3, in 65 % of the steps), the
    total still falling over the run. Mass to round-off."""
    res, col = floor_panel
    assert np.max(np.abs(res.phase_mass / res.phase_mass[:, :1] - 1.0)) < 1e-12
    work, en = col["panel_work"], col["panel_energy"]
    assert np.max(np.abs(work - en)) < 3e-3 * np.abs(work).max()
    total = res.kinetic_energy + res.potential_energy + res.internal_energy + en
    rises = np.diff(total)
    assert total[-1] < total[0]
    bound = 1e-2 if "wall_muscl" in res.effects else 1e-3
    assert rises[rises > 0].sum() < bound * np.abs(np.diff(work)).sum()


@pytest.mark.parametrize("sets, field", [
    (["panel.wall=side"], "panel.wall"),
    (["panel.wall=floor", "panel.bottom=0.6", "panel.top=0.4"], "panel.top"),
    (["panel.wall=floor", "panel.modes=0"], "panel.modes"),
    (["panel.wall=floor", "panel.thickness=-0.01"], "panel.thickness"),
])
def test_bad_panel_inputs_name_the_field(sets, field):
    with pytest.raises(InputError) as e:
        load_scene("tank_at_rest_2d", sets)
    assert e.value.field == field


def test_panel_span_off_the_wall_is_an_input_error():
    scene = load_scene("tank_at_rest_2d", ["panel.wall=floor", "panel.bottom=0.5",
                                           "panel.top=1.5"])
    with pytest.raises(InputError) as e:
        simulate(scene)
    assert e.value.field == "panel.bottom"


def test_panel_keys_scale_with_the_flow_under_cfs():
    """campaigns/wave_panel.toml at 1:40: under complete Froude scaling the
    panel's span and thickness are lengths (/40) and E a pressure (/40: the
    Cauchy number E / (rho g L) kept), its density unscaled; then the modes'
    frequencies scale as 1/sqrt(time) (x sqrt(40)), as the flow's."""
    from pathlib import Path

    from sphimpact.workflow.campaign import load_campaign
    runs = {r.name: r for r in load_campaign(Path(__file__).resolve().parents[2]
                                             / "campaigns" / "wave_panel.toml").runs}
    fs = runs["soft_dx0.25"].scene.data["panel"]
    ms = runs["CFS_soft_dx0.25"].scene.data["panel"]
    for k in ("bottom", "top", "thickness", "youngs_modulus"):
        assert ms[k] == pytest.approx(fs[k] / 40, rel=1e-12), k
    assert ms["density"] == fs["density"]
    w_fs = P.panel_block(0, fs["bottom"], fs["top"], 1, fs["thickness"], fs["youngs_modulus"],
                         fs["density"], 2, 4).omega
    w_ms = P.panel_block(0, ms["bottom"], ms["top"], 1, ms["thickness"], ms["youngs_modulus"],
                         ms["density"], 2, 4).omega
    assert w_ms / w_fs == pytest.approx([np.sqrt(40)] * 2, rel=1e-12)


def test_back_pressure_balances_a_uniform_fluid_pressure():
    """A panel behind which the pressure is p_back, under a fluid at the same
    uniform pressure (the fluid's load -p_back L int phi_k): no acceleration
    (1e-12 of the load's), so a wall at the ambient pressure starts at rest;
    the recorded energy includes the back pressure's potential -p_back int w."""
    p0 = 1.0e5
    pn = P.panel_block(0, 0.0, L, 1, T, E, RHO, 4, 4, p_back=p0)
    pn.q[:] = -p0 * pn.pint
    out = np.zeros((3, 4))
    P.panel_derivative(pn, pn.y, out)
    assert np.abs(out[P.ADOT]).max() < 1e-12 * p0 * L / pn.coef[P.MASS]
    assert pn.pint[1] == pytest.approx(0.0, abs=1e-12 * L)      # antisymmetric mode
    pn.y[P.A, 0] = 1e-3
    col = np.zeros(5)
    P.record_panel(pn, col, 0)
    strain = 0.5 * pn.coef[P.MASS] * (pn.omega[0] * 1e-3) ** 2
    assert col[4] == pytest.approx(strain - p0 * pn.pint[0] * 1e-3, rel=1e-12)


def test_panel_at_rest_with_muscl_wall_pairs_leaves_the_fluid_rates_bitwise():
    """The panel's per-ghost MUSCL loop (fluxes.panel_muscl) is
    the rigid wall's MUSCL loop plus the per-ghost sum of the reactions: with
    the panel at rest (a = a' = 0, its ghosts carrying 2 w' n = 0) one RHS of
    a jittered, moving tank equals the rigid wall's bit for bit (every fluid
    row), under both wall treatments."""
    from sphimpact.engine.assembly import Engine
    from sphimpact.engine.state import StateLayout
    lay = StateLayout(2)
    rng = np.random.default_rng(7)
    for extra in ([], ["numerics.wall_muscl=true", "numerics.wall_approach_upwind=true"]):
        rates = []
        for sets in (FLOOR, FLOOR[:3]):         # with the panel, and the rigid floor
            scene = load_scene("tank_at_rest_2d", sets + extra)
            setup = scene.case.build(scene)
            if not rates:
                jit = 0.2 * 0.025 * rng.uniform(-1.0, 1.0, setup.y[lay.x].shape)
                vel = rng.normal(0.0, 0.3, setup.y[lay.x].shape)
            setup.y[lay.x] = np.maximum(setup.y[lay.x] + jit, 0.05 * 0.025)
            setup.y[lay.momentum] = setup.y[lay.mass] * vel
            eng = Engine(scene, setup)
            assert ("wall_panel" in eng.effects) == (sets is FLOOR)
            assert ("wall_muscl" in eng.effects) == bool(extra)
            rates.append(eng.rhs(setup.y.copy())[:, :eng.n])
        assert np.array_equal(rates[0], rates[1])
