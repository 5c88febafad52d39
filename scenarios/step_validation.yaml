description: Validation run of thesis Fig. 19, 8 V on the wheel motors of the standing robot, which falls and lies on the ground
include: params/robot.yaml
components:
  body:
    start: {phi_B: 0.0, tau_ext: 0, v: 0, alpha: 0, alpha_dot: 0}
  gyro: {fmu: GyroSensor, parameters: {seed: 12}}
  encoder: {fmu: Encoder}
connections:
  - body.omega_B -> gyro.omega
  - {from: motor.i, to: gyro.load, gain: 2.0}
  - body.phi_rel -> encoder.phi
inputs:
  motor.U: {signal: step, time: 0.5, before: 0.0, after: 8.0}
experiment: {stop: 2.0, step: 0.001}
record:
  variables: [motor.U, body.phi_B, body.omega_B, body.omega_W, body.on_ground, gyro.counts, encoder.count]
plots:
  - title: 8 V step on the standing robot (thesis Fig. 19)
    file: step.png
    signals: [motor.U, body.phi_B, body.omega_W, gyro.counts, encoder.count]
