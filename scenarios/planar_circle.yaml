description: Planar kinematics at 1 m/s with the front wheel turned to 0.2 rad (a circle of a / tan 0.2)
components:
  kinematics:
    fmu: PlanarKinematics
inputs:
  kinematics.v_cmd: {signal: constant, value: 1.0}
  kinematics.alpha_cmd: {signal: step, time: 0.5, before: 0.0, after: 0.2}
experiment: {start: 0.0, stop: 8.0, step: 0.001}
plots:
  - title: Trajectory
    file: trajectory.png
    x: kinematics.x
    signals: [kinematics.y]
  - title: Steering and heading
    file: steering.png
    signals: [kinematics.alpha, kinematics.alpha_dot, kinematics.theta, kinematics.yaw_rate]
