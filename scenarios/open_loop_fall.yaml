description: The body falls from 5 degrees with no control (open loop) and lies on the ground
components:
  body:
    fmu: ReactionWheelBody
    start: {phi_B: 0.0873, tau: 0.0, tau_ext: 0.0, v: 0.0, alpha: 0.0, alpha_dot: 0.0}
experiment: {start: 0.0, stop: 1.5, step: 0.001}
plots:
  - title: Open-loop fall from 5 degrees (thesis Fig. 19, without the step)
    file: lean.png
    signals: [body.phi_B, body.omega_B, body.on_ground]
