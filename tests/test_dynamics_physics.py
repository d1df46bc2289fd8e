"""Physical truths of the leg dynamics: conservation laws, impact laws, invariance."""

import numpy as np
import pytest
from leg_factory import SYS_H, random_leg, twin
from scipy.integrate import solve_ivp

from limbtwin import Coefficients, coefficient_model, physical_model

G = 9.81


def _vec(x):
    return np.array(x, dtype=float).ravel()


def _energy_drift(rhs, y0, energy, duration=2.0):
    sol = solve_ivp(rhs, (0, duration), y0, method="DOP853", rtol=1e-13, atol=1e-13,
                    dense_output=True)  # fmt: skip
    assert sol.success
    values = np.array([energy(y) for y in sol.sol(np.linspace(0, duration, 400)).T])
    scale = max(abs(values[0]), np.ptp([energy(y) for y in sol.y.T]))
    return np.max(np.abs(values - values[0])) / scale


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_energy_is_conserved_in_free_knee_swing(seed):
    rng = np.random.default_rng(seed)
    leg = SYS_H if seed == 0 else random_leg(rng)
    pm, p = physical_model(), leg.to_vector()

    def rhs(_, y):
        return np.concatenate([y[2:], _vec(pm.free_acceleration(y[:2], y[2:], p, G))])

    def energy(y):
        return float(pm.energy(y[:2], y[2:], p, G))

    drift = _energy_drift(rhs, np.array([-0.6, 0.4, 1.0, -2.0]), energy)
    assert drift <= 1e-8


def test_energy_is_conserved_in_locked_swing():
    pm, p = physical_model(), SYS_H.to_vector()

    def rhs(_, y):
        qdd = _vec(pm.locked_acceleration([y[0], 0.0], [y[1], 0.0], p, G))
        assert qdd[1] == 0
        return [y[1], qdd[0]]

    def energy(y):
        return float(pm.energy([y[0], 0.0], [y[1], 0.0], p, G))

    assert _energy_drift(rhs, np.array([-0.5, 0.3]), energy) <= 1e-8


def test_locked_swing_is_the_single_pendulum():
    c = Coefficients.of(SYS_H)
    qdd = _vec(physical_model().locked_acceleration([0.4, 0.0], [1.3, 0.0], SYS_H.to_vector(), G))
    assert qdd[0] == pytest.approx(
        -G * (c.e + c.d) * np.sin(0.4) / (c.f + c.a + 2 * c.b), rel=1e-13
    )


@pytest.mark.parametrize("seed", range(5))
def test_knee_lock_conserves_hip_momentum_and_loses_the_predicted_energy(seed):
    rng = np.random.default_rng(seed)
    leg = random_leg(rng)
    pm, p, c = physical_model(), leg.to_vector(), Coefficients.of(leg)
    q = np.array([rng.uniform(-0.5, 0.8), 0.0])
    v = np.array([rng.uniform(-3, 3), -rng.uniform(0.5, 6)])  # closing
    v_plus = _vec(pm.knee_lock_map(q, v, p))
    assert v_plus[1] == pytest.approx(0, abs=1e-14)
    h_before, h_after = (
        float(pm.hip_angular_momentum(q, v, p)),
        float(pm.hip_angular_momentum(q, v_plus, p)),
    )
    assert h_after == pytest.approx(h_before, rel=1e-13, abs=1e-13)
    lost = float(pm.energy(q, v, p, G) - pm.energy(q, v_plus, p, G))
    predicted = (c.a * c.f - c.b**2) * v[1] ** 2 / (2 * (c.f + c.a + 2 * c.b))
    assert lost == pytest.approx(predicted, rel=1e-11)
    assert v_plus[0] == pytest.approx(v[0] - (c.a + c.b) / (c.f + c.a + 2 * c.b) * v[1], rel=1e-13)


@pytest.mark.parametrize("eps", [0.0, 0.3, 1.0])
def test_rigid_wall_impact_obeys_restitution(eps):
    pm, p = physical_model(), SYS_H.to_vector()
    q, v = np.array([0.45, 0.0]), np.array([2.0, 0.0])
    v_plus, P_wall, _ = pm.wall_impact_rigid(q, v, p, eps)
    v_plus = _vec(v_plus)
    J = _vec(pm.foot_jacobian(q, p)[0, :])
    assert J @ v_plus == pytest.approx(-eps * (J @ v), abs=1e-13)
    assert v_plus == pytest.approx([-eps * v[0], 0.0], abs=1e-13)
    assert float(P_wall) > 0
    if eps == 1.0:
        assert float(pm.energy(q, v_plus, p, G)) == pytest.approx(
            float(pm.energy(q, v, p, G)), rel=1e-14
        )


@pytest.mark.parametrize("seed", range(8))
def test_free_knee_wall_impact_solves_the_complementarity_problem(seed):
    rng = np.random.default_rng(100 + seed)
    leg = random_leg(rng)
    pm, p = physical_model(), leg.to_vector()
    eps = rng.choice([0.0, rng.uniform(0, 1), 1.0])
    q = np.array([rng.uniform(0.1, 0.9), 0.0 if seed % 2 == 0 else rng.uniform(0.05, 0.8)])
    J = _vec(pm.foot_jacobian(q, p)[0, :])
    v = rng.uniform(-3, 3, size=2)
    v = v if J @ v > 0 else -v  # foot moving into the wall
    if q[1] == 0 and v[1] < 0:
        v[1] = 0.0  # a closed knee cannot be closing further
    v_plus, P_wall, P_knee = (
        np.ravel(np.array(x, dtype=float)) for x in pm.wall_impact_free(q, v, p, eps)
    )
    M = np.array(pm.mass_matrix(q, p))
    gradients = np.array([-J, [0.0, 1.0]])
    impulses = np.array([P_wall[0], P_knee[0]])
    np.testing.assert_allclose(M @ (v_plus - v), gradients.T @ impulses, atol=1e-11)
    separation = gradients @ v_plus + np.array([eps, 0.0]) * (gradients @ v)
    assert impulses.min() >= -1e-12
    assert separation[0] >= -1e-11
    assert impulses[0] * separation[0] == pytest.approx(0, abs=1e-10)
    if q[1] == 0:
        assert separation[1] >= -1e-11
        assert impulses[1] * separation[1] == pytest.approx(0, abs=1e-10)
    else:
        assert impulses[1] == 0
    before, after = float(pm.energy(q, v, p, G)), float(pm.energy(q, v_plus, p, G))
    assert after - before <= 1e-12 * (1 + abs(before))  # an impact never creates energy


def test_tripping_flexes_the_knee():
    pm, p = physical_model(), SYS_H.to_vector()
    q, v = np.array([0.45, 0.0]), np.array([2.0, 0.0])
    v_plus, P_wall, P_knee = pm.wall_impact_free(q, v, p, 0.0)
    assert (
        _vec(v_plus)[1] > 0 and float(P_wall) > 0 and float(P_knee) == pytest.approx(0, abs=1e-12)
    )


def _response(model, leg, q, v, f_wall):
    p = leg.to_vector()
    qdd = _vec(model.free_acceleration(q, v, p, G))
    F_hip, F_knee = model.joint_forces(q, v, qdd, p, G, f_wall)
    return qdd, _vec(F_hip), _vec(F_knee)


def test_equal_coefficients_give_equal_accelerations_and_forces():
    pm = physical_model()
    full = twin(SYS_H, thigh_inner=0.1, shank_inner=0.05)
    kinematic = twin(SYS_H, thigh_inner=0.1, shank_inner=0.05, shank_mass=3.0, thigh_mass=8.5)
    other = SYS_H.replace(m2b=1.7)
    assert full.to_vector() != pytest.approx(SYS_H.to_vector())
    rng = np.random.default_rng(7)
    for _ in range(30):
        q = np.array([rng.uniform(-1, 1), rng.uniform(0, 1.5)])
        v = rng.uniform(-5, 5, size=2)
        f_wall = np.array([rng.uniform(-20, 0), 0.0])

        ref, tw, kin, oth = (
            _response(pm, leg, q, v, f_wall) for leg in (SYS_H, full, kinematic, other)
        )
        for r, t in zip(ref, tw, strict=True):
            np.testing.assert_allclose(t, r, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(kin[0], ref[0], rtol=1e-11, atol=1e-11)
        assert np.max(np.abs(kin[1] - ref[1])) > 1e-3  # forces differ: k and s differ
        assert np.max(np.abs(oth[0] - ref[0])) > 1e-6


def test_hanging_at_rest_carries_the_weights():
    for leg in (SYS_H, twin(SYS_H, thigh_inner=0.1, shank_inner=0.05)):
        for model, p in (
            (physical_model(), leg.to_vector()),
            (coefficient_model(), Coefficients.of(leg).to_vector()),
        ):
            qdd = _vec(model.free_acceleration([0, 0], [0, 0], p, G))
            assert qdd == pytest.approx([0, 0], abs=1e-15)
            F_hip, F_knee = (_vec(F) for F in model.joint_forces([0, 0], [0, 0], qdd, p, G, [0, 0]))
            assert F_hip == pytest.approx([0, leg.total_mass * G], abs=1e-12)
            assert F_knee == pytest.approx([0, leg.shank_mass * G], abs=1e-12)


def test_unlock_indicator_follows_the_sign_of_theta1():
    for leg in (SYS_H, random_leg(np.random.default_rng(3))):
        c = Coefficients.of(leg)
        lever = (c.a + c.b) * c.e - (c.f + c.b) * c.d
        pm, p = physical_model(), leg.to_vector()
        for theta1 in np.linspace(-1.2, 1.2, 25):
            q = [theta1, 0.0]
            stop = float(pm.knee_stop_force(q, [0.7, 0.0], p, G))  # theta1-rate drops out
            indicator = float(pm.unlock_indicator(q, p, G))
            assert stop == pytest.approx(
                G * np.sin(theta1) * lever / (c.f + c.a + 2 * c.b), rel=1e-11, abs=1e-13
            )
            assert indicator == pytest.approx(
                -G * np.sin(theta1) * lever / (c.a * c.f - c.b**2), rel=1e-11, abs=1e-13
            )
            assert np.sign(indicator) == -np.sign(stop)
        # Sys H: the leg behind the hip (theta1 < 0) unlocks, in front it stays locked.
    lever = Coefficients.of(SYS_H)
    assert (lever.a + lever.b) * lever.e - (lever.f + lever.b) * lever.d > 0
    assert float(physical_model().unlock_indicator([-0.3, 0.0], SYS_H.to_vector(), G)) > 0
    assert float(physical_model().unlock_indicator([0.3, 0.0], SYS_H.to_vector(), G)) < 0


def test_local_force_components_are_projections_on_the_link_frames():
    pm, p = physical_model(), SYS_H.to_vector()
    q, v, qdd = [0.4, 0.7], [1.5, -2.0], [3.0, -4.0]
    F_hip, F_knee = (_vec(F) for F in pm.joint_forces(q, v, qdd, p, G, [0, 0]))
    hip_local, knee_local = (_vec(F) for F in pm.joint_forces_local(q, v, qdd, p, G, [0, 0]))
    th1, phi = q[0], q[0] - q[1]
    u1, t1 = np.array([np.sin(th1), -np.cos(th1)]), np.array([np.cos(th1), np.sin(th1)])
    u2, t2 = np.array([np.sin(phi), -np.cos(phi)]), np.array([np.cos(phi), np.sin(phi)])
    assert hip_local == pytest.approx([F_hip @ u1, F_hip @ t1], rel=1e-14)
    assert knee_local == pytest.approx([F_knee @ u2, F_knee @ t2], rel=1e-14)
    # Hanging at rest the support pulls up along the thigh: radial component -k g.
    qdd0 = _vec(pm.free_acceleration([0, 0], [0, 0], p, G))
    hip0, _ = (_vec(F) for F in pm.joint_forces_local([0, 0], [0, 0], qdd0, p, G, [0, 0]))
    assert hip0 == pytest.approx([-SYS_H.total_mass * G, 0], abs=1e-12)


def test_rigid_knee_impact_with_a_flexed_knee_is_the_wall_alone():
    """Nothing holds a flexed knee straight: "rigid" then equals the free-knee impact, and
    an elastic one conserves energy."""
    pm, p = physical_model(), SYS_H.to_vector()
    q, v = [0.4, 0.3], [2.0, 1.0]
    rigid = [_vec(x) for x in pm.wall_impact_rigid(q, v, p, 1.0)]
    free = [_vec(x) for x in pm.wall_impact_free(q, v, p, 1.0)]
    for r, f in zip(rigid, free, strict=True):
        np.testing.assert_allclose(r, f, atol=1e-14)
    assert rigid[2] == pytest.approx([0.0])
    assert float(pm.energy(q, rigid[0], p, G)) == pytest.approx(
        float(pm.energy(q, v, p, G)), rel=1e-14
    )
