# written by singletrack design (LQR)
components:
  controller:
    parameters:
      K_omega_B: -1.0975546846597992
      K_omega_W: -0.14665682823696854
      K_phi_B: -15.701980773179647
      K_u_previous: 0.5719469584339945
      input_delay: 0.05188430799898924
      sample_period: 0.1
