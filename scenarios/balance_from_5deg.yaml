description: Balance from 5 degrees on the robot's sensors (gyro counts, tacho), Kalman estimator, LQR gain
include: params/robot.yaml
components:
  body:
    # held on a stand at 5 degrees during the 5 s gyro calibration, released at t = 5 s
    start: {phi_B: 0.0873, held: true, tau_ext: 0, v: 0, alpha: 0, alpha_dot: 0}
  motor:
    # the calibrated NXT motors (fmus/robot.py), without inductance
    parameters: {torque_law: dc}
  gyro: {fmu: GyroSensor, parameters: {seed: 3}}
  encoder: {fmu: Encoder}
  controller:
    fmu: BalanceController
    step_multiple: 10                      # 10 ms, next to the 1 ms plant
    # singletrack design --Q 0.1,10,0.001 (discrete gain at 10 ms)
    parameters: {sample_period: 0.01, estimator: kalman, phi_B_initial: 0.0873, K_omega_B: -0.6633,
                 K_phi_B: -8.9905, K_omega_W: -0.0295, voltage_law: back_emf, tau_max: 0.684}
connections:
  - body.omega_B -> gyro.omega
  - {from: motor.i, to: gyro.load, gain: 2.0}
  - body.phi_rel -> encoder.phi
  - gyro.counts -> controller.gyro_counts
  - encoder.count -> controller.encoder_count
  - controller.U -> motor.U
events:
  - {time: 5.0, set: {body.held: false}}
fail_if:
  controller.fallen: the robot fell
experiment: {stop: 10.0, step: 0.001}
record:
  variables: [body.phi_B, body.omega_B, body.omega_W, motor.tau, controller.U, controller.phi_B_hat,
              controller.omega_B_hat, controller.bias_hat, controller.calibrating]
plots:
  - title: Balance from 5 degrees on the sensors (Kalman estimator, LQR gain)
    file: balance.png
    signals: [body.phi_B, controller.phi_B_hat, body.omega_B, body.omega_W, motor.tau, controller.U]
