description: Forward motion at 1 m/s, front wheel turned to 0.1 rad and straightened, LQR on eq. 34 (Fig. 22)
components:
  kinematics:
    fmu: PlanarKinematics
  motor:                                   # the two calibrated NXT motors on the wheel, stepped before the body
    fmu: DCMotor
    parameters: {n_motors: 2}
  body:
    fmu: ReactionWheelBody
    start: {tau_ext: 0}
  feedback:
    fmu: StateFeedback
    # singletrack design planar --speed 1 --Q 0.1,10,0.001 (continuous gain); two NXT motors
    parameters: {K_omega_B: -0.6988, K_phi_B: -9.4408, K_omega_W: -0.0316, K_alpha: 3.8508, tau_max: 0.684,
                 voltage_law: back_emf, n_motors: 2}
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
inputs:
  kinematics.v_cmd: {signal: constant, value: 1.0}
  kinematics.alpha_cmd: {signal: table, file: params/steering_fig22.csv, interpolation: previous}
experiment: {stop: 8.0, step: 0.001}
record:
  variables: [body.phi_B, body.omega_B, body.omega_W, feedback.tau, kinematics.alpha, kinematics.alpha_dot,
              kinematics.x, kinematics.y]
plots:
  - title: Forward motion at 1 m/s (Fig. 22a)
    file: motion.png
    signals: [body.phi_B, body.omega_W, feedback.tau, kinematics.alpha, kinematics.alpha_dot]
  - title: Trajectory (Fig. 22b)
    file: trajectory.png
    x: kinematics.x
    signals: [kinematics.y]
