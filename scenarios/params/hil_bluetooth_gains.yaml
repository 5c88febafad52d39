# written by singletrack design (LQR)
components:
  controller:
    parameters:
      K_omega_B: -1.4766511351232945
      K_omega_W: -0.23948186026661936
      K_phi_B: -21.38714105614641
      K_u_previous: 0.8707478551667234
      input_delay: 0.08670043949950923
      sample_period: 0.1
