description: The thesis's LQR from 5 degrees on the true states, through the robot's two motors (Fig. 20)
include: params/thesis_loop.yaml
components:
  body:
    start: {phi_B: 0.0873}
plots:
  - title: Thesis LQR from 5 degrees (Fig. 20)
    file: fig20.png
    signals: [body.phi_B, body.omega_B, body.omega_rel, motor.tau]
