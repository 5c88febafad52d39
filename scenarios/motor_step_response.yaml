description: Step of 8 V on the two NXT motors spinning up the reaction wheel, body clamped upright
include: params/robot.yaml
components:
  body:
    start: {held: true, tau_ext: 0.0, v: 0.0, alpha: 0.0, alpha_dot: 0.0}   # clamped upright
  motor:
    parameters: {torque_law: dc_inductance}
inputs:
  motor.U: {signal: step, time: 0.1, before: 0.0, after: 8.0}
experiment: {start: 0.0, stop: 1.5, step: 0.001}
record:
  variables: [motor.U, motor.i, motor.tau, body.omega_W, body.omega_rel]
plots:
  - title: Motor step response, 8 V
    file: step_response.png
    signals: [motor.U, motor.i, motor.tau, body.omega_W]
