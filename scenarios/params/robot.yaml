# The robot of the thesis: body and reaction wheel (Table 4), two NXT motors (Table 5)
# geared 1:1 to the wheel. Scenarios include this file and override what they need.
components:
  body:
    fmu: ReactionWheelBody
    parameters: {J_B: 0.0400, J_W: 0.0092, m_B: 1.0, m_W: 1.1, l_1: 0.1090, l_2: 0.0,
                 k_B: 0.4000, k_W: 2.1756e-5, g: 9.8067}
  motor:
    fmu: DCMotor
    parameters: {k_e: 0.4952, k_t: 0.4952, R: 5.2628, L: 0.0047, U_max: 8.17, n_motors: 2}
connections:
  - motor.tau -> body.tau
  - body.omega_rel -> motor.omega
