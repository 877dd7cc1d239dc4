# Parameters of the `navigation` node (validated by ascent_guidance.fsw.NavConfig).
# Perfect navigation by default; noise draws are seeded (reproducible).
navigation:
  ros__parameters:
    use_sim_time: true
    position_sigma_m: 0.0            # white noise, 1-sigma per axis [m]
    velocity_sigma_m_s: 0.0          # [m/s]
    mass_sigma_kg: 0.0               # [kg]
    position_bias_m: [0.0, 0.0, 0.0] # launch inertial frame [m]
    velocity_bias_m_s: [0.0, 0.0, 0.0]
    mass_bias_kg: 0.0
    latency_s: 0.0                   # estimate at t from the truth sample at t - latency [s]
    seed: 0
    rate_hz: 0.0                     # estimates per s of sim time (0: one per /vehicle/state sample)
    specific_force_sigma_m_s2: 0.0   # accelerometer white noise, 1-sigma per axis [m/s^2]
    specific_force_bias_m_s2: [0.0, 0.0, 0.0]   # accelerometer bias [m/s^2]
    # navigation filter: 'none' (estimate = the noisy sample above) or 'kalman' (that sample
    # is a position/velocity fix blended with the accelerometer; see fsw.NavConfig)
    filter: "none"
    filter_process_accel_sigma_m_s2: 0.001   # unmodelled acceleration, 1-sigma per axis [m/s^2]
    filter_initial_position_sigma_m: 0.0     # initial 1-sigma [m] (0: position_sigma_m)
    filter_initial_velocity_sigma_m_s: 0.0   # initial 1-sigma [m/s] (0: velocity_sigma_m_s)
    filter_force_step_threshold_m_s2: 0.02   # specific force step detection [m/s^2] (0: off)
    filter_attitude_step_threshold_rad: 1.0e-6   # sensed body-axis step = a turn [rad] (0: attitude unused; then process accel 0.01)
    vehicle_file: ""                 # vehicle of the filter's gravity and h_RL10 ('' = X-33)
