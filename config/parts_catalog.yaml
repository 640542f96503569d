# Parts catalog of the inertia lab (plain YAML data, not ROS parameters).
# Loaded by inertia_lab.estimation.parts.load_parts_catalog.
#
# ONLY the tensioning wheel's mass (120.0 kg) and inertia (5.2768 kg m^2) come from the paper
# (Alexa et al. 2020, Table 6: m_p-i = 133.70 kg with a 13.7 kg platform; I_i = I_p-i - I_p).
# Every other number here - all radii, the road wheel, the support roller, the engine-side
# parts, their counts, ratios and efficiencies - is an ILLUSTRATIVE ASSUMPTION chosen to be
# plausible for a tracked vehicle; it is not data from the paper.
#
# kind: tensioning_wheel | road_wheel | support_roller | engine_side | sprocket
# engine_side parts carry a chain of [ratio, efficiency] stages between them and the engine.

sprocket_radius_m: 0.30         # illustrative
reducer: {ratio: 1.0, efficiency: 1.0}   # i_R, eta_R of Eq. 27, illustrative

parts:
  tensioning_wheel:
    kind: tensioning_wheel
    mass_kg: 120.0              # paper (Table 6)
    inertia_kg_m2: 5.2768       # paper (Table 6)
    radius_m: 0.33              # illustrative
    count: 2
  road_wheel:
    kind: road_wheel
    mass_kg: 95.0               # illustrative
    inertia_kg_m2: 3.60         # illustrative
    radius_m: 0.335             # illustrative
    count: 12
  support_roller:
    kind: support_roller
    mass_kg: 18.0               # illustrative
    inertia_kg_m2: 0.110        # illustrative
    radius_m: 0.125             # illustrative
    count: 6
  flywheel:
    kind: engine_side
    mass_kg: 45.0               # illustrative
    inertia_kg_m2: 1.45         # illustrative
    radius_m: 0.22              # illustrative
    count: 1
    chain: []
  torque_converter_turbine:
    kind: engine_side
    mass_kg: 30.0               # illustrative
    inertia_kg_m2: 0.55         # illustrative
    radius_m: 0.20              # illustrative
    count: 1
    chain: [[1.0, 0.98]]
  gearbox_input_gear:
    kind: engine_side
    mass_kg: 12.0               # illustrative
    inertia_kg_m2: 0.085        # illustrative
    radius_m: 0.11              # illustrative
    count: 1
    chain: [[1.0, 0.98], [1.6, 0.97]]
