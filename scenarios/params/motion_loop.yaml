# The robot in motion: planar kinematics, the body with the steering forcing, the balance
# loop (LQR on the true states, holding the lean the steering controller asks for), and the
# steering controller closing the heading or circle loop. Scenarios set the mode and speed.
components:
  motor:                                   # the two calibrated NXT motors on the wheel, stepped before the body
    fmu: DCMotor
    parameters: {n_motors: 2}
  kinematics:
    fmu: PlanarKinematics
  body:
    fmu: ReactionWheelBody
    start: {tau_ext: 0}
  feedback:
    fmu: StateFeedback
    # singletrack design planar --Q 0.1,10,0.001 (the lean reference replaces the alpha gain); two motors
    parameters: {K_omega_B: -0.6988, K_phi_B: -9.4408, K_omega_W: -0.0316, K_alpha: 0.0, tau_max: 0.684,
                 voltage_law: back_emf, n_motors: 2}
  steering:
    fmu: SteeringController
    start: {heading_ref: 0.0}                # the heading to follow (mode heading; events change it)
connections:
  - kinematics.v -> body.v
  - kinematics.alpha -> body.alpha
  - kinematics.alpha_dot -> body.alpha_dot
  - kinematics.alpha -> feedback.alpha
  - body.omega_B -> feedback.omega_B
  - body.phi_B -> feedback.phi_B
  - body.omega_W -> feedback.omega_W
  - feedback.U -> motor.U
  - motor.tau -> body.tau
  - body.omega_rel -> motor.omega
  - kinematics.x -> steering.x
  - kinematics.y -> steering.y
  - kinematics.theta -> steering.theta
  - kinematics.v -> steering.v
  - kinematics.alpha -> steering.alpha
  - steering.alpha_cmd -> kinematics.alpha_cmd
  - steering.phi_B_ref -> feedback.phi_B_ref
