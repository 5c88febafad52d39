description: 120 s of balancing on a drifting gyro, the thesis's high-pass estimator (hp) beside the Kalman filter (kf)
# Both robots: the same gyro (seed 21: offset random walk 0.15 counts per square root of a
# second, offset moving with the motor current) and at t = 40 s a step of -3 counts, the
# battery sagging as the drive motor starts (thesis 3.3.1, Fig. 16). Same LQR gain.
components:
  motor_hp:
    fmu: DCMotor
    parameters: {n_motors: 2, torque_law: dc}
  body_hp:
    fmu: ReactionWheelBody
    parameters: {J_B: 0.0400, J_W: 0.0092, m_B: 1.0, m_W: 1.1, l_1: 0.1090, k_B: 0.4000, k_W: 2.1756e-5}
    start: {phi_B: 0.0, held: true, tau_ext: 0, v: 0, alpha: 0, alpha_dot: 0}
  gyro_hp:
    fmu: GyroSensor
    parameters: {seed: 21, bias_random_walk: 0.15, load_sensitivity: -2.0}
  encoder_hp: {fmu: Encoder}
  controller_hp:
    fmu: BalanceController
    step_multiple: 10
    parameters: {sample_period: 0.01, estimator: high_pass, K_omega_B: -0.6633, K_phi_B: -8.9905,
                 K_omega_W: -0.0295, voltage_law: back_emf, tau_max: 0.684, bias_random_walk: 2.0}
  motor_kf:
    fmu: DCMotor
    parameters: {n_motors: 2, torque_law: dc}
  body_kf:
    fmu: ReactionWheelBody
    parameters: {J_B: 0.0400, J_W: 0.0092, m_B: 1.0, m_W: 1.1, l_1: 0.1090, k_B: 0.4000, k_W: 2.1756e-5}
    start: {phi_B: 0.0, held: true, tau_ext: 0, v: 0, alpha: 0, alpha_dot: 0}
  gyro_kf:
    fmu: GyroSensor
    parameters: {seed: 21, bias_random_walk: 0.15, load_sensitivity: -2.0}
  encoder_kf: {fmu: Encoder}
  controller_kf:
    fmu: BalanceController
    step_multiple: 10
    parameters: {sample_period: 0.01, estimator: kalman, K_omega_B: -0.6633, K_phi_B: -8.9905,
                 K_omega_W: -0.0295, voltage_law: back_emf, tau_max: 0.684, bias_random_walk: 2.0}
connections:
  - motor_hp.tau -> body_hp.tau
  - body_hp.omega_rel -> motor_hp.omega
  - body_hp.omega_B -> gyro_hp.omega
  - {from: motor_hp.i, to: gyro_hp.load, gain: 2.0}
  - body_hp.phi_rel -> encoder_hp.phi
  - gyro_hp.counts -> controller_hp.gyro_counts
  - encoder_hp.count -> controller_hp.encoder_count
  - controller_hp.U -> motor_hp.U
  - motor_kf.tau -> body_kf.tau
  - body_kf.omega_rel -> motor_kf.omega
  - body_kf.omega_B -> gyro_kf.omega
  - {from: motor_kf.i, to: gyro_kf.load, gain: 2.0}
  - body_kf.phi_rel -> encoder_kf.phi
  - gyro_kf.counts -> controller_kf.gyro_counts
  - encoder_kf.count -> controller_kf.encoder_count
  - controller_kf.U -> motor_kf.U
events:
  - {time: 5.0, set: {body_hp.held: false, body_kf.held: false}}
  - {time: 40.0, set: {gyro_hp.offset: 592.0, gyro_kf.offset: 592.0}}
experiment: {stop: 120.0, step: 0.001}
record:
  variables: [body_hp.phi_B, controller_hp.phi_B_hat, body_hp.on_ground, body_kf.phi_B, controller_kf.phi_B_hat,
              body_kf.on_ground, controller_kf.bias_hat, gyro_kf.offset_actual]
  decimation: 10
plots:
  - title: 120 s on a drifting gyro, high-pass estimator (thesis) against Kalman filter
    file: drift.png
    signals: [body_hp.phi_B, controller_hp.phi_B_hat, body_kf.phi_B, controller_kf.phi_B_hat, controller_kf.bias_hat,
              gyro_kf.offset_actual]
