# A second, lighter vehicle and its gravitational rig: pass it instead of config/lab.yaml,
#   inertia-lab campaign --params-file config/vehicle_alt.yaml
#   delta_estimator --ros-args --params-file config/vehicle_alt.yaml
# Sections not given here (lab_clock, gear_select, campaign, the pendulum) take the nodes'
# defaults. EVERY number below is an ILLUSTRATIVE ASSUMPTION (a ~25 t tracked vehicle), not data
# from the paper; the rig (drum, weights, RS-38) is the paper's, as in config/lab.yaml.
# The running gear and engine side are those of config/parts_catalog.yaml (the pendulum reduces
# I_pr to its r_rm = 0.30 m and I_EP with its i_R = 1), so r_rm and i_R below match them.

rs38_encoder:
  ros__parameters:
    use_sim_time: true
    drop_mass_kg: 600.0
    drum_radius_m: 0.2689
    fall_height_m: 5.0
    gravity_m_s2: 9.81
    # True equivalent inertia at the sprocket of THIS vehicle (illustrative) and friction
    # (illustrative; a 500 kg weight still overcomes it: m g r = 1319 N·m).
    gears:
      N:   {inertia_kg_m2: 380.0,  coulomb_friction_nm: 350.0, viscous_friction_nm_s: 8.0}
      I:   {inertia_kg_m2: 5200.0, coulomb_friction_nm: 950.0, viscous_friction_nm_s: 45.0}
      II:  {inertia_kg_m2: 3300.0, coulomb_friction_nm: 950.0, viscous_friction_nm_s: 38.0}
      III: {inertia_kg_m2: 1900.0, coulomb_friction_nm: 900.0, viscous_friction_nm_s: 30.0}
      IV:  {inertia_kg_m2: 610.0,  coulomb_friction_nm: 380.0, viscous_friction_nm_s: 12.0}
    pulses_per_rev: 1024
    sample_rate_hz: 100.0

gravitational_estimator:
  ros__parameters:
    use_sim_time: true
    drum_radius_m: 0.2689       # the rig's drum (same rig as config/lab.yaml)
    fall_height_m: 5.0
    gravity_m_s2: 9.81
    pulses_per_rev: 1024

delta_estimator:
  ros__parameters:
    use_sim_time: true
    vehicle_mass_kg: 25000.0    # M_a, illustrative
    track_mass_kg: 2200.0       # m_s, both tracks (2 x 1100 kg), illustrative
    sprocket_radius_m: 0.30     # r_rm, as parts_catalog.yaml (see the header)
    gears:                      # i_cv, eta_cv per gear, illustrative
      I:   {ratio: 3.5, efficiency: 0.95}
      II:  {ratio: 2.2, efficiency: 0.96}
      III: {ratio: 1.45, efficiency: 0.97}
      IV:  {ratio: 1.0, efficiency: 0.98}
    intermediate: {ratio: 1.2, efficiency: 0.98}   # i_mi, eta_mi, illustrative
    final_drive: {ratio: 5.0, efficiency: 0.96}    # i_dl, eta_dl, illustrative
    reducer: {ratio: 1.0, efficiency: 1.0}         # i_R, eta_R, as parts_catalog.yaml
    converter:                  # characteristic against the SPEED RATIO n_t/n_p, illustrative
      abscissa: speed_ratio     # n_t = ratio x n_p
      abscissa_values:      [0.0, 0.2, 0.4, 0.55, 0.7, 0.8, 0.87, 0.93, 0.96]
      transformation_ratio: [2.2, 1.92, 1.65, 1.44, 1.23, 1.1, 1.0, 1.0, 1.0]  # coupling 0.87
      pump_speed_rpm:       [1800.0, 1830.0, 1880.0, 1940.0, 2020.0, 2090.0, 2160.0, 2250.0,
                             2330.0]
    operating_point: design
    curve_samples: 101
    fallback_i_pr_kg_m2: 0.0
    fallback_i_ep_kg_m2: 0.0
