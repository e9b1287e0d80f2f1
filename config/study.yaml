# frdac study configuration: the paper's in-silico study (Cui & Rodriguez y Baena, RA-L 2025).
#
# Copy this file, edit it, and run `frdac experiment --config my-study.yaml`.
# - Every key is optional: a key you delete takes the default shown here (this file IS the
#   default; a test checks that it loads to exactly the built-in defaults).
# - Units are SI and part of each key name (_m metres, _s seconds, _hz hertz, _deg degrees,
#   _n newtons). Degrees are the only non-SI unit in the file; they are converted to radians.
# - An unknown key (a typo) is an error that names the key; a bad value is an error that names
#   key and value.
# - [paper] = value from the paper (Sec. III-F unless stated), [A] = testbed assumption
#   (docs/sim.md), configurable because the paper does not give it, [R] = our reconstruction of
#   what the paper leaves open about the method, or our addition beyond it (docs/GLOSSARY.md).

seed: 1                # base seed; each run's seed is derived from (seed, scenario name, run number),
                       # identical for both methods so they see the same phantom/noise realisation
runs_per_level: 12     # runs per method of every scenario with `runs: 0` [paper: 4 per level; 12 give each check's
                       # Welch test over per-run means its power; the Table II/III analogues show the first 4]
timeout_s: 180         # [s] simulated-time cap of one run [A; the paper's hardware runs took 4-10 min, the simulated arm is ~10x faster]
noise_scale: 1         # multiplies every camera and robot noise SD (0 = noise-free) [A]
methods: [ours, ryden] # ours = mesh FRDAC (registration + DIBS); ryden = Rydén's point-cloud proxy

# The experimental conditions, in run order. Built-in names: static, dynamic-slow, dynamic-fast,
# dynamic-mixed. Listing `scenarios:` replaces the whole list; keys omitted inside an entry take the
# built-in defaults of that name. A custom name needs `base: <built-in name>` for its defaults, e.g.
#   dynamic-super-fast: {base: dynamic-fast, deformation: super-fast}
#   dynamic-mixed-d15:  {base: dynamic-mixed, d_safe_ours_m: 0.015}   # the 15 mm reading of Sec. IV-B
scenarios:
  static:
    mode: virtual-surgeon # who moves the tool: virtual-surgeon (Algorithm 1) | teleop (a simulated operator
                          # on a simulated MTM, the constraint rendered on the hand; `teleop:` below) [R]
    deformation: static   # static | slow | fast | super-fast | mixed (pump off for static) [paper Sec. IV-A]
    reference: ref1       # reference-trajectory label (Ref1 static, Ref2 dynamic) [paper III-D1]
    d_n_m: 0.01           # [m] circle offset along its plane normal, away from the phantom [paper: 1 cm]
    n_full: 72            # points on the reference circle [paper]
    epsilon_m: 0.008      # [m] target index advances when |P_tar - P_tip| < epsilon [paper: 8 mm static]
    reach_when_blocked: true  # also reached behind an engaged constraint once within epsilon across its normal:
                              # Ref1 lies 10 mm off the tissue, inside the engaged distance d_safe + give + m(t) [R]
    runs: 0               # runs per method; 0 = runs_per_level [paper: one trial per method, tested across its
                          # ticks; here per-run means, since the ticks of one trial are not independent]
    d_safe_ours_m: 0      # [m] scenario override of ours.d_safe_m; 0 = use ours.d_safe_m
    d_safe_ryden_m: 0     # [m] scenario override of ryden.d_safe_m; 0 = use ryden.d_safe_m
    seeds: []             # explicit per-run seeds (one per run); [] = derived from `seed`
  dynamic-slow:
    deformation: slow     # [paper: "slow", 2.43 mm]
    reference: ref2
    d_n_m: 0.02           # [m] [paper: 2 cm]
    n_full: 72
    epsilon_m: 0.015      # [m] [paper: 15 mm dynamic]
    runs: 0               # -> runs_per_level
    d_safe_ours_m: 0      # Sec. IV-B says "d_safe = 15 mm" for the dynamic runs while Sec. III-F gives
    d_safe_ryden_m: 0     #   10 mm (ours) / 8 mm (Rydén); default: III-F. Set 0.015 to test the other reading.
    seeds: []
  dynamic-fast:
    deformation: fast     # [paper: "fast", 3.64 mm]
    reference: ref2
    d_n_m: 0.02
    n_full: 72
    epsilon_m: 0.015
    runs: 0
    d_safe_ours_m: 0
    d_safe_ryden_m: 0
    seeds: []
  dynamic-mixed:
    deformation: mixed    # slow -> fast -> super fast within a run [paper Sec. IV-B]
    reference: ref2
    d_n_m: 0.02
    n_full: 72
    epsilon_m: 0.015
    runs: 0
    d_safe_ours_m: 0
    d_safe_ryden_m: 0
    seeds: []
  # The teleoperated twins (beyond the paper, its future work): the same world, reference and seeds,
  # the tool moved by the simulated operator through the MTM; every other key as its twin.
  teleop-static: {mode: teleop}
  teleop-dynamic-slow: {mode: teleop}
  teleop-dynamic-fast: {mode: teleop}
  teleop-dynamic-mixed: {mode: teleop}

phantom:
  source: procedural      # "procedural" (the built-in aorta phantom) or a mesh path (.ply/.stl/.obj)
  unit: m                 # unit of coordinates in a mesh file: m | mm
  triangles: 122806       # AC mesh polygon count [paper Table I]; even (closed mesh)

deformation:              # pump-driven phantom deformation (docs/phantom.md)
  profile: sine           # time profile s(t): sine | breathing | pump [A]
  slow:
    magnitude_m: 0.00243  # [m] measured range of surface distances the amplitude is calibrated to [paper III-E]
    frequency_hz: 1       # [Hz] pump rate [A; paper: "around 1-2 Hz"]
  fast:
    magnitude_m: 0.00364  # [m] [paper]
    frequency_hz: 1.5     # [Hz] [A]
  super-fast:
    magnitude_m: 0.0048   # [m] [paper]
    frequency_hz: 2       # [Hz] [A]
  mixed_switch: progress  # mixed level: slow -> fast -> super fast at a third and two thirds of the run's targets
                          # (progress), or every mixed_segment_s (time); each switch waits for the next rest
                          # phase of the profile, so the surface stays continuous [A; paper Sec. IV-B gives no schedule]
  mixed_segment_s: 100    # [s] mixed_switch: time: duration of the slow and of the fast segment [A]

registration:             # ours only [paper III-D2, III-F]
  n_m: 8000               # camera cloud uniformly downsampled to N_m points
  n_s: 8000               # model cloud uniformly downsampled to N_s points
  fpfh_search_radius_m: 0.02    # [m] FPFH feature search radius
  fpfh_normal_radius_m: 0.06    # [m] FPFH normal-estimation radius
  fpfh_first_round_only: true   # extract features once, reuse the correspondences [paper II-A]
  affine_refinement: false      # 12-dof affine after the similarity (beyond the paper); off = TEASER++-style similarity, steadier on a one-sided view [R]
  nonrigid: false               # BCPD++ from the tracked transform every frame; mesh + reference follow the field (beyond the paper) [R]
  dense_refinement: true        # dense similarity ICP on the whole visible surface after each frame's robust re-solve on
                                # the reused pairs (beyond the paper); false = the robust solver's answer (the paper)

ours:                     # mesh FRDAC with DIBS proximity queries
  dibs_stretch_factor: 1.2  # DIBS sphere stretch so deformation needs no tree rebuild [paper]
  ctg_radius_m: 0.005       # [m] radius of the cylindrical constrained tool geometry (CTG) [paper]
  ctg_length_m: 0.01        # [m] CTG length along the shaft from the tip [R; not given]
  predict_motion: true      # latency compensation (beyond the paper): each tick uses the model predicted at its own time
                            # from the recent registrations (AR predictor), similarity models only; false = the paper [R]
  engage_margin_m: 0.0065   # [m] dynamic scenarios: the constraint engages at d_safe + margin (16.5 mm; the paper quotes
                            # "d_safe = 15 mm" for its dynamic runs) so the true clearance stays >= d_safe [R]
  error_bound: true         # the constraint engages at d_safe + m(t), an online bound on the model's clearance error at
                            # the tool from what the system observes (registration residual near the tool, hand-eye TRE,
                            # model age x tissue speed or the prediction's error, the robot's tip error), in every
                            # scenario; false = the fixed engage_margin_m above (static: engage at d_safe) [R]
  error_bound_sigma: 3      # coverage k: m = |registration offset| + k sqrt(sum of the terms' sigma^2) [R]
  robot_tip_rms_m: 0        # [m] the arm's stated tip error RMS; 0 = robot.bias_rms_m x noise_scale [R]
  error_bound_max_m: 0.015  # [m] a larger bound is a fault: the supervisor holds, then stops [R]
  residual_radius_m: 0.03   # [m] camera points within this of the tool give the registration term [R]
  local_correction: true    # the local refit: the clearance at the tool is corrected by the signed median offset of the
                            # camera points near it (a translation of the model along its normal there) [R]
  d_safe_m: 0.01            # [m] violation when d_min <= d_safe [paper]

ryden:                    # Rydén & Chizeck point-cloud proxy baseline
  r1_m: 0.00499           # [m] proxy radius r1 [paper]
  r2_m: 0.00501           # [m] proxy radius r2 [paper]
  r3_m: 0.01              # [m] proxy radius r3 [paper]
  rf_m: 0.008             # [m] forbidden-region sphere radius r_f [paper]
  theta_deg: 1            # [deg] proxy angle theta [paper]
  stiffness_n_per_m: 600  # [N/m] stiffness K [paper]
  d_safe_m: 0.008         # [m] safety distance [paper]; the threshold the metrics count violations against
                          # (the proxy itself keeps the tool rf_m from every cloud point)
  cloud_points: 1000      # tissue cloud downsampled to this many points [paper Table I]
  max_iterations: 200     # proxy iterations per evaluation in the loop: a real-time cap, the proxy carries over to the
                          # next tick (the paper's evaluation is uncapped) [A]
  uncapped_sample_every: 10  # every 10th tick the uncapped proxy (own state, same HIP and cloud) is timed beside the
                             # loop, for the cost table and Fig. 12; it never drives the robot; 0 = never

controller:               # dissipative AC controller + hybrid force-position controller, both methods
  compliance: [1000, 1000, 1000]  # S = diag(s1, s2, s3) in Δx = S·F_AC; units not given [paper]
  sigma0_n_per_m: 700     # [N/m] friction stiffness Σ0 (paper: 0.7 N/mm)
  sigma1_ns_per_m: 10     # [N s/m] viscous friction Σ1 (paper: 0.01 N s/mm)
  coulomb_n: 10.5         # [N] Coulomb friction [paper]
  transition_m: 0.002     # [m] transition region [paper]
  min_motion_angle_deg: 80   # [deg] minimum motion angle [paper]
  max_motion_angle_deg: 110  # [deg] maximum motion angle [paper]

surgeon:                  # the "virtual surgeon" of Algorithm 1
  stride_max_m: 0.002     # [m] longest free step per iteration [A; not given]
  constrained_step: stride  # length of the constrained step unit(S·F_AC): stride (stride_max) |
                            # unit-mm (1 mm, the literal reading) | compliance-clipped (S·F_AC, S in m/N,
                            # clipped to stride_max) [A]
  reset_violation_each_iteration: true  # Algorithm 1 never resets the flag; true resets it every iteration [A]

camera:                   # depth camera (Acusense-like) [A unless stated]
  width_px: 640           # [px] render width (sensor 1280; frame cost per resolution: docs/sim.md)
  height_px: 400          # [px] render height (sensor 800)
  hfov_deg: 65            # [deg] horizontal field of view (≈0.5 mm/px at 0.5 m, the paper's resolution)
  standoff_m: 0.55        # [m] camera to phantom surface [paper: 0.5–0.6 m]
  latency_s: 0.06         # [s] capture-to-delivery latency
  latency_jitter_s: 0.005 # [s] ± uniform jitter on the latency
  sigma_z_500_m: 0.00025  # [m] axial depth-noise SD at 0.5 m (scaled by noise_scale)
  min_range_m: 0.3        # [m] nearest valid depth
  max_range_m: 1          # [m] farthest valid depth
  flying_blend_probability: 0.5  # a flying pixel (depth jump > 5 mm to a 4-neighbour, e.g. at the instrument's
                                 # silhouette) is kept at a blended depth with this probability, else dropped [A]

robot:                    # simulated dVRK PSM1, Cartesian level [A]
  latency_s: 0.01         # [s] command delay
  v_max_m_per_s: 0.05     # [m/s] Cartesian speed limit
  tau_s: 0.03             # [s] first-order tracking lag
  bias_rms_m: 0.002       # [m] RMS of the smooth kinematic tip bias (scaled by noise_scale)
  jitter_m: 5e-05         # [m] white tip jitter SD (scaled by noise_scale)

calibration:
  pairs: 50               # hand-eye calibration point pairs [paper III-D1]

loop:
  haptic_rate_hz: 1000    # [Hz] constraint loop (query + controller + command), multi-rate mode
  camera_rate_hz: 10      # [Hz] depth capture rate [paper]
  world_dt_s: 0.001       # [s] world (phantom, robot) time step
  paper_faithful_single_loop: false  # true: Algorithm 1 as the paper ran it: one sequential loop per method, each
                                     # iteration registers the newest cloud, evaluates, enforces and commands one
                                     # stride (stride_max), lasting the period below in simulated time
  single_loop_period_ours_s: 0.023   # [s] ours per iteration: registration 16 ms + AC evaluation 7 ms [paper Table I]
  single_loop_period_ryden_s: 0.028  # [s] Rydén per iteration: AC evaluation 28 ms [paper Table I]
  single_loop_periods_from: ""       # a study's summary.json: its measured costs set the two periods above (ours:
                                     # registration + AC evaluation; Rydén: cloud preparation + uncapped AC evaluation)
  supervisor: true        # safety supervisor: hold / stop / retreat on stale, failed or implausible data (beyond the paper)

teleop:                   # the teleoperation scenarios (docs/teleop.md; the parameters' sources are there)
  scale: 0.2              # PSM motion per MTM motion (the dVRK console's default; 0.2-0.5 in use) [A]
  fade_time_s: 0.05       # [s] a withdrawn force fades to zero over this, never a step [R]
  backstop: true          # the PSM goal is clamped at d_safe + m(t) (ours) / to Rydén's proxy [R]
  mtm_mass_kg: 0.2        # [kg] MTM effective mass at the handle [A]
  mtm_damping_ns_per_m: 1 # [N s/m] MTM physical damping; passive when >= s^2 (sigma0 T + 2 sigma1) = 0.83 [A]
  mtm_force_limit_n: 5    # [N] MTM force saturation [A]
  reaction_delay_s: 0.15  # [s] operator's visuomotor delay [A]
  bandwidth_hz: 2         # [Hz] operator's voluntary-motion bandwidth [A]
  hand_speed_m_per_s: 0.1 # [m/s] fastest intended hand motion (20 mm/s at the tool, the virtual surgeon's) [A]
  arm_stiffness_n_per_m: 300  # [N/m] hand endpoint stiffness [A]
  arm_damping_ns_per_m: 10    # [N s/m] hand endpoint damping [A]
  tremor_rms_m: 0.0001    # [m] physiological tremor RMS per axis at the hand [A]
  tremor_low_hz: 8        # [Hz] tremor band [A]
  tremor_high_hz: 12
  substeps: 10            # MTM / arm integration steps per world step
