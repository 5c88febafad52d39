# The robot hanging upside down from its frame, the reaction wheel driven by a PRBS voltage
# (thesis 3.4, Fig. 18), on the robot: hang it still, start, keep hands off. Against the twin:
#   singletrack twin --hanging &
# then: singletrack identify results/hil_identification_hanging/result.csv --model greybox --hil robot
include: params/hil_identification.yaml
inputs:
  robot.U: {signal: prbs, amplitude: 4.0, bit_time: 0.2, order: 7, seed: 5}
experiment: {stop: 4.8}
plots:
  - title: Identification on the robot, hanging
    file: identification.png
    signals: [robot.U_applied, robot.gyro_counts, robot.encoder_count, robot.battery]
description: The robot hanging upside down on the hardware, the wheel driven by a PRBS voltage (thesis 3.4, Fig. 18)
