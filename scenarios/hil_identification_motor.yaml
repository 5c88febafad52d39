# The motor curves on the robot (thesis 3.2, eq. 42 and 43): the body clamped on its stand, the
# reaction wheel free, a staircase of voltage steps each from rest (1 s on, 0.8 s braked to a
# stop). Against the twin: singletrack twin --clamped &
# then: singletrack identify results/hil_identification_motor/result.csv --model motor-no-load --hil robot
#  and: singletrack identify results/hil_identification_motor/result.csv --model motor-stall --hil robot
include: params/hil_identification.yaml
inputs:
  robot.U:
    signal: table
    interpolation: previous
    times: [0.0, 0.3, 1.3, 2.1, 3.1, 3.9, 4.9]
    values: [0.0, 2.5, 0.0, 5.0, 0.0, 7.5, 0.0]
experiment: {stop: 5.1}
plots:
  - {title: Motor curves on the robot, file: motor.png, signals: [robot.U_applied, robot.encoder_count, robot.battery]}
description: Voltage steps from rest on the clamped robot's wheel motors (thesis 3.2, eq. 42 and 43)
