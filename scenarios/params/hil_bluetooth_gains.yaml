# written by singletrack design (LQR)
components:
  controller:
    parameters:
      K_omega_B: -1.2242028661764308
      K_omega_W: -0.16887451113537275
      K_phi_B: -17.630165486308478
      K_u_previous: 0.9627481292856299
      input_delay: 0.08670043949950923
      sample_period: 0.1
