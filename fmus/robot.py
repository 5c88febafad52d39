"""The robot the thesis measured, in SI units: the one home of its numbers. The FMUs take
their defaults from here (it is bundled into each), and control design, identification and
the recoverable-lean study import it."""

import math

#: Table 4: the body and the reaction wheel, the wheel at the body's centre of mass (l_1 = l).
BODY = {"J_B": 0.0400, "J_W": 0.0092, "m_B": 1.0, "m_W": 1.1, "l_1": 0.1090, "l_2": 0.0,
        "k_B": 0.4000, "k_W": 2.1756e-5}
G = 9.8067  # m/s2, Table 4 (eq. 51 used 9.81: docs/thesis-errata.md, erratum 1)
#: Not given in the thesis, chosen for the NXT robot: the wheelbase a and the horizontal
#: distance b from the rear wheel's contact to the centre of mass.
GEOMETRY = {"a": 0.25, "b": 0.12}
#: What the thesis measured on one NXT motor: its stall torque against voltage,
#: U = c3 tau^3 + c1 tau (eq. 43), and its no-load speed against voltage, s1 U - s0 (eq. 42),
#: with Table 5's supply limit U_max and winding inductance L.
MEASURED_MOTOR = {"c3": 48.6606, "c1": 18.6752, "s1": 1.7793, "s0": 0.1545, "U_max": 8.17, "L": 0.0047}


def back_emf_constant(s1, s0, U_max):
    """k_e = k_t (V s/rad = N m/A) that puts the no-load speed U / k_e on eq. 42's at U_max."""
    return U_max / (s1 * U_max - s0)


_K = back_emf_constant(MEASURED_MOTOR["s1"], MEASURED_MOTOR["s0"], MEASURED_MOTOR["U_max"])
#: One NXT motor, calibrated to those measurements (docs/thesis-errata.md, erratum 10): a DC
#: motor, L di/dt = U - k_e w - R i - c3 (k_t i)^3, whose back-EMF constant puts the no-load
#: speed at U_max on eq. 42's 14.38 rad/s, whose resistance (winding, driver and battery) is
#: eq. 43's slope at zero torque, c1 k_t, and whose driver drop c3 (k_t i)^3 bends the stall
#: torque onto eq. 43: 0.337 N m at U_max, drawing 0.59 A (Table 5's I_max is 0.6 A).
#: Table 5's k_e = 0.4952 and R = 5.2628 would give 0.77 N m and 16.5 rad/s instead.
MOTOR = {"k_e": _K, "k_t": _K, "R": MEASURED_MOTOR["c1"] * _K, "c3": MEASURED_MOTOR["c3"],
         "L": MEASURED_MOTOR["L"], "U_max": MEASURED_MOTOR["U_max"]}
WHEEL_MOTORS = 2  # NXT motors geared together to the reaction wheel
STALL_TORQUE = 0.342  # N m, one motor's torque limit (thesis 4.4; eq. 43 gives 0.337 at U_max)
#: The spin wheel of the gyroscopic model, not given in the thesis (chosen: a 0.5 kg disc of
#: 6 cm radius at 800 rad/s; docs/thesis-errata.md, erratum 8).
GYROSCOPE = {"J_S": 9.0e-4, "omega_S": 800.0}
#: The HiTechnic gyro (thesis 3.3.1): its reading at rest, counts per rad/s (1 count per
#: deg/s), white noise and offset random walk (after 1 s), in counts.
GYRO = {"offset": 595.0, "sensitivity": 180.0 / math.pi, "noise_std": 0.6, "bias_random_walk": 0.02}
ENCODER_COUNTS = 360  # counts per revolution of an NXT motor's encoder (1 degree)
