description: The robot hanging upside down, pushed to 0.1 rad and let swing freely (thesis 3.1.1.1, eq. 37)
components:
  body:
    fmu: ReactionWheelBody
    parameters: {ground_contact: false}
    start: {phi_B: 3.2415926535897932, tau: 0, tau_ext: 0, v: 0, alpha: 0, alpha_dot: 0}
  gyro: {fmu: GyroSensor, parameters: {seed: 4}}
connections:
  - body.omega_B -> gyro.omega
experiment: {stop: 3.0, step: 0.001}
record: {variables: [body.phi_B, body.omega_B, gyro.counts]}
plots:
  - {title: Free swing of the hanging robot, file: swing.png, signals: [body.phi_B, gyro.counts]}
