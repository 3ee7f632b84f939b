"""The top drive (issue 31): a torsional wave sent up the string is reflected
at the top with the drive's reflection coefficient R(ω) = (ζ − Z_d)/(ζ + Z_d),
ζ = ρ J_p c the pipe's torsional impedance and Z_d = k_p + i(J ω − k_i/ω)
the drive's: −1 for the speed source, a PI drive's at the burst's
frequencies, near zero for soft torque tuned to it.

The string is 3 km of drill pipe #2 without gravity, WOB, bit torque, fluid
torque or torsional damping (so the wave travels undamped at c = √(G/ρ));
the burst is a 10 Hz wave packet (Gaussian envelope of half-width 300 m)
started at 2250 m, travelling up, recorded at 1500 m as it passes going up
and again after its reflection at the top.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import drillstring as ds
from drillstring.input.case import Section
from drillstring.input.presets import BIT, _case
from drillstring.running.solver import Solver

START, PROBE, HALF_WIDTH, FREQUENCY, AMPLITUDE = 2250.0, 1500.0, 300.0, 10.0, 0.1  # m, m, m, Hz, rad/s


def pipe(**top_drive: float | str) -> ds.Case:
    case = _case([Section("drill pipe #2", 3000.0, 0.1270, 0.109, 0.0, 5.0), BIT], None, 0.0, 0.0, {})
    return replace(case, bit_torque=0.0, bit=replace(case.bit, torque_law="constant"),
                   physics=replace(case.physics, gravity=False, fluid_torque=False),
                   material=replace(case.material, c_kappa_torsion=0.0),
                   top_drive=replace(case.top_drive, **top_drive))


def send_burst(case: ds.Case) -> tuple[np.ndarray, np.ndarray, Solver]:
    """The spin at the probe over 1.6 s after an upward burst is set up
    (Ω = c κ_z for a wave travelling up: θ = f(s + ct))."""
    solver = Solver(case, threads=1)
    c = np.sqrt(case.material.shear_modulus / case.material.rho)
    state = solver.state()

    def burst(s: np.ndarray) -> np.ndarray:
        return AMPLITUDE * np.exp(-((s - START) / HALF_WIDTH) ** 2) * np.sin(2 * np.pi * FREQUENCY * (s - START) / c)

    state["omega"][:, 2] = burst(solver.s_nodes)
    state["kappa"][:, 2] = burst(solver.s_elements) / c
    solver.set_state(t=0.0, **state)
    k = int(np.argmin(abs(solver.s_nodes - PROBE)))
    times, spin = [0.0], [state["omega"][k, 2]]
    for i in range(1, 1601):
        solver.advance(1e-3 * i)
        times.append(solver.t)
        spin.append(solver.state()["omega"][k, 2])
    return np.array(times), np.array(spin), solver


def expected_reflection(case: ds.Case, times: np.ndarray, spin: np.ndarray, solver: Solver) -> np.ndarray:
    """The incident packet as recorded, reflected with R(ω) in the frequency
    domain and delayed by the trip probe → top → probe, 2·s_p/c."""
    c = np.sqrt(case.material.shear_modulus / case.material.rho)
    node = solver.node_properties()
    rho_jp = 2.0 * node["inertia"][0]  # ρ J_p, kg·m
    impedance = rho_jp * c
    inertia = case.top_drive.inertia + node["control_length"][0] * rho_jp  # the drive and node 0's share
    incident = np.where(times < START / c, spin, 0.0)
    n = 4 * times.size
    w = 2 * np.pi * np.fft.rfftfreq(n, times[1] - times[0])
    td = case.top_drive
    kp, ki = ((td.p_gain, td.i_gain) if td.model == "pi"
              else (impedance, td.inertia * (2 * np.pi * td.tuned_frequency) ** 2))
    drive = kp + 1j * (inertia * w[1:] - ki / w[1:])
    reflection = np.concatenate([[-1.0], (impedance - drive) / (impedance + drive)])
    if td.model == "speed":
        reflection = -np.ones_like(w)
    s_probe = float(solver.s_nodes[np.argmin(abs(solver.s_nodes - PROBE))])
    spectrum = np.fft.rfft(incident, n) * reflection * np.exp(-1j * w * 2 * s_probe / c)
    return np.fft.irfft(spectrum, n)[: times.size]


@pytest.mark.parametrize("top_drive", [
    {},                                                                    # the speed source, R = −1
    {"model": "pi", "inertia": 5.0, "p_gain": 580.0, "i_gain": 0.0},       # |R(10 Hz)| ≈ 0.46
    {"model": "soft-torque", "inertia": 5.0, "tuned_frequency": 10.0},     # zero at 10 Hz, not beside it
], ids=["speed", "pi", "soft-torque"])
def test_a_torsional_wave_is_reflected_at_the_top_as_the_drive_impedance_says(top_drive):
    """The reflected packet at the probe equals the incident one reflected
    with R(ω) to 5 % of the incident amplitude: the speed source, whose R is
    exactly −1, shows what the grid (63 elements a wavelength) and the
    stepper's dispersion leave over the 1.5 km round trip, 3.1 %."""
    case = pipe(**top_drive)
    times, spin, solver = send_burst(case)
    c = np.sqrt(case.material.shear_modulus / case.material.rho)
    incident = np.abs(spin[times < START / c]).max()
    measured = np.where(times > START / c, spin, 0.0)
    expected = expected_reflection(case, times, spin, solver)
    assert np.abs(measured - expected).max() < 0.05 * incident
    if not top_drive:  # the speed source inverts the wave: the same packet, of opposite sign
        k = np.argmax(np.abs(measured))
        assert measured[k] / incident == pytest.approx(-1.0, abs=0.05)


def test_a_drive_matched_to_the_pipe_absorbs_the_wave():
    """Soft torque tuned to the burst's 10 Hz with a light drive (0.5 kg·m², so
    that J ω − k_i/ω stays small across the packet's ±2 Hz): the reflected
    packet is under 3 % of the incident one — the pipe's end sees more pipe."""
    case = pipe(model="soft-torque", inertia=0.5, tuned_frequency=10.0)
    times, spin, _ = send_burst(case)
    c = np.sqrt(case.material.shear_modulus / case.material.rho)
    incident = np.abs(spin[times < START / c]).max()
    reflected = np.abs(spin[times > START / c]).max()
    assert reflected < 0.03 * incident


def test_a_pi_drive_holds_its_set_speed_and_records_it():
    """The stiff default PI drive (integral action) turns at its set point on
    average once the string is up to speed, the result file records its speed,
    and the surface torque is what the quill carries: on the torsional
    pendulum at 60 rpm with the constant bit torque, their means over the last
    2 s are 60 rpm within 0.5 % and the bit torque plus the fluid torque
    within 2 %."""
    pipe_section = Section("drill pipe #2", 200.0, 0.1270, 0.109, 0.0, 5.0)
    collar = Section("drill collar", 100.0, 0.1778, 0.0714, 0.0, 2.0)
    case = _case([pipe_section, collar, BIT], None, 60.0, 20.0, {})
    case = replace(case, top_drive=replace(case.top_drive, model="pi"), bit_torque=1500.0,
                   bit=replace(case.bit, torque_law="constant"), physics=replace(case.physics, fluid_torque=False))
    result = ds.simulate(case, 12.0, threads=1, progress=False)
    late = result.time_probe.values >= 10.0
    assert float(result.top_drive_rpm.values[late].mean()) == pytest.approx(60.0, rel=0.005)
    assert float(result.surface_torque.values[late].mean()) == pytest.approx(1500.0, rel=0.02)
