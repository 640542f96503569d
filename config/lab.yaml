# Default lab: the gravitational rig of Alexa et al. 2020 (Section 5.1.2), emulated.
# One file for every node: start a node alone with
#   rs38_encoder --ros-args --params-file config/lab.yaml -p use_sim_time:=true
# Units are SI (kg, m, s, rad, N·m, Pa). Values the paper does not print are illustrative
# assumptions, marked as such.

lab_clock:
  ros__parameters:
    speed_factor: 20.0          # lab seconds per wall second (the campaign's --speed overrides)
    publish_rate_hz: 200.0      # /clock messages per wall second
    start_paused: false
    start_time_s: -1.0          # -1: start lab time at the wall time of start

gear_select:
  ros__parameters:
    use_sim_time: true
    initial_gear: "N"
    supply_pressure_pa: 1.2e6   # gauge; illustrative (the paper does not print it)
    pressure_model: first_order # or: tabulated (rise_table_s / rise_table_fraction)
    rise_time_constant_s: 0.25  # illustrative
    decay_time_constant_s: 0.15 # illustrative
    rise_table_s: [0.0, 0.1, 0.3, 0.6, 1.0]
    rise_table_fraction: [0.0, 0.2, 0.7, 0.95, 1.0]
    engage_threshold_pa: 0.9e6
    release_threshold_pa: 0.05e6
    atmospheric_pressure_pa: 101325.0
    publish_rate_hz: 50.0
    turning_threshold_rad_s: 1.0e-6

rs38_encoder:
  ros__parameters:
    use_sim_time: true
    drop_mass_kg: 600.0         # the paper's m2
    drum_radius_m: 0.2689       # not printed; Eq. 22 reproduces Table 5 with it (NOTES.md)
    fall_height_m: 5.0          # not printed; Tables 2-3 imply about 5 m for gears I-III
    gravity_m_s2: 9.81
    # True equivalent inertia at the sprocket: the paper's Table 5 means.
    # Friction M_c + c·ω: illustrative, chosen so that the run-down decelerations have the
    # magnitude of Table 4 and a 500 kg weight still moves in gear I (classical method).
    gears:
      N:   {inertia_kg_m2: 506.0,  coulomb_friction_nm: 420.0,  viscous_friction_nm_s: 10.0}
      I:   {inertia_kg_m2: 7841.0, coulomb_friction_nm: 1200.0, viscous_friction_nm_s: 60.0}
      II:  {inertia_kg_m2: 5829.0, coulomb_friction_nm: 1200.0, viscous_friction_nm_s: 50.0}
      III: {inertia_kg_m2: 3645.0, coulomb_friction_nm: 1200.0, viscous_friction_nm_s: 40.0}
      IV:  {inertia_kg_m2: 840.0,  coulomb_friction_nm: 450.0,  viscous_friction_nm_s: 15.0}
    pulses_per_rev: 1024        # RS-38 lines per revolution, counted x4
    sample_rate_hz: 100.0
    jitter_s: 0.0
    seed: 0
    diagnostics_period_s: 1.0

campaign:
  ros__parameters:
    gears: ["N", "I", "II", "III", "IV"]
    drops_per_gear: 3
    drop_mass_kg: 600.0
    settle_before_release_s: 1.0   # lab time at rest after a gear is engaged
    settle_after_stop_s: 1.0       # lab time at rest after the sprocket stops
    run_timeout_s: 600.0           # lab time; a run that has not stopped by then fails
