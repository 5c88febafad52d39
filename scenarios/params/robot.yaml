# The robot of the thesis: body and reaction wheel (Table 4) and two NXT motors (Table 5)
# geared 1:1 to the wheel. The FMUs' defaults are the thesis's numbers (fmus/robot.py);
# scenarios include this file and override what they need.
components:
  body:
    fmu: ReactionWheelBody
  motor:
    fmu: DCMotor
    parameters: {n_motors: 2}
connections:
  - motor.tau -> body.tau
  - body.omega_rel -> motor.omega
