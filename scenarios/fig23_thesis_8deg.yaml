description: The thesis's gain from 8 degrees (0.1369 rad) through the robot's two motors (Fig. 23); it falls, as in the thesis
include: params/thesis_loop.yaml
components:
  body:
    start: {phi_B: 0.1369}
plots:
  - title: Thesis gain from 8 degrees through the two motors (Fig. 23)
    file: fig23_8deg.png
    signals: [body.phi_B, body.omega_B, body.omega_rel, motor.tau]
