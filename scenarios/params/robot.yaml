# The robot of the thesis: body and reaction wheel (Table 4) and two NXT motors (Table 5)
# geared 1:1 to the wheel. The FMUs' defaults are the thesis's numbers (fmus/robot.py);
# scenarios include this file and override what they need.
components:                          # the motor first: Gauss-Seidel then hands the body the torque at the step's end
  motor:
    fmu: DCMotor
    parameters: {n_motors: 2}
  body:
    fmu: ReactionWheelBody
connections:
  - motor.tau -> body.tau
  - body.omega_rel -> motor.omega
