description: Motion control at 1 m/s, the commanded heading steps by 90 degrees at t = 2 s
include: params/motion_loop.yaml
components:
  steering:
    parameters: {mode: heading, bandwidth: 1.5}
inputs:
  kinematics.v_cmd: {signal: constant, value: 1.0}
events:
  - {time: 2.0, set: {steering.heading_ref: 1.5707963267948966}}
experiment: {stop: 8.0, step: 0.001}
record:
  variables: [kinematics.x, kinematics.y, kinematics.theta, kinematics.alpha, steering.heading_error,
              steering.phi_B_ref, body.phi_B, body.omega_W, feedback.tau]
plots:
  - title: Heading step at 1 m/s
    file: heading.png
    signals: [steering.heading_error, kinematics.alpha, steering.phi_B_ref, body.phi_B, body.omega_W, feedback.tau]
  - title: Trajectory
    file: trajectory.png
    x: kinematics.x
    signals: [kinematics.y]
