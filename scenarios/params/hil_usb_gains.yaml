# written by singletrack design (LQR)
components:
  controller:
    parameters:
      K_omega_B: -1.5118571010286863
      K_omega_W: -0.22831301850637264
      K_phi_B: -21.57291612585647
      K_u_previous: 0.49078916438128295
      input_delay: 0.037175487999775214
      sample_period: 0.05
