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
#: One NXT motor: Table 5 (k_e, k_t, R, L, U_max, I_max), its measured torque characteristic
#: U = c3 tau^3 + c1 tau (eq. 43) and no-load speed s1 U - s0 (eq. 42).
MOTOR = {"k_e": 0.4952, "k_t": 0.4952, "R": 5.2628, "L": 0.0047, "U_max": 8.17, "I_max": 0.6,
         "c3": 48.6606, "c1": 18.6752, "s1": 1.7793, "s0": 0.1545}
WHEEL_MOTORS = 2  # NXT motors geared together to the reaction wheel
STALL_TORQUE = 0.342  # N m, one motor's torque limit (thesis 4.4)
#: The spin wheel of the gyroscopic model, not given in the thesis (chosen: a 0.5 kg disc of
#: 6 cm radius at 800 rad/s; docs/thesis-errata.md, erratum 8).
GYROSCOPE = {"J_S": 9.0e-4, "omega_S": 800.0}
#: The HiTechnic gyro (thesis 3.3.1): its reading at rest, counts per rad/s (1 count per
#: deg/s), white noise and offset random walk (after 1 s), in counts.
GYRO = {"offset": 595.0, "sensitivity": 180.0 / math.pi, "noise_std": 0.6, "bias_random_walk": 0.02}
ENCODER_COUNTS = 360  # counts per revolution of an NXT motor's encoder (1 degree)
