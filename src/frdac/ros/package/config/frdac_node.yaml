# frdac_node parameters (private namespace ~). Load with <rosparam command="load" file="..."/>.
# Units are SI and in the key names (_m metres, _s seconds, _hz hertz). See docs/ros.md.

# --- What the constraint is made of (read once at start-up) ---
study_config: ""              # a study YAML (config/study.yaml format) for the pipeline parameters; "" = built-in defaults
scenario: dynamic-fast        # whose parameters: epsilon, d_safe, engagement margin (static | dynamic-slow | dynamic-fast | dynamic-mixed)
method: ours                  # ours (mesh FRDAC, DIBS) | ryden (point-cloud proxy baseline)
model_mesh: procedural        # pre-scanned tissue model in its own frame (.ply/.stl/.obj), or "procedural" (the built-in phantom)
model_units: m                # m | mm: units of model_mesh and reference
reference: scenario           # reference trajectory CSV ("x,y,z" or "index,x,y,z", model frame), or "scenario" (the study's circle)
rate_hz: 1000                 # haptic tick rate: servo_cp is streamed at this rate
# d_safe_m: 0.0165            # optional overrides: engagement distance of the constraint [m],
# epsilon_m: 0.015            #   target-reached radius [m],
# surgeon_speed_mps: 0.02     #   virtual surgeon's speed [m/s]

# --- The robot (CRTK) ---
arm_ns: /PSM1                 # measured_cp, setpoint_cp, operating_state in; servo_cp out
robot_frame: PSM1_base        # frame R: the frame of measured_cp / setpoint_cp / servo_cp (T_psmbase_camera maps the camera into it)
rcm: [0.0, 0.0, 0.0]          # remote centre of motion in robot_frame [m] (the origin when R is the PSM's own base frame)
robot_timeout_s: 0.1          # measured_cp / setpoint_cp older than this -> hold (no servo_cp, zero wrench)
require_homed: true           # CRTK ready-for-motion: ENABLED and homed

# --- The camera ---
cloud_topic: /camera/depth/points
camera_frame: camera_depth_optical_frame   # clouds in another frame are dropped (the calibration is for this one)
camera_timeout_s: 1.0         # no usable cloud for this long -> hold
max_cloud_future_s: 0.1       # a cloud stamped further ahead of the node's clock is dropped (and one not newer than the last)
# Hand-eye calibration T_psmbase_camera (maps camera coordinates into robot_frame): either a parameter,
#   [x, y, z, qx, qy, qz, qw] or a row-major 4x4 (16 values), or, when absent, tf robot_frame <- camera_frame.
# T_psmbase_camera: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
tf_timeout_s: 30.0

# --- Outputs ---
wrench_topic: /frdac/wrench   # geometry_msgs/WrenchStamped in robot_frame [N]
wrench_rate_hz: 100
status_topic: /frdac/status   # std_msgs/String, key=value pairs
status_rate_hz: 10
markers_topic: /frdac/markers # visualization_msgs/MarkerArray (mesh, tool, closest pair, force)
markers_rate_hz: 20           # tool, closest pair, force arrow
mesh_marker_every: 10         # registered-mesh marker every N registered frames
mesh_marker_triangles: 6000   # display copy of the mesh (vertex clustering)
force_arrow_m_per_n: 0.01     # arrow length per newton [m/N]
