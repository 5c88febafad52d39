description: Motion control following a circle of 2 m radius, starting 0.5 m outside it and speeding up to 1.5 m/s in 2 s (within the motors' reach)
include: params/motion_loop.yaml
components:
  kinematics:
    start: {y: -0.5}
  steering:
    parameters: {mode: circle, center_x: &center_x 0.0, center_y: &center_y 2.0, radius: &radius 2.0, turn: 1,
                 bandwidth: 1.5, radial_gain: 1.0}
inputs:
  kinematics.v_cmd: {signal: ramp, slope: 0.75, start_time: 0.0, end_time: 2.0}
experiment: {stop: 20.0, step: 0.001}
record:
  variables: [kinematics.x, kinematics.y, kinematics.alpha, steering.radius_error, steering.phi_B_ref,
              body.phi_B, body.omega_W, body.omega_rel, feedback.tau]
  decimation: 5
plots:
  - title: Circle following, radius 2 m at 1.5 m/s
    file: circle.png
    x: kinematics.x
    signals: [kinematics.y]
    reference: {circle: {center: [*center_x, *center_y], radius: *radius}}   # the steering's circle, drawn beneath
  - title: Circle following, errors and lean
    file: errors.png
    signals: [steering.radius_error, kinematics.alpha, steering.phi_B_ref, body.phi_B, body.omega_W, feedback.tau]
