"""The gimbal FMU: the lean torque law of eq. 20/21 and the torque-driven gimbal (erratum 8)."""

import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from helpers import run

J_S, OMEGA_S, J_G, K_G = 9.0e-4, 800.0, 2e-3, 1e-3
H = J_S * OMEGA_S


def test_kinematic_gimbal_gives_minus_h_omega_cos_phi(load):
    gimbal = load("GyroGimbal")
    times, rows = run(gimbal, 1e-3, 2000, ["phi_G", "tau_lean"], {"omega_G_cmd": 1.5})
    phi, torque = np.array(rows).T
    t = np.array(times)
    np.testing.assert_allclose(phi, 1.5 * t, atol=1e-12)
    np.testing.assert_allclose(torque[1:], -H * 1.5 * np.cos(1.5 * t[1:]), atol=1e-12)


def test_torque_driven_gimbal_matches_scipy(load):
    tau_G, omega_B = 0.01, 0.5

    def rhs(t, x):
        return [x[1], (tau_G + H * omega_B * math.cos(x[0]) - K_G * x[1]) / J_G]

    gimbal = load("GyroGimbal", mode=1)
    times, rows = run(gimbal, 1e-3, 1000, ["phi_G", "omega_G", "tau_lean"],
                      {"tau_G": tau_G, "omega_B": omega_B})
    sol = solve_ivp(rhs, (0, times[-1]), [0.0, 0.0], rtol=1e-12, atol=1e-14, dense_output=True,
                    method="DOP853")
    expected = sol.sol(times)
    result = np.array(rows)
    # RK4 at 1 ms on a 13 rad/s gimbal swing: (13e-3)^4 ~ 3e-8
    np.testing.assert_allclose(result[:, :2], expected.T, atol=1e-7)
    np.testing.assert_allclose(result[:, 2], -H * expected[1] * np.cos(expected[0]), atol=1e-7)


def test_gyroscopic_coupling_is_lossless(load):
    """Without friction or motor torque, the work the body's rate does on the gimbal (through
    the reaction) is the gimbal's kinetic energy; it equals -(work of tau_lean on the body)."""
    gimbal = load("GyroGimbal", mode=1, k_G=0.0)
    omega_B, step = 0.3, 1e-4
    times, rows = run(gimbal, step, 2000, ["omega_G", "tau_lean"], {"omega_B": omega_B})
    omega_G, torque = np.array(rows).T
    work_on_body = np.trapezoid(torque * omega_B, dx=step)
    kinetic = 0.5 * J_G * omega_G[-1] ** 2
    assert kinetic > 1e-4
    assert abs(kinetic + work_on_body) < 1e-6 * kinetic



J_B = 0.04  # the body's default inertia (Table 4)
OMEGA_B0 = 0.5


def _coupled(body_first=True, **gimbal):
    """Body (no gravity, no friction: its energy is 1/2 J_B omega_B^2) and a frictionless
    torque-driven gimbal, their gyroscopic coupling the only exchange, under Gauss-Seidel."""
    body = ("body", {"fmu": "ReactionWheelBody", "parameters": {"g": 0.0, "k_B": 0.0, "k_W": 0.0},
                     "start": {"omega_B": OMEGA_B0}})
    gimbal = ("gimbal", {"fmu": "GyroGimbal", "parameters": {"mode": "torque", "k_G": 0.0, **gimbal}})
    return {"components": dict([body, gimbal] if body_first else [gimbal, body]),
            "connections": ["gimbal.tau_lean -> body.tau_ext", "body.omega_B -> gimbal.omega_B"],
            "experiment": {"stop": 2.0, "step": 0.001}, "algorithm": "gauss-seidel",
            "record": {"variables": ["body.omega_B", "gimbal.omega_G"]}}


def _energy(omega_B, omega_G):
    return 0.5 * J_B * np.asarray(omega_B) ** 2 + 0.5 * J_G * np.asarray(omega_G) ** 2


@pytest.mark.parametrize("body_first", [True, False], ids=["body first", "gimbal first"])
def test_gauss_seidel_keeps_the_energy_bounded(tmp_path, body_first):
    """One side stepped on the other's new value: over 2 s (some 25 periods of the 80 rad/s
    exchange) the energy swings within 5 % of the start and does not grow."""
    import cosim
    data = cosim.run(_coupled(body_first), tmp_path, progress=False, plots=False).data
    energy = _energy(data["body.omega_B"], data["gimbal.omega_G"]) / _energy(OMEGA_B0, 0.0)
    assert np.abs(data["gimbal.omega_G"]).max() > 0.5 * OMEGA_B0 * math.sqrt(J_B / J_G), "the energy swings over"
    assert np.abs(energy - 1).max() < 0.05
    assert energy[1000:].max() < energy[:1000].max() * (1 + 1e-3), "no growth"


def test_the_explicit_exchange_gains_energy(load):
    """Why Jacobi is refused: the same two FMUs stepped on each other's values at the step's
    start (Jacobi, written out here) multiply the energy by more than 1e4 in 2 s at 1 ms."""
    body = load("ReactionWheelBody", g=0.0, k_B=0.0, k_W=0.0, omega_B=OMEGA_B0)
    gimbal = load("GyroGimbal", mode=1, k_G=0.0)
    for _ in range(2000):
        torque, rate = gimbal.get("tau_lean"), body.get("omega_B")
        body.set({"tau_ext": torque})
        gimbal.set({"omega_B": rate})
        body.step(1e-3)
        gimbal.step(1e-3)
    assert _energy(body.get("omega_B"), gimbal.get("omega_G")) > 1e4 * _energy(OMEGA_B0, 0.0)


REFUSAL = ("component gimbal (GyroGimbal.fmu) with mode = 1 (torque) needs the gauss-seidel algorithm, not jacobi: "
           "its gyroscopic coupling with the body is lossless, and exchanged explicitly (Jacobi) it gains energy every "
           "step; set algorithm: gauss-seidel (or run with --algorithm gauss-seidel)")


def test_the_torque_driven_gimbal_refuses_jacobi(tmp_path):
    import cosim
    from cosim.scenario import ScenarioError
    with pytest.raises(ScenarioError) as refused:
        cosim.run({**_coupled(), "algorithm": "jacobi"}, tmp_path, progress=False, plots=False)
    assert str(refused.value) == f"scenario 'scenario': {REFUSAL}"


def test_the_rate_driven_gimbal_takes_jacobi_and_set_to_torque_is_refused(tmp_path):
    """The refusal is the torque mode's: mode rate (the thesis's kinematic gimbal) runs under
    Jacobi; --set gimbal.mode=torque on the same scenario is refused before the run."""
    import cosim
    from cosim.scenario import ScenarioError
    scenario = {**_coupled(mode="rate"), "algorithm": "jacobi"}
    assert len(cosim.run(scenario, tmp_path / "rate", progress=False, plots=False).data) == 2001
    with pytest.raises(ScenarioError, match=re.escape(REFUSAL)):
        cosim.run(scenario, tmp_path / "torque", progress=False, plots=False, set_values={"gimbal.mode": "torque"})
    assert not (tmp_path / "torque").exists(), "nothing run"


def test_the_cli_refuses_it_in_one_line(tmp_path):
    from helpers import cli, scenario_file
    path = scenario_file(tmp_path, _coupled())
    code, out, err = cli("run", str(path), "--algorithm", "jacobi", "--no-plots", "-o", str(tmp_path / "out"))
    assert code != 0 and REFUSAL in err and len(err.strip().splitlines()) == 1, err
