description: The robot hanging upside down, the wheel driven by a PRBS voltage (thesis 3.4, Fig. 18)
include: params/robot.yaml
components:
  motor:
    parameters: {torque_law: dc_inductance}   # a real motor's current lags its voltage (L/R about 1 ms)
  body:
    parameters: {ground_contact: false}
    start: {phi_B: 3.141592653589793, tau_ext: 0.0, v: 0.0, alpha: 0.0, alpha_dot: 0.0}
  gyro:
    fmu: GyroSensor
    parameters: {seed: 11}
  encoder:
    fmu: Encoder
connections:
  - body.omega_B -> gyro.omega
  - {from: motor.i, to: gyro.load, gain: 2.0}   # both motors draw from the battery
  - body.phi_rel -> encoder.phi
inputs:
  motor.U: {signal: prbs, amplitude: 4.0, bit_time: 0.2, order: 9, seed: 5}
experiment: {start: 0.0, stop: 20.0, step: 0.001}
record:
  variables: [motor.U, body.phi_B, body.omega_B, body.omega_W, gyro.counts, encoder.count]
plots:
  - title: Identification experiment, robot hanging
    file: identification.png
    signals: [motor.U, body.phi_B, body.omega_W, gyro.counts]
