description: The thesis's gain from 7 degrees (0.1222 rad) with the torque limited to 0.342 N m (Fig. 23)
include: params/thesis_loop.yaml
components:
  body:
    start: {phi_B: 0.1222}
plots:
  - title: Thesis gain from 7 degrees, torque limit 0.342 N m (Fig. 23)
    file: fig23_7deg.png
    signals: [body.phi_B, body.omega_B, body.omega_W, feedback.tau]
