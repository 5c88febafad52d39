description: Gyroscopic balance from 10 degrees, LQR on eq. 25 (Fig. 21)
components:
  body:
    fmu: ReactionWheelBody
    start: {phi_B: 0.1745, tau: 0, v: 0, alpha: 0, alpha_dot: 0}
  gimbal:
    fmu: GyroGimbal
    start: {tau_G: 0}
  feedback:
    fmu: GimbalFeedback
    # singletrack design gyroscopic --Q 1,100,1 --R 1
    parameters: {K_omega_B: -1.1971, K_phi_B: -14.6713, K_phi_G: -1.0, omega_G_max: 10.0}
connections:
  - gimbal.tau_lean -> body.tau_ext
  - body.omega_B -> gimbal.omega_B
  - body.omega_B -> feedback.omega_B
  - body.phi_B -> feedback.phi_B
  - gimbal.phi_G -> feedback.phi_G
  - feedback.omega_G_cmd -> gimbal.omega_G_cmd
experiment: {stop: 4.0, step: 0.001}
record:
  variables: [body.phi_B, body.omega_B, gimbal.phi_G, gimbal.omega_G, gimbal.tau_lean]
plots:
  - title: Gyroscopic balance from 10 degrees (Fig. 21)
    file: gyroscopic.png
    signals: [body.phi_B, body.omega_B, gimbal.phi_G, gimbal.omega_G, gimbal.tau_lean]
