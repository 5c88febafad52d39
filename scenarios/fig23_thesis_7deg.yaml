description: The thesis's gain from 7 degrees (0.1222 rad) through the robot's two motors (Fig. 23); it falls (the motors recover 6.54 deg at most)
include: params/thesis_loop.yaml
components:
  body:
    start: {phi_B: 0.1222}
plots:
  - title: Thesis gain from 7 degrees through the two motors (Fig. 23)
    file: fig23_7deg.png
    signals: [body.phi_B, body.omega_B, body.omega_rel, motor.tau]
