description: Reaction-wheel balance from 5 degrees with the thesis's LQR gain, sensors in the loop (Fig. 20)
include: params/robot.yaml
components:
  body:
    # held on a stand at 5 degrees during the 5 s gyro calibration, released at t = 5 s
    start: {phi_B: 0.0873, held: true, tau_ext: 0, v: 0, alpha: 0, alpha_dot: 0}
  motor:
    parameters: {torque_law: 2}            # the measured characteristic, eq. 43
  gyro: {fmu: GyroSensor, parameters: {seed: 3}}
  encoder: {fmu: Encoder}
  controller:
    fmu: BalanceController
    step_multiple: 10                      # 10 ms, next to the 1 ms plant
    parameters: {sample_period: 0.01, phi_B_initial: 0.0873, voltage_law: 1}
connections:
  - body.omega_B -> gyro.omega
  - {from: motor.i, to: gyro.load, gain: 2.0}
  - body.phi_rel -> encoder.phi
  - gyro.counts -> controller.gyro_counts
  - encoder.count -> controller.encoder_count
  - controller.U -> motor.U
events:
  - {time: 5.0, set: {body.held: false}}
experiment: {stop: 10.0, step: 0.001}
record:
  variables: [body.phi_B, body.omega_B, body.omega_W, motor.tau, controller.U, controller.phi_B_hat,
              controller.omega_B_hat, controller.calibrating]
plots:
  - title: Balance from 5 degrees (thesis Fig. 20), thesis gain, sensors in the loop
    file: balance.png
    signals: [body.phi_B, controller.phi_B_hat, body.omega_B, body.omega_W, motor.tau, controller.U]
