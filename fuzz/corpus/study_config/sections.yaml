phantom:
  source: "meshes/aorta.ply"
  unit: mm
deformation:
  profile: pump
  fast: {magnitude_m: 0.004, frequency_hz: 2}
  mixed_switch: time
surgeon:
  constrained_step: compliance-clipped
loop:
  paper_faithful_single_loop: true
  single_loop_periods_from: 'results/summary.json'
camera: {hfov_deg: 70}
