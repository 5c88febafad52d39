description: Motion control at 1 m/s, the commanded heading turns by 90 degrees in 1 s from t = 2 s (within the motors' reach)
include: params/motion_loop.yaml
components:
  steering:
    parameters: {mode: heading, bandwidth: 1.5}
inputs:
  steering.heading_ref: {signal: ramp, slope: 1.5707963267948966, start_time: 2.0, end_time: 3.0}
  kinematics.v_cmd: {signal: constant, value: 1.0}
experiment: {stop: 8.0, step: 0.001}
record:
  variables: [kinematics.x, kinematics.y, kinematics.theta, kinematics.alpha, steering.heading_error,
              steering.phi_B_ref, body.phi_B, body.omega_W, body.omega_rel, feedback.tau]
plots:
  - title: Heading step at 1 m/s
    file: heading.png
    signals: [steering.heading_error, kinematics.alpha, steering.phi_B_ref, body.phi_B, body.omega_W, feedback.tau]
  - title: Trajectory
    file: trajectory.png
    x: kinematics.x
    signals: [kinematics.y]
