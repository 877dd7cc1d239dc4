# Parameters of the `guidance` node (validated by ascent_guidance.fsw.GuidanceConfig).
# The paper's loop (Sec. IV): launch solution before lift-off, re-solve every 10 s,
# attitude command from the primer every 1 s.
guidance:
  ros__parameters:
    use_sim_time: true
    closed_loop: true            # false: fly the launch solution (Table 1)
    nodes: 12                    # collocation nodes per solve
    command_period_s: 1.0        # attitude command update [s]
    resolve_period_s: 10.0       # re-solve period [s] (a multiple of command_period_s)
    terminal_time_to_go_s: 8.0   # no re-solve once t_f - t is below this [s]
    atmosphere: true             # guidance's environment model
    gravity: inverse-square      # linear | inverse-square
    wind: none                   # none | ksc | shear (what guidance assumes)
    command_sample: midpoint     # midpoint: primer at t + period/2 (hold compensation) | start
    nav_max_age_s: 1.0           # a nav estimate older than this is not used [s]
    start_mode: auto             # auto: resume in flight if sim time > 0 at the first nav | prelaunch | resume
    nav_wait_timeout_s: 5.0      # wall time a due step waits for nav before holding the last solution [s]
    resolve_max_newton_iterations: -1  # Newton cap of in-flight re-solves (-1: the core's default; 0 forces failures)
    retry_failed_solve: true     # a failed solve is retried once, cold, with nodes + 1
    engine_estimation: true      # thrust efficiency k and mass-flow factor from accelerometer / nav mass
    engine_max_dynamic_pressure_pa: 10000.0  # k samples only below this model q [Pa]
    engine_min_samples: 20       # samples before k is used
    engine_accel_margin: 0.005   # k samples only while f.1_b < (1 - margin) a_bar
    engine_max_deviation: 0.2    # k (and the mass-flow factor) used only within 1 +- this
    engine_min_deviation: 0.002  # dead band of k
    engine_min_mass_burnt_kg: 2000.0  # nominal mass burnt before the mass-flow factor is used [kg]
    engine_min_mass_flow_deviation: 0.0001  # dead band of the mass-flow factor
    aero_estimation: true        # normal-force scale s_N (C_N x density) from the accelerometer
    aero_min_dynamic_pressure_pa: 1000.0  # s_N samples only above this model q [Pa]
    aero_min_normal_force_n: 20000.0  # ... and this model normal force [N]
    aero_min_altitude_m: 30000.0 # ... and this altitude (below, the unmodelled wind dominates) [m]
    aero_memory_s: 30.0          # time constant of the exponential forgetting [s]
    aero_min_samples: 20         # samples before s_N is used
    aero_max_deviation: 0.5      # s_N used only within 1 +- this
    aero_min_deviation: 0.002    # dead band of s_N
    vehicle_file: ""             # '' = X-33
    lockstep: true               # publish /lockstep/guidance acks
    solution_log: ""             # .npz of every solution's node arrays at shutdown ('' = none)
