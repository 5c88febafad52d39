description: Balancing on sensors (Kalman estimator, LQR gain) and a 0.3 N m push for 0.2 s at t = 8 s
include: params/robot.yaml
components:
  body:
    start: {phi_B: 0.0, held: true, tau_ext: 0, v: 0, alpha: 0, alpha_dot: 0}
  motor:
    # the calibrated NXT motors (fmus/robot.py), without inductance
    parameters: {torque_law: dc}
  gyro: {fmu: GyroSensor, parameters: {seed: 3}}
  encoder: {fmu: Encoder}
  controller:
    fmu: BalanceController
    step_multiple: 10
    # singletrack design --Q 0.1,10,0.001 (discrete gain at 10 ms)
    parameters: {sample_period: 0.01, estimator: kalman, K_omega_B: -0.6633, K_phi_B: -8.9905,
                 K_omega_W: -0.0295, voltage_law: back_emf, tau_max: 0.684}
connections:
  - body.omega_B -> gyro.omega
  - {from: motor.i, to: gyro.load, gain: 2.0}
  - body.phi_rel -> encoder.phi
  - gyro.counts -> controller.gyro_counts
  - encoder.count -> controller.encoder_count
  - controller.U -> motor.U
events:
  - {time: 5.0, set: {body.held: false}}
  - {time: 8.0, set: {body.tau_ext: 0.3}}
  - {time: 8.2, set: {body.tau_ext: 0.0}}
fail_if:
  controller.fallen: the robot fell
experiment: {stop: 14.0, step: 0.001}
record:
  variables: [body.phi_B, body.omega_W, body.tau_ext, motor.tau, controller.phi_B_hat, controller.U]
plots:
  - title: A push while balancing on sensors
    file: push.png
    signals: [body.tau_ext, body.phi_B, controller.phi_B_hat, body.omega_W, motor.tau, controller.U]
