# The free swing of the hanging robot (thesis 3.1.1.1, eq. 37), on the robot: start it hanging
# still, push it by hand to about 0.5 rad (30 degrees) within the first second and let go; the motors float
# at 0 V. Against the twin: singletrack twin --hanging --phi0 0.5 --release-at 1 &
# then: singletrack identify results/hil_identification_swing/result.csv --model pendulum --hil robot
include: params/hil_identification.yaml
components:
  robot:
    # the motors float (a braked wheel would swing with the body); no voltage, so no battery
    # read each step, and two replies a cycle leave a 40 ms step
    parameters: {coast: true, battery_every: 25}
inputs:
  robot.U: {signal: constant, value: 0.0}
experiment: {stop: 3.6, step: 0.04}
plots:
  - {title: Free swing of the hanging robot, file: swing.png, signals: [robot.gyro_counts]}
description: The hanging robot's free swing on the hardware, the motors at 0 V (thesis 3.1.1.1, eq. 37)
