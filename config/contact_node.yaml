# Parameters of mkpyaw-node (mkpyaw_ros contact node). SI units (REP 103): m, N, Pa, rad, s.
# Use as the node's defaults:   mkpyaw-node --config config/contact_node.yaml
# or as a ROS parameter file:   mkpyaw-node --ros-args --params-file config/contact_node.yaml
# Parameter names are the dotted paths (e.g. profiles.wheel_left). See docs/ros.md.
mkpyaw_contact_node:
  ros__parameters:
    wheelsets:
      ids: [ws1, ws2, ws3, ws4]             # one PoseStamped input and one set of outputs per id
      pose_topics: [mkpyaw/ws1/pose, mkpyaw/ws2/pose, mkpyaw/ws3/pose, mkpyaw/ws4/pose]   # relative: follow __ns
    vehicle:
      pose_topic: mkpyaw/vehicle/poses      # geometry_msgs/PoseArray, one pose per wheelset in ids order (one
                                            #   vehicle step) -> ONE VehicleContact on <ns>/vehicle/contact; "" = off
    output_namespace: mkpyaw                # relative (follows __ns); outputs: <ns>/<id>/contact, <ns>/<id>/wrench/{left,right}, <ns>/<id>/markers
    frame_id: track                         # REP 103 track frame (x forward, y left, z up): expected input frame_id
    model: mkp-yaw-3d                       # mkp-yaw-3d (most accurate) | mkp-yaw (published) | mkp | kp | hertz
    geometry: table                         # table: contact table + hot path, general path for the poses it does not
                                            #   serve | direct: ContactGeometry + solve_wheel per pose (docs/ros.md)
    table:
      cache_dir: ""                         # contact-table cache; "" = $MKPYAW_CACHE_DIR or ~/.cache/mkpyaw_ros/tables
    mode: penetration                       # penetration | fixed_approach | wheel_load
    fixed_approach: 1.0e-4                  # m, both wheels (mode fixed_approach)
    wheel_load: 80000.0                     # N, vertical load per wheel (mode wheel_load)
    profiles:                               # built-in name (S1002, 60E1, UIC60, S1002-hollow-0.33, ...) or file path
      wheel_left: S1002
      wheel_right: S1002
      rail_left: "60E1"                      # quoted: unquoted 60E1 is the number 600
      rail_right: "60E1"
    track:                                  # TrackSetup; *_m keys in metres (converted to the core's mm)
      gauge_m: 1.435
      gauge_depth_m: 0.014
      cant_rad: 0.024994793618920156        # atan(1/40)
    wheelset:                               # WheelsetSetup
      nominal_radius_m: 0.46
      back_to_back_m: 1.36
      flange_back_offset_m: 0.07
    material:                               # wheel and rail alike
      shear_modulus: 8.2e10                 # Pa
      poisson_ratio: 0.28
    # discretisation:                       # model options; absent = the models' defaults (16 strips per
    #   strip_m: 0.0002                     # patch: explicit 0.2 mm strips cost ~3x with no accuracy gain)
    #   secondary: coupled                  # mkp-yaw/mkp secondary-patch rule (docs/model-notes.md, decision 10)
    limits:                                 # plausibility of an input pose: beyond -> OUT_OF_RANGE
      lateral: 0.03                         # m, |y|
      vertical: 0.02                        # m, |z|
      yaw: 0.2                              # rad
      roll: 0.05                            # rad
      quaternion_tolerance: 1.0e-6          # | |q| - 1 | above this -> INVALID_INPUT (never renormalised)
      approach: 3.0e-4                      # m, per wheel, mode penetration: larger -> OUT_OF_RANGE (docs/ros.md)
    time:
      backward_jump: 0.5                    # s: stamp older than the last by more -> ordering reset (warning);
                                            #    by less -> INVALID_INPUT (out of order)
    qos:                                    # inputs and outputs (start-up only)
      reliability: reliable                 # reliable | best_effort
      durability: volatile                  # volatile | transient_local
      history: keep_last                    # keep_last (depth) | keep_all (no input dropped by the queue)
      depth: 1000                           # keep-last depth
    publish:
      wrench: true                          # geometry_msgs/WrenchStamped per wheel
      markers: false                        # visualization_msgs/MarkerArray of the patches
      markers_period: 0.0                   # s, at most one MarkerArray per wheelset per period (0: every pose)
      diagnostics_period: 1.0               # s, diagnostic_msgs/DiagnosticArray on /diagnostics
    workers: 1                              # node processes the wheelsets are split over (docs/ros.md, Performance)
    realtime:                               # scheduling of the node process (start-up only; docs/ros.md, Real-time)
      priority: 0                           # SCHED_FIFO 1-99 for every thread (0: default scheduling); CAP_SYS_NICE
      cpu_affinity: []                      # CPU indices the node's threads run on ([]: as started)
      required: false                       # true: refuse to start if not applicable (false: warn, run on)
    record_path: ""                         # non-empty: record the session to this MCAP file (docs/recording.md)
