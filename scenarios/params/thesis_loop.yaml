# The thesis's closed loop of 4.4 (Fig. 23) on the robot: the body under the thesis's LQR gain
# (eq. 52) on the true states, through the robot's two calibrated NXT motors at most at U_max (the
# thesis assumed a torque source limited to 0.342 N m). Scenarios include this and set the start lean.
components:
  motor:                                   # the two calibrated NXT motors on the wheel, stepped before the body
    fmu: DCMotor
    parameters: {n_motors: 2}
  body:
    fmu: ReactionWheelBody
    start: {tau_ext: 0, v: 0, alpha: 0, alpha_dot: 0}
  feedback:
    fmu: StateFeedback
    parameters: {K_omega_B: -0.30842, K_phi_B: -4.32037, K_omega_W: -4.2e-5, tau_max: 0.684,
                 voltage_law: back_emf, n_motors: 2}
    start: {alpha: 0}
connections:
  - body.omega_B -> feedback.omega_B
  - body.phi_B -> feedback.phi_B
  - body.omega_W -> feedback.omega_W
  - feedback.U -> motor.U
  - motor.tau -> body.tau
  - body.omega_rel -> motor.omega
experiment: {stop: 5.0, step: 0.001}
record:
  variables: [body.phi_B, body.omega_B, body.omega_W, body.omega_rel, feedback.tau, feedback.U, motor.tau]
