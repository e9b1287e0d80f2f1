seed: 7
runs_per_level: 2
methods: [ryden]
scenarios:
  dynamic-fast: {runs: 2, seeds: [1, 2]}
  mine: {base: static, d_safe_ours_m: 0.012, reference: ref2}
ryden: {theta_deg: 2, cloud_points: 500}
controller: {compliance: [1, 2, 3]}
