# written by singletrack design (LQR)
components:
  controller:
    parameters:
      K_omega_B: -1.3250658637749673
      K_omega_W: -0.16665892690986675
      K_phi_B: -18.7066592314681
      K_u_previous: 0.5539181537992734
      input_delay: 0.037175487999775214
      sample_period: 0.05
