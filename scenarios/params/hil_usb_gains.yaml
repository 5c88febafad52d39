# written by singletrack design (LQR)
components:
  controller:
    parameters:
      K_omega_B: -1.2716430190662122
      K_omega_W: -0.15494425713739257
      K_phi_B: -17.7964463186243
      K_u_previous: 0.3556820918363121
      input_delay: 0.0237824889991316
      sample_period: 0.05
